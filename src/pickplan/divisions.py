"""The least makespan of two arms, proven over the divisions of the parts (`--planner
optimal` on two arms, up to 12 parts).

Every plan divides the parts between the arms: the arm that drops a part is the arm that
picked it, as drops happen only at the part's place. So the least makespan is the least,
over the divisions, of the least makespan of the division's task, in which each part may be
picked only by its own arm; and no division's is below its tour bound
(pickplan.bounds.division_bounds: each arm's least tour over its parts alone).

The divisions are searched together in passes (pickplan.division_search: breadth first over
both arms' states, in numpy and scipy.sparse), each pass for a plan of fewer steps than
`shorter`, one more each pass, from the least bound + 1 on: a pass searches every division
whose bound is below `shorter`, the searches stopping at the bound's frame. A pass that
finds nothing shows that no plan has fewer than `shorter` steps; so the first plan found
is the least (it has shorter - 1 steps), and a plan to beat (U steps) is the least once the
pass for U has found none. Each pass is split between the cores (threads; its divisions
dealt out by the states each searched in the pass before), and when one finds a plan the
others stop.

Each pass searches again what the last one did, and more: one more step of room for the
arms' interference (on the sweep's hardest instance, 3/10/2, the last passes 2.5-2.7 times
the states of the one before: docs/benchmarks.md, session 12). The memory limit is on
pickplan's own process (resident), as the searches run in it. Fast Downward's A* on each
division's task, in step through the f layers, is pickplan.divisions_fd (`--planner
optimal-fd`): the same proofs, about twice as slow on the sweep; the tests hold the two to
the same optima.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np

from .bounds import Divisions
from .division_search import ArmStates, DivisionSearch
from .planner import cores
from .task import Task


@dataclass
class DivisionProof:
    """What the division searches settled."""

    steps: list[dict] | None  # the best plan they found (joint steps), if shorter than the one to beat
    makespan: int | None  # its steps, or the plan to beat's if they found none shorter
    proven: bool  # no plan is shorter than `makespan` (with makespan None: no plan exists)
    time_s: float
    # divisions (those in which each arm can carry its parts), searched, unsettled, passes, states searched,
    # search_arrays_mb (the most the searches' arrays held at once: an estimate, below the process's resident
    # memory); divisions_fd: settled by bound, sent back, search_peak_mb (the largest search process's peak)
    stats: dict = field(default_factory=dict)
    log: str = ""  # divisions_fd: the last search's Fast Downward log
    out_of_time: bool = False  # stopped at the time limit


def prove(task: Task, divisions: Divisions, to_beat: int | None, time_limit: float | None = None,
          memory_limit_mb: int | None = None, on_plan: Callable[[list[dict]], None] | None = None,
          parallel: int | None = None) -> DivisionProof:
    """Search the divisions for a plan shorter than `to_beat` (steps; None: any plan) as the
    module text says. on_plan(steps) is called with the plan found, if any. A pass that runs
    past the time limit, or during which pickplan's process holds more than the memory limit
    (resident), leaves the proof unsettled."""
    started = time.perf_counter()
    deadline = None if time_limit is None else started + time_limit
    bounds = divisions.bounds
    order = sorted(np.flatnonzero(np.isfinite(bounds)), key=lambda d: (bounds[d], divisions.tours[:, d].sum()))
    best = float("inf") if to_beat is None else to_beat
    parallel = parallel or cores()
    max_bytes = None if memory_limit_mb is None else memory_limit_mb * 2 ** 20
    stats = {"divisions": len(order), "searched": 0, "unsettled": 0, "passes": 0, "states": 0}
    models: dict[tuple, ArmStates] = {}

    def model(arm: int, d: int) -> ArmStates:  # (the same parts on an arm: the same model)
        parts = tuple(np.flatnonzero(divisions.arm_of[d] == arm))
        if (arm, parts) not in models:
            models[(arm, parts)] = ArmStates(task, arm, [divisions.pieces[k] for k in parts])
        return models[(arm, parts)]

    steps, out_of_time = None, False
    work: dict[int, int] = {}  # division -> the states its last pass searched
    shorter = int(bounds[order[0]]) + 1 if order else None  # (None: no division lets the arms deliver)
    while shorter is not None and shorter <= best:
        in_pass = [d for d in order if bounds[d] < shorter]
        groups = [[(d, model(0, d), model(1, d)) for d in group] for group in _groups(in_pass, work, parallel)]
        stats["searched"] = len(in_pass)
        try:
            steps, searches = _run_pass(task, groups, shorter, deadline, max_bytes)
        except (TimeoutError, MemoryError) as stopped:
            out_of_time = isinstance(stopped, TimeoutError)
            stats["unsettled"] = int(sum(bounds[d] < best for d in order))
            break
        stats["passes"] += 1
        for group, search in zip(groups, searches):
            if search is not None:
                stats["states"] += search.states
                work.update(zip([d for d, *_ in group], search.states_of.tolist()))
        searches = [search for search in searches if search is not None]
        peak = sum(search.peak_bytes for search in searches) / 2 ** 20  # (the searches of a pass run side by side)
        stats["search_arrays_mb"] = round(max(stats.get("search_arrays_mb", 0), peak), 1)
        if steps is not None:
            best = len(steps)
            if on_plan is not None:
                on_plan(steps)
            break
        if len(in_pass) == len(order) and not any(search.cut for search in searches):
            break  # every division searched to its end, the bound in the way of none: no plan at all
        shorter += 1
    makespan = None if best == float("inf") else int(best)
    return DivisionProof(steps, makespan, stats["unsettled"] == 0, time.perf_counter() - started, stats,
                         out_of_time=out_of_time)


def _run_pass(task: Task, groups: list[list[tuple[int, ArmStates, ArmStates]]], shorter: int,
              deadline: float | None, max_bytes: int | None) -> tuple[list[dict] | None, list[DivisionSearch | None]]:
    """One pass: a search of each group's divisions for a plan of fewer than `shorter` steps,
    side by side (threads). The first plan found stops the others, and so does an error in
    one (raised once all have stopped, unless a plan was found) or an interrupt. The plan
    (of the lowest-numbered division, if two searches found one at once) and each group's
    search (None where it stopped with an error after the plan was found)."""
    stop = threading.Event()
    found: list[tuple[int, list[dict]]] = []

    def search(group) -> DivisionSearch:
        divisions = [d for d, *_ in group]
        search = DivisionSearch(task, [(one, other) for _, one, other in group], max_bytes)
        try:
            result = search.run(lambda: 0 if stop.is_set() else shorter, deadline)
        except BaseException:
            stop.set()  # (the others stop too; the error is raised once all have)
            raise
        if result is not None:
            found.append((divisions[result[0]], result[1]))
            stop.set()
        return search

    with ThreadPoolExecutor(len(groups)) as pool:
        futures = [pool.submit(search, group) for group in groups]
        try:
            wait(futures)
        finally:  # (an interrupt: the searches stop at their next frame)
            stop.set()
    if found:
        return min(found, key=lambda plan: plan[0])[1], [f.result() if f.exception() is None else None for f in futures]
    return None, [f.result() for f in futures]


def _groups(divisions: list[int], work: dict[int, int], parallel: int) -> list[list[int]]:
    """The divisions dealt out to `parallel` searches of about the same work: each pass
    searches about the same multiple of what the last did (new divisions, little), so the
    largest first, each to the search with the least so far."""
    groups: list[list[int]] = [[] for _ in range(min(parallel, len(divisions)))]
    load = [0] * len(groups)
    for d in sorted(divisions, key=lambda d: -work.get(d, 1)):
        least = load.index(min(load))
        groups[least].append(d)
        load[least] += work.get(d, 1)
    return groups
