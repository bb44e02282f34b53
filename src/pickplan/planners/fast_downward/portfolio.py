"""Several configurations side by side on one task, one process per core: the first proof wins."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from pickplan.encodings.pddl import PddlFiles
from pickplan.encodings.sas import SasTask, joint_sas
from pickplan.errors import InputError
from pickplan.planners import ROUTES
from pickplan.planners.fast_downward import watchdog
from pickplan.planners.fast_downward.configs import SearchConfig
from pickplan.planners.fast_downward.process import PlannerRun, log_stats, with_search, write_input
from pickplan.planners.fast_downward.up_route import run_through_up, up_engine
from pickplan.planners.outcome import Outcome, SearchResult
from pickplan.task.task import Task

PlanCallback = Callable[[list[str], str], None]  # (ground actions, name of the configuration that found them)


def run_planner(
    pddl: PddlFiles | None,
    members: list[SearchConfig],
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    via: str = "files",
    sas: dict[str, SasTask] | None = None,
    on_plan: PlanCallback | None = None,
    makespan: Callable[[list[str]], int] = len,
) -> SearchResult:
    """Solve the rendered task. via="sas" needs `sas`: pickplan's own grounding of it
    (pickplan.encodings.sas.joint_sas) in the form each member reads (SearchConfig.sas_collisions
    -> task); `pddl` is then not read (may be None).

    The members run side by side; a proof (optimal plan or proven unsolvable) wins at once and
    the others are killed; without one, the shortest plan wins. `on_plan` is called in this
    process with every plan shorter than all before it, as soon as its file is complete.
    The memory limit is shared: each member gets an equal part of it. `makespan` ranks plans (the
    number of actions unless the caller knows better: idle steps are actions but no steps)."""
    if via not in ROUTES:
        raise InputError(f"via: unknown route '{via}' (known: {', '.join(ROUTES)})")
    start = time.perf_counter()
    if via == "up":
        # UP's solve() blocks and returns one final plan, so the route runs the engine's first member alone
        if members[0].iterated:
            raise InputError(
                f"via: the up route returns only a final plan; {members[0].name} reports plans "
                "as they are found: use --via sas or files"
            )
        result = run_through_up(up_engine(members[0], memory_limit_mb, time_limit), pddl, members[0], time_limit)
        return _searched(result, f"{members[0].name} (up)")
    share = max(1, int(memory_limit_mb) // len(members)) if memory_limit_mb else None
    if via == "sas" and (sas is None or any(m.sas_collisions not in sas for m in members)):
        forms = ", ".join(sorted({m.sas_collisions for m in members}))
        raise InputError(
            f"via: the sas route needs the task grounded by pickplan.encodings.sas.joint_sas (forms: {forms})"
        )
    with watchdog.temporary_folder("pickplan-") as tmp:
        # one copy of each input for all members: they only read it
        if via == "sas":
            inputs = {
                m.name: [write_input(Path(tmp) / f"task-{m.sas_collisions}.sas", sas[m.sas_collisions].text)]
                for m in members
            }
        else:
            pddl_paths = [
                write_input(Path(tmp) / "domain.pddl", pddl.domain),
                write_input(Path(tmp) / "problem.pddl", pddl.problem),
            ]
            inputs = {m.name: pddl_paths for m in members}
        runs: list[PlannerRun] = []
        try:  # started inside: if one member fails to start, the others are killed below
            for n, m in enumerate(members):
                runs.append(
                    PlannerRun.start(
                        m,
                        inputs[m.name],
                        Path(tmp) / f"{n}-{m.name}",
                        share,
                        sas[m.sas_collisions] if via == "sas" else None,
                        time_limit,
                    )
                )
            result = _race(runs, start, time_limit, on_plan, f"{','.join(m.name for m in members)} ({via})", makespan)
            winner = next(m for m in members if m.name == result.stats["winner"])
            if via == "sas":  # no translator ran: the task's operators are pickplan's own grounding's
                result.stats["ground_actions"] = sas[winner.sas_collisions].n_operators
            return _searched(result, f"{winner.name} ({via})")
        finally:
            for run in runs:
                run.kill()


def _searched(result: SearchResult, search: str) -> SearchResult:
    result.stats = with_search(result.stats, search)
    return result


# Failures, from the most to the least telling, when no member found a plan.
_FAILURE_ORDER = (Outcome.UNSOLVABLE, Outcome.OUT_OF_MEMORY, Outcome.NO_PLAN, Outcome.TIMEOUT, Outcome.ERROR)


def _race(
    runs: list[PlannerRun],
    start: float,
    time_limit: float | None,
    on_plan: PlanCallback | None,
    engine_name: str,
    makespan: Callable[[list[str]], int],
) -> SearchResult:
    """Wait for the members: a proof (optimal plan or proven unsolvable) ends the race at once;
    otherwise every member runs to its end or the time limit, and the shortest plan wins."""
    best: list[str] | None = None
    best_run: PlannerRun | None = None
    outcomes: dict[str, Outcome] = {}
    timed_out = False
    while True:
        for run in runs:
            ended = run.poll()  # before reading plans, so that no plan written before the end is missed
            for actions in run.new_plans():
                if best is None or makespan(actions) < makespan(best):
                    best, best_run = actions, run
                    if on_plan is not None:
                        on_plan(actions, run.config.name)
            if ended and run.config.name not in outcomes:
                outcomes[run.config.name] = run.outcome(run.plans_seen > 0)
        proof = next(
            (r for r in runs if outcomes.get(r.config.name) in (Outcome.SOLVED_OPTIMALLY, Outcome.UNSOLVABLE)), None
        )
        if proof is not None or len(outcomes) == len(runs):
            break
        if time_limit is not None and time.perf_counter() - start > time_limit:
            timed_out = True
            break
        time.sleep(0.02)
    elapsed = time.perf_counter() - start
    for run in runs:
        run.kill()
    if proof is not None:
        # an optimal plan is no longer than any other, so `best` is one as well
        outcome, winner = outcomes[proof.config.name], proof
    elif best is not None:
        outcome, winner = Outcome.SOLVED, best_run
    else:
        found = [o for o in outcomes.values()] + ([Outcome.TIMEOUT] if timed_out else [])
        outcome = min(found, key=_FAILURE_ORDER.index)
        winner = next((r for r in runs if outcomes.get(r.config.name) == outcome), runs[0])
    log = winner.log()
    stats = log_stats(log) | {"winner": winner.config.name}
    if len(runs) > 1:
        stats["members"] = {
            r.config.name: outcomes[r.config.name].value if r.config.name in outcomes else "stopped" for r in runs
        }
    return SearchResult(outcome, best, engine_name, winner.config.label, elapsed, stats, log)


def ground_forms(task: Task, members: list[SearchConfig], follow=None) -> dict[str, SasTask]:
    """pickplan's own grounding of the task in each collision form the members read
    (follow: see pickplan.encodings.sas.joint_sas)."""
    forms = dict.fromkeys(m.sas_collisions for m in members)
    return {form: joint_sas(task, form, follow) for form in forms}
