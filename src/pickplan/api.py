"""The user's API, stage by stage (re-exported by the package: pickplan.solve, ...).

scene = pickplan.load_scene("scene.yaml")
db = pickplan.load_database(scene.database)
task = pickplan.build_task(scene, db)
pddl = pickplan.render(task)                       # .domain, .problem, .up_problem
solution = pickplan.solve(scene, database=db)      # plans, decodes, validates
pickplan.check(solution.plan, scene, db)
pickplan.export(solution.plan, "rapid", "out")
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from pickplan.database.model import Database
from pickplan.plan.model import Plan
from pickplan.planners.base import Prepared, Request, Solution, prepare
from pickplan.planners.registry import solve_prepared
from pickplan.scene.scene import Scene


def solve(
    scene: Scene | str | Path | Prepared,
    *,
    database: Database | None = None,
    planner: str = "optimal",
    engine: str | None = None,
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    encoding: str = "auto",
    via: str = "auto",
    on_plan: Callable[[Plan], None] | None = None,
    batch_size: int | None = None,
) -> Solution:
    """Plan, decode and validate. Solution.plan is None unless a plan was found (see outcome).
    `scene` may also be the result of prepare() (then database and encoding are its own).

    planner: what you want, "optimal", "fast" or "anytime"; the registry picks the strategy
    for the task (pickplan.planners.registry). engine: a strategy or Fast Downward / SymK
    configuration by name instead ("allocation", "prioritized", "fd:lama-first",
    "symk:bd,symk:bd-pre", ...). via: the route to Fast Downward / SymK ("sas", "files", "up").

    on_plan, if given, is called with every plan shorter than all before it, decoded and
    validated, while the planner is still running (anytime finds a sequence of them;
    plan.planner.time_s is the time since planning started). The last call may still say
    optimal=False: Solution.plan is the final word.

    time_limit: seconds from this call to its return, loading and rendering included; the
    planners get what is left."""
    started = time.perf_counter()
    prepared = scene if isinstance(scene, Prepared) else prepare(scene, database, encoding)
    deadline = None if time_limit is None else started + time_limit
    request = Request(
        time_limit=time_limit,
        deadline=deadline,
        memory_limit_mb=memory_limit_mb,
        via=via,
        on_plan=on_plan,
        batch_size=batch_size,
    )
    return solve_prepared(prepared, planner, engine, request)
