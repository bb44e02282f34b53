"""pickplan: minimum-time, collision-free pick-and-place for several robot arms.

The flow: scene -> database -> task -> encodings -> planners -> plan -> programs, one
subpackage each. The user's API is pickplan.api, re-exported here:

    solution = pickplan.solve("examples/yumi_2parts.yaml")   # plans, decodes, validates
    solution.plan.makespan, solution.pddl.problem

Names are imported on first use, so that `import pickplan` (and the CLI) loads only what a
command needs.
"""

from __future__ import annotations

import importlib

from pickplan.version import __version__

_EXPORTS = {
    "pickplan.api": ("solve", "replan", "replan_scene"),
    "pickplan.workcell": ("Workcell",),
    "pickplan.live.events": ("Removed", "Moved", "Added", "Retargeted", "Stopped"),
    "pickplan.planners.base": ("Outcome", "Prepared", "Solution", "prepare"),
    "pickplan.planners": ("PLANNERS", "ROUTES"),
    "pickplan.planners.registry": ("STRATEGIES",),
    "pickplan.scene.scene": ("Scene", "load_scene"),
    "pickplan.scene.cell": ("Cell", "load_cell"),
    "pickplan.database.model": ("Database",),
    "pickplan.database.load": ("load_database",),
    "pickplan.database.build": ("build_database",),
    "pickplan.database.computed": ("database_for",),
    "pickplan.database.compare": ("compare",),
    "pickplan.task.task": ("Task", "build_task"),
    "pickplan.encodings.pddl": ("PddlFiles", "render"),
    "pickplan.plan.model": ("Plan",),
    "pickplan.plan.validate": ("check", "load_plan"),
    "pickplan.programs": ("FORMATS as EXPORT_FORMATS",),
    "pickplan.programs.export": ("Exported", "export"),
    "pickplan.files": ("write_files",),
    "pickplan.errors": ("InputError", "PickplanError", "ValidationError"),
}
# public name -> (module, name there)
_MODULE_OF = {
    name.split(" as ")[-1]: (module, name.split(" as ")[0]) for module, names in _EXPORTS.items() for name in names
}

__all__ = ["__version__", *_MODULE_OF]


def __getattr__(name: str):
    if name not in _MODULE_OF:
        raise AttributeError(f"module 'pickplan' has no attribute '{name}'")
    module, original = _MODULE_OF[name]
    value = getattr(importlib.import_module(module), original)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
