"""The reference for prioritized planning's searches around a tour (pickplan.planners.prioritized.around):
the other arm's optimal plan around the leader's tour by Fast Downward's A* on per-arm pattern
databases, on the joint SAS task in which the leader follows the tour."""

from __future__ import annotations

from pickplan.encodings.decode import steps_from_actions
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
from pickplan.planners.outcome import SearchResult
from pickplan.task.step_model import PDDL_KINDS
from pickplan.task.task import Task, arms_reversed

Step = tuple  # (kind, phase, part, cell after the step)


def reference_around(
    task: Task, leader: int, tour: list[Step], time_limit: float | None, memory_limit_mb: int | None
) -> tuple[list[dict] | None, SearchResult]:
    """The reference for the searches around a tour: the other arm's optimal plan around the leader's
    tour (with waits), its order free, by A* on the joint SAS task in which the leader
    follows the tour (pickplan.encodings.sas.joint_sas, follow=), as plan steps (None if the planner
    found none), and the planner's result. The tests and benchmarks/around.py check the searches in numpy
    against it. Raises ValueError where the scene needs swap guards (the SAS task cannot
    tie an arm to a tour there)."""
    ordered = task if leader == 1 else arms_reversed(task)  # the SAS task ties its second arm to a tour
    follow = [(PDDL_KINDS[(kind, phase)], part, task.grid.flat(cell)) for kind, phase, part, cell in tour]
    members = [CONFIGS["fd:arm-pdbs"]]
    result = run_planner(None, members, time_limit, memory_limit_mb, "sas", ground_forms(ordered, members, follow))
    if result.actions is None:
        return None, result
    return steps_from_actions(ordered, "joint", result.actions), result
