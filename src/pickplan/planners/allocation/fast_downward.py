"""The least makespan of two arms over the allocations of the parts to the arms, with Fast
Downward's A* on each allocation's task (`--engine allocation-fd`: the `allocation` engine,
pickplan.planners.allocation.prove, does the same proofs in numpy, about twice as fast; this
is their reference, on the task's SAS form).

An allocation's task is the joint task in which each part may be picked only by its own arm
(pickplan.encodings.sas.joint_sas, pickers=). On it A* with the maximum of per-arm pattern databases
(configuration fd:arm-pdbs: each arm's position, hand, stage and delivered parts, now all of
its own parts) knows each arm's exact remaining work alone, and has only the arms'
interference left to search.

1. A plan to beat: U steps, if any (pickplan.planners.strategies gives fast's plan to fast
   and anytime, and the prioritized plan to optimal only where it is at the lower bound:
   then nothing is searched).
2. Every allocation gets its tour bound (pickplan.planners.bounds.allocation_bounds); an
   allocation whose bound is U or more cannot hold a shorter plan and is never searched.
3. The others are searched by A* with bound 2U on the allocation's task (its operators cost
   1, one per arm and step: a plan of s steps costs 2s), one search running per core, in
   step through the f layers, as one A* over all allocations would: a search that starts
   a layer above the current limit is paused (SIGSTOP) until every live search has got
   that far; then the limit rises to the next layer and the searches go on (resumed, or
   started as the limit reaches their allocation's bound). So the first plan found is
   the least, and no allocation is searched deeper than the least plan needs. A plan
   lowers U; a search whose f layer (Fast Downward prints each) reaches 2U has shown
   that its allocation holds no plan shorter than U and is stopped, and so is one whose
   allocation's bound the lower U rules out.
4. When every allocation is settled, U is the least makespan. A search that runs out of
   memory or time leaves its allocation unsettled: the best plan then is no proof.

The paused searches may take PARKED_SHARE of the memory limit, the running ones share the
rest: past their share, the paused searches deepest in f are killed, and their allocations
start afresh once all others are settled. At most ALIVE_PER_CORE searches per core are
alive at once.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pickplan.encodings.decode import steps_from_actions
from pickplan.encodings.sas import COST_PER_STEP, joint_sas
from pickplan.planners.allocation.prove import AllocationProof
from pickplan.planners.bounds import Allocations
from pickplan.planners.fast_downward import watchdog
from pickplan.planners.fast_downward.configs import ARM_PDBS, CONFIGS
from pickplan.planners.fast_downward.process import PlannerRun, cores, log_stats
from pickplan.planners.outcome import Outcome, search_entry
from pickplan.task.task import Task

SEARCH = CONFIGS["fd:arm-pdbs"]
ALIVE_PER_CORE = 12  # searches alive (running or parked) per core; more allocations wait to start
PARKED_SHARE = 0.5  # of the memory limit, for the parked searches (the running ones share the rest)


def prove(
    task: Task,
    allocations: Allocations,
    to_beat: int | None,
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    on_plan: Callable[[list[dict]], None] | None = None,
    parallel: int | None = None,
) -> AllocationProof:
    """Search the allocations whose bound is below `to_beat` (steps; None: every allocation
    with a finite bound) as the module text says. on_plan(steps) is called with every plan
    shorter than all before it."""
    started = time.perf_counter()
    best = float("inf") if to_beat is None else to_beat
    bounds = allocations.bounds
    order = sorted(np.flatnonzero(np.isfinite(bounds)), key=lambda d: (bounds[d], allocations.tours[:, d].sum()))
    waiting = [d for d in order if bounds[d] < best]
    parallel = min(parallel or cores(), max(len(waiting), 1))
    share = max(1, int(memory_limit_mb * (1 - PARKED_SHARE) / parallel)) if memory_limit_mb else None
    stats = {
        "allocations": len(order),
        "searched": 0,
        "settled by bound": len(order) - len(waiting),
        "unsettled": 0,
        "sent back": 0,
    }
    actions, log, out_of_time = None, "", False
    running: dict[int, PlannerRun] = {}
    parked: dict[int, PlannerRun] = {}  # paused at an f layer above the limit
    deferred: dict[int, int] = {}  # allocations whose parked search was killed to free memory -> its f layer
    first_layer: set[int] = set()  # running searches in the layer they started in
    alive_max = ALIVE_PER_CORE * parallel
    limit = COST_PER_STEP * bounds[waiting[0]] if waiting else 0  # the f layer the searches may work in

    def ruled_out(d: int, run: PlannerRun | None = None) -> bool:
        layer = run.f_layer() if run is not None else None
        return bounds[d] >= best or layer is not None and layer >= COST_PER_STEP * best

    counts = dict(ground_actions=0, expanded=0, generated=0)  # over the searches, each on its allocation's grounding

    def settle(d: int, run: PlannerRun) -> None:
        nonlocal log
        run.kill()
        first_layer.discard(d)
        log = run.log()
        stats["search_peak_mb"] = max(stats.get("search_peak_mb", 0), run.peak_mb() or 0)
        for key, value in log_stats(log).items():  # (one stopped at its f bound: its last progress line)
            if key in ("expanded", "generated"):
                counts[key] += value

    with watchdog.temporary_folder("pickplan-allocations-") as tmp:
        try:
            while waiting or running or parked or deferred:
                if time_limit is not None and time.perf_counter() - started > time_limit:  # none starts late
                    left = [d for d in [*waiting, *deferred] if bounds[d] < best]
                    stats["unsettled"] += len(running) + len(parked) + len(left)
                    out_of_time = True
                    break
                for d in [d for d in [*waiting, *deferred] if ruled_out(d)]:  # by a plan found since
                    waiting.remove(d) if d in waiting else deferred.pop(d)
                    stats["settled by bound"] += 1
                for d in [d for d, run in parked.items() if ruled_out(d, run)]:
                    settle(d, parked.pop(d))
                may_start = len(running) + len(parked) < alive_max
                while len(running) < parallel:
                    resumable = [d for d, run in parked.items() if run.f_layer() <= limit]
                    startable = [d for d in waiting if COST_PER_STEP * bounds[d] <= limit] if may_start else []
                    # A plan at the limit itself ends every other search in its layer, and it may lie
                    # in a parked search or in a new one, which differs from task to task: where both
                    # wait, a core on each kind. Within a kind: of the parked
                    # searches the one that has met the least heuristic value (the nearest a goal
                    # has come), of the new ones the highest bound (the least room for the arms'
                    # interference).
                    kinds = {d in first_layer for d in running}  # True: a new search, False: a resumed one
                    choice = resumable + startable
                    if resumable and startable and True not in kinds:
                        choice = startable
                    elif resumable and startable and False not in kinds:
                        choice = resumable
                    if not choice:
                        break
                    d = min(choice, key=lambda d: (parked[d].least_h() or 0 if d in parked else 0, -bounds[d]))
                    if d in parked:
                        running[d] = parked.pop(d)
                        running[d].resume()
                    else:
                        waiting.remove(d)
                        folder = Path(tmp) / f"{d}-{stats['searched']}"
                        left = None if time_limit is None else time_limit - (time.perf_counter() - started)
                        running[d], operators = _start(task, allocations, d, best, folder, share, left)
                        counts["ground_actions"] += operators
                        first_layer.add(d)
                        stats["searched"] += 1
                        may_start = len(running) + len(parked) < alive_max
                if not running:  # every live search is past the limit: raise it to the next layer
                    nexts = [run.f_layer() for run in parked.values()]
                    nexts += [COST_PER_STEP * bounds[d] for d in waiting] if may_start else []
                    if nexts:
                        limit = min(nexts)
                    elif deferred:  # all else settled: the allocations sent back start again, and go
                        # deeper than they had got (so each time one is sent back, it has got further)
                        limit = max(limit, *deferred.values())
                        waiting, deferred = list(deferred), {}
                    continue
                for d, run in list(running.items()):
                    ended = run.poll()
                    for plan in run.new_plans():
                        if len(plan) // COST_PER_STEP < best:
                            actions, best = plan, len(plan) // COST_PER_STEP
                            if on_plan is not None:
                                on_plan(steps_from_actions(task, "joint", actions))
                    if ended or ruled_out(d, run):
                        if ended and not ruled_out(d, run) and run.outcome(run.plans_seen > 0) not in _SETTLED:
                            stats["unsettled"] += 1
                        settle(d, running.pop(d))
                    elif (layer := run.f_layer()) is not None and layer > limit:
                        run.pause()
                        parked[d] = running.pop(d)
                        first_layer.discard(d)
                # Over their share of the memory limit, the parked searches deepest in f go back: their
                # allocations start afresh once all others are settled (not sooner, or they could be
                # sent back again and again).
                while (
                    memory_limit_mb
                    and sum(r.sampled_peak_mb or 0 for r in parked.values()) > memory_limit_mb * PARKED_SHARE
                ):
                    d = max(parked, key=lambda d: parked[d].f_layer())
                    deferred[d] = parked[d].f_layer()
                    parked.pop(d).kill()
                    stats["sent back"] += 1
                time.sleep(0.01)
        finally:
            for run in (*running.values(), *parked.values()):
                run.kill()
    makespan = None if best == float("inf") else int(best)
    steps = None if actions is None else steps_from_actions(task, "joint", actions)
    elapsed = time.perf_counter() - started  # (the searches side by side, and paused: no sum of their own times)
    stats["searches"] = [search_entry("allocation-fd", **counts, search_s=round(elapsed, 6))]
    return AllocationProof(steps, makespan, stats["unsettled"] == 0, elapsed, stats, log, out_of_time)


# A search ends settled when it found its allocation's least plan (below the bound) or showed
# that there is none below the bound (A* with a bound says so with exit 13, which
# PlannerRun.outcome reads as unsolvable for a search that proves optimality).
_SETTLED = (Outcome.SOLVED_OPTIMALLY, Outcome.UNSOLVABLE)


def _start(
    task: Task,
    allocations: Allocations,
    d: int,
    best: float,
    folder: Path,
    memory_limit_mb: int | None,
    time_limit: float | None,
) -> tuple[PlannerRun, int]:
    """The search of allocation d, and its task's operators."""
    pickers = {p.name: int(a) for p, a in zip(allocations.parts, allocations.arm_of[d])}
    sas = joint_sas(task, SEARCH.sas_collisions, pickers=pickers)
    bound = "" if best == float("inf") else f", bound={COST_PER_STEP * int(best)}"
    config = dataclasses.replace(SEARCH, search=f"astar({ARM_PDBS}{bound})")
    folder.mkdir(parents=True)
    path = folder / "task.sas"
    path.write_text(sas.text)
    return PlannerRun.start(config, [path], folder / "run", memory_limit_mb, sas, time_limit), sas.n_operators
