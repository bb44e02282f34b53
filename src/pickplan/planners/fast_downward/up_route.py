"""The UP route: the task's UP Problem solved by UP's Fast Downward or SymK engine."""

from __future__ import annotations

import time
from pathlib import Path

from pickplan.planners.fast_downward.configs import SearchConfig
from pickplan.planners.fast_downward.process import driver_command, log_stats
from pickplan.planners.outcome import Outcome, SearchResult


def up_engine(config: SearchConfig, memory_limit_mb: int | None):
    """UP's Fast Downward or SymK engine, running the driver as driver_command() says."""
    if config.engine == "symk":
        from up_symk import SymKOptimalPDDLPlanner as Base
    else:
        from up_fast_downward.fast_downward import FastDownwardPDDLPlanner as Base

    class Engine(Base):
        def _get_cmd(self, domain_filename, problem_filename, plan_filename):
            return driver_command(
                config, [Path(domain_filename), Path(problem_filename)], Path(plan_filename), memory_limit_mb
            )

    return Engine()


def run_through_up(engine, pddl, config, time_limit) -> SearchResult:
    from unified_planning.engines import PlanGenerationResultStatus as Status

    problem = pddl.up_problem
    start = time.perf_counter()
    with engine:
        result = engine.solve(problem, timeout=time_limit)
    elapsed = time.perf_counter() - start
    mapping = {
        Status.SOLVED_SATISFICING: Outcome.SOLVED,
        Status.SOLVED_OPTIMALLY: Outcome.SOLVED_OPTIMALLY,
        Status.UNSOLVABLE_PROVEN: Outcome.UNSOLVABLE,
        Status.UNSOLVABLE_INCOMPLETELY: Outcome.NO_PLAN,
        Status.TIMEOUT: Outcome.TIMEOUT,
        Status.MEMOUT: Outcome.OUT_OF_MEMORY,
    }
    outcome = mapping.get(result.status, Outcome.ERROR)
    actions = None
    if result.plan is not None:
        actions = [
            "(" + " ".join([a.action.name, *(str(p) for p in a.actual_parameters)]) + ")" for a in result.plan.actions
        ]
    if outcome == Outcome.SOLVED and config.proves_optimal:
        # UP reports SOLVED_OPTIMALLY only for its own astar(lmcut()) engine; ours is an optimal
        # search on a unit-cost task, which is just as much a proof.
        outcome = Outcome.SOLVED_OPTIMALLY
    log = "".join(m.message for m in result.log_messages or [])
    stats = log_stats(log) | {"winner": config.name}
    return SearchResult(outcome, actions, f"{config.name} (up)", config.label, elapsed, stats, log)
