"""The UP route: the task's UP Problem solved by UP's Fast Downward or SymK engine."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from pickplan.planners.fast_downward import watchdog
from pickplan.planners.fast_downward.configs import SearchConfig
from pickplan.planners.fast_downward.process import driver_command, log_stats
from pickplan.planners.outcome import Outcome, SearchResult


def up_engine(config: SearchConfig, memory_limit_mb: int | None, time_limit: float | None = None):
    """UP's Fast Downward or SymK engine, running the driver as driver_command() says, marked
    for the watchdog, which also knows its temporary folder."""
    if config.engine == "symk":
        from up_symk import SymKOptimalPDDLPlanner as Base
    else:
        from up_fast_downward.fast_downward import FastDownwardPDDLPlanner as Base

    class Engine(Base):
        folder: Path | None = None

        def _get_cmd(self, domain_filename, problem_filename, plan_filename):
            self.folder = Path(domain_filename).parent  # UP's temporary folder
            watchdog.watch_folder(self.folder)
            paths = [Path(domain_filename), Path(problem_filename)]
            command = driver_command(config, paths, Path(plan_filename), memory_limit_mb, time_limit=time_limit)
            return ["env", watchdog.mark(), *command]  # (UP starts it with pickplan's environment)

    return Engine()


def run_through_up(engine, pddl, config, time_limit) -> SearchResult:
    from unified_planning.engines import PlanGenerationResultStatus as Status

    problem = pddl.up_problem
    start = time.perf_counter()
    with engine:
        try:
            result = engine.solve(problem, timeout=time_limit)
        finally:  # UP leaves the driver (a process group of its own) running where solve() raises
            if engine._process is not None:
                try:
                    os.killpg(engine._process.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                engine._process.wait()
            if engine.folder is not None:  # (removed by UP)
                watchdog.release_folder(engine.folder)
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
