"""The least makespan of two arms, proven one division of the parts at a time
(`--planner optimal` on two arms).

Every plan divides the parts between the arms: the arm that drops a part is the arm that
picked it, as drops happen only at the part's place. So the least makespan is the least,
over the divisions, of the least makespan of the division's task: the joint task in which
each part may be picked only by its own arm (pickplan.sas.joint_sas, pickers=). On that
task A* with the maximum of per-arm pattern databases (planner config arm-pdbs: each arm's
position, hand, stage and delivered parts, now all of its own parts) knows each arm's
exact remaining work alone, and has only the arms' interference left to search.

1. A plan to beat: U steps (pickplan.pipeline gives fast's).
2. Every division gets its tour bound (pickplan.bounds.division_bounds); a division whose
   bound is U or more cannot hold a shorter plan and is never searched.
3. The others, lowest bound first, one search per core: A* with bound 2U on the division's
   task (its operators cost 1, one per arm and step: a plan of s steps costs 2s). A plan
   it finds is that division's least, and U drops to it. A search whose f layer (Fast
   Downward prints each) reaches 2U has shown that the division holds no plan shorter than
   U, and is stopped; so is one whose division's bound the lower U now rules out.
4. When every division is settled, U is the least makespan. A search that runs out of
   memory or time leaves its division unsettled: the best plan then is no proof.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .bounds import Divisions
from .planner import ARM_PDBS, CONFIGS, Outcome, PlannerRun
from .sas import joint_sas
from .task import Task

SEARCH = CONFIGS["arm-pdbs"]
COST_PER_STEP = 2  # one unit-cost operator per arm and step


@dataclass
class DivisionProof:
    """What the division searches settled."""

    actions: list[str] | None  # the best plan they found, if shorter than the one to beat
    makespan: int | None  # its steps, or the plan to beat's if they found none shorter
    proven: bool  # no plan is shorter than `makespan` (with makespan None: no plan exists)
    time_s: float
    # divisions (those in which each arm can carry its parts), searched, settled by their bound, unsettled,
    # search_peak_mb (the largest search's peak memory)
    stats: dict = field(default_factory=dict)
    log: str = ""  # the last search's Fast Downward log


def prove(task: Task, divisions: Divisions, to_beat: int | None, time_limit: float | None = None,
          memory_limit_mb: int | None = None, on_plan=None, parallel: int | None = None) -> DivisionProof:
    """Search the divisions whose bound is below `to_beat` (steps; None: every division with
    a finite bound) as the module text says. on_plan(actions) is called with every plan
    shorter than all before it."""
    started = time.perf_counter()
    best = float("inf") if to_beat is None else to_beat
    bounds = divisions.bounds
    order = sorted(np.flatnonzero(np.isfinite(bounds)), key=lambda d: (bounds[d], divisions.tours[:, d].sum()))
    queue = [d for d in order if bounds[d] < best]
    parallel = min(parallel or os.cpu_count() or 1, max(len(queue), 1))
    share = max(1, memory_limit_mb // parallel) if memory_limit_mb else None
    stats = {"divisions": len(order), "searched": 0, "settled by bound": len(order) - len(queue), "unsettled": 0}
    actions, log = None, ""
    running: dict[int, PlannerRun] = {}
    with tempfile.TemporaryDirectory(prefix="pickplan-divisions-") as tmp:
        try:
            while queue or running:
                while queue and len(running) < parallel:
                    d = queue.pop(0)
                    if bounds[d] >= best:  # a plan found since rules it out
                        stats["settled by bound"] += 1
                        continue
                    running[d] = _start(task, divisions, d, best, Path(tmp) / str(d), share)
                    stats["searched"] += 1
                for d, run in list(running.items()):
                    ended = run.poll()
                    for plan in run.new_plans():
                        if len(plan) // COST_PER_STEP < best:
                            actions, best = plan, len(plan) // COST_PER_STEP
                            if on_plan is not None:
                                on_plan(actions)
                    layer = run.f_layer()
                    beaten = bounds[d] >= best or layer is not None and layer >= COST_PER_STEP * best
                    if ended or beaten:
                        if ended and not beaten and run.outcome(run.plans_seen > 0) not in _SETTLED:
                            stats["unsettled"] += 1
                        run.kill()
                        log, peak = run.log(), run.peak_mb()
                        stats["search_peak_mb"] = max(stats.get("search_peak_mb", 0), peak or 0)
                        del running[d]
                if time_limit is not None and time.perf_counter() - started > time_limit:
                    stats["unsettled"] += len(running) + sum(bounds[d] < best for d in queue)
                    break
                time.sleep(0.02)
        finally:
            for run in running.values():
                run.kill()
    makespan = None if best == float("inf") else int(best)
    return DivisionProof(actions, makespan, stats["unsettled"] == 0, time.perf_counter() - started, stats, log)


# A search ends settled when it found its division's least plan (below the bound) or showed
# that there is none below the bound (A* with a bound says "no solution" then, exit 12).
_SETTLED = (Outcome.SOLVED_OPTIMALLY, Outcome.UNSOLVABLE)


def _start(task: Task, divisions: Divisions, d: int, best: float, folder: Path, memory_limit_mb: int | None):
    pickers = {p.name: int(a) for p, a in zip(divisions.pieces, divisions.arm_of[d])}
    sas = joint_sas(task, SEARCH.sas_collisions, pickers=pickers)
    bound = "" if best == float("inf") else f", bound={COST_PER_STEP * int(best)}"
    config = dataclasses.replace(SEARCH, search=f"astar({ARM_PDBS}{bound})")
    folder.mkdir(parents=True)
    path = folder / "task.sas"
    path.write_text(sas.text)
    return PlannerRun.start(config, [path], folder / "run", memory_limit_mb, sas)
