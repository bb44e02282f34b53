"""The least makespan of two arms, proven over the allocations of the parts to the arms
(`--engine allocation`; `--planner optimal` on two arms, up to 12 parts).

Every plan allocates the parts to the arms (divides them between the arms): the arm that
drops a part is the arm that picked it, as drops happen only at the part's place. So the
least makespan is the least, over the allocations, of the least makespan of the
allocation's task, in which each part may be picked only by its own arm; and no
allocation's is below its tour bound (pickplan.planners.bounds.allocation_bounds: each arm's
least tour over its parts alone).

The allocations are searched together in passes (pickplan.planners.allocation.joint_search:
breadth first over both arms' states, in numpy and scipy.sparse), each pass for a plan of
fewer steps than `shorter`, from the least bound + 1 on, one step more each pass (more
where the passes stop growing: SLOW_GROWTH): a pass searches every allocation whose bound
is below `shorter`, all of them frame by frame in one search, so the first plan it finds is
the least of them all, and none outside it is shorter. A pass that finds nothing shows that
no plan has fewer than `shorter` steps; a plan to beat (U steps) is the least once the pass
for U has found none. Each pass is split between the cores (threads; its allocations dealt
out by the states each searched in the pass before), and when one finds a plan the others
stop.

Each pass searches again what the last one did, and more: one more step of room for the
arms' interference, which the bounds do not see, so the last passes hold most of the work
(docs/performance.md). The memory limit is on pickplan's own process (resident), as the
searches run in it. Fast Downward's A* on each allocation's task, in step through the f
layers, is pickplan.planners.allocation.fast_downward (`--engine allocation-fd`): the same
proofs, about twice as slow; the tests hold the two to the same optima.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np

from pickplan.planners.allocation.joint_search import AllocationSearch, ArmStates
from pickplan.planners.allocation.relay_search import RelaySearch
from pickplan.planners.bounds import Allocations
from pickplan.planners.fast_downward.process import cores
from pickplan.planners.outcome import search_entry
from pickplan.task.task import Task

# A pass that searched less than this times the states of the one before (the bound barely
# holds the searches back any more: their states are running out, as where no plan exists)
# lets the next go twice as far beyond it as the last went (a plan found is the least all the
# same: a pass searches every allocation that could hold a shorter one). While the bound holds
# the searches back, one more step of room multiplies the states searched (2.5x or more); where
# no plan exists the growth sinks towards 1x, and one step per pass would take dozens of passes
# to exhaust the allocations (docs/performance.md, "Where the arms' interference dominates").
SLOW_GROWTH = 1.25


@dataclass
class AllocationProof:
    """What the allocation searches settled."""

    steps: list[dict] | None  # the best plan they found (joint steps), if shorter than the one to beat
    makespan: int | None  # its steps, or the plan to beat's if they found none shorter
    proven: bool  # no plan is shorter than `makespan` (with makespan None: no plan exists)
    time_s: float
    # divisions (the allocations in which each arm can carry its parts), searched, unsettled, passes, states
    # searched, search_arrays_mb (the most the searches' arrays held at once: an estimate, below the process's
    # resident memory); allocation-fd's: settled by bound, sent back, search_peak_mb (the largest search
    # process's peak)
    stats: dict = field(default_factory=dict)
    log: str = ""  # allocation-fd: the last search's Fast Downward log
    out_of_time: bool = False  # stopped at the time limit
    out_of_memory: bool = False  # stopped at the memory limit


def prove(
    task: Task,
    allocations: Allocations,
    to_beat: int | None,
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    on_plan: Callable[[list[dict]], None] | None = None,
    parallel: int | None = None,
    on_bound: Callable[[int], None] | None = None,
) -> AllocationProof:
    """Search the allocations for a plan shorter than `to_beat` (steps; None: any plan) as the
    module text says. on_plan(steps) is called with the plan found, if any; on_bound(n) at each
    pass, no plan having fewer than n steps. A pass that runs
    past the time limit, or during which pickplan's process holds more than the memory limit
    (resident), leaves the proof unsettled."""
    started = time.perf_counter()
    deadline = None if time_limit is None else started + time_limit
    bounds = allocations.bounds
    order = ranked(allocations)
    best = float("inf") if to_beat is None else to_beat
    parallel = parallel or cores()
    max_bytes = None if memory_limit_mb is None else memory_limit_mb * 2**20
    stats = {"allocations": len(order), "searched": 0, "unsettled": 0, "passes": 0, "states": 0}
    model = ArmModels(task, allocations)

    steps, out_of_time, out_of_memory = None, False, False
    expanded = generated = 0
    work: dict[int, int] = {}  # allocation -> the states its last pass searched
    searched_last, step = None, 1  # the states of the pass before; how far the next one goes beyond
    floor = int(bounds[order[0]]) if order else None  # no plan is shorter (None: no allocation lets the arms deliver)
    shorter = floor + 1 if order else None
    while shorter is not None and shorter <= best:
        if on_bound is not None:
            on_bound(floor)
        in_pass = [d for d in order if bounds[d] < shorter]
        groups = [[(d, model(0, d), model(1, d)) for d in group] for group in deal_out(in_pass, work, parallel)]
        stats["searched"] = len(in_pass)
        found, searches, stopped = run_pass(task, groups, shorter, floor, deadline, max_bytes)
        stats["passes"] += 1
        for group, search in zip(groups, searches):
            if search is not None:
                stats["states"] += search.states
                expanded, generated = expanded + search.expanded, generated + search.generated
                work.update(zip([d for d, *_ in group], search.states_of.tolist()))
        searches = [search for search in searches if search is not None]
        peak = sum(search.peak_bytes for search in searches) / 2**20  # (the searches of a pass run side by side)
        stats["search_arrays_mb"] = round(max(stats.get("search_arrays_mb", 0), peak), 1)
        if found is not None:
            steps, best = found, len(found)
            if on_plan is not None:
                on_plan(steps)
        if stopped is not None and (found is None or len(found) > floor):  # (else found is the least anyway)
            out_of_time, out_of_memory = isinstance(stopped, TimeoutError), isinstance(stopped, MemoryError)
            stats["unsettled"] = int(sum(bounds[d] < best for d in order))
            break
        if found is not None:
            break
        if len(in_pass) == len(order) and not any(search.cut for search in searches):
            break  # every allocation searched to its end, the bound in the way of none: no plan at all
        if shorter >= best:
            break  # (none shorter than the plan to beat)
        searched = sum(search.states for search in searches)
        step = 2 * step if searched_last and searched < SLOW_GROWTH * searched_last else 1
        searched_last, floor, shorter = searched, shorter, min(shorter + step, best)
    makespan = None if best == float("inf") else int(best)
    elapsed = time.perf_counter() - started
    counts = dict(ground_actions=model.n_steps, expanded=expanded, generated=generated, search_s=round(elapsed, 6))
    stats["searches"] = [search_entry("allocation", **counts)]
    return AllocationProof(
        steps,
        makespan,
        stats["unsettled"] == 0,
        elapsed,
        stats,
        out_of_time=out_of_time,
        out_of_memory=out_of_memory,
    )


def ranked(allocations: Allocations) -> list[int]:
    """The allocations in which each arm can deliver its parts, least tour bound first (ties: the
    least total of the arms' tours)."""
    bounds = allocations.bounds
    return sorted(np.flatnonzero(np.isfinite(bounds)), key=lambda d: (bounds[d], allocations.tours[:, d].sum()))


class ArmModels:
    """Each arm's states in each allocation, made once per set of legs (allocations that give an
    arm the same legs share its model)."""

    def __init__(self, task: Task, allocations: Allocations):
        self.task, self.allocations = task, allocations
        self.models: dict[tuple, ArmStates] = {}

    @property
    def n_steps(self) -> int:
        """The arms' steps alone in the models made so far (ArmStates.n_steps)."""
        return sum(m.n_steps for m in self.models.values())

    def __call__(self, arm: int, d: int) -> ArmStates:
        legs = int(self.allocations.leg_bits[arm, d])
        if (arm, legs) not in self.models:
            self.models[(arm, legs)] = ArmStates(self.task, arm, self.allocations.legs_of(arm, d))
        return self.models[(arm, legs)]


def run_pass(
    task: Task,
    groups: list[list[tuple[int, ArmStates, ArmStates]]],
    shorter: int,
    floor: int,
    deadline: float | None,
    max_bytes: int | None,
):
    """One pass: a search of each group's allocations for a plan of fewer than `shorter` steps,
    side by side (threads), where no plan has fewer than `floor`. A plan found lowers the
    bound of the other searches to its length (a plan of `floor` steps stops them), and an
    error in one or an interrupt stops them all. (The least plan found, of the
    lowest-numbered allocation among equals; each group's search; the TimeoutError or
    MemoryError that stopped one, if any, where its search is None.) An interrupt is raised
    once all have stopped."""
    stop = threading.Event()
    lock = threading.Lock()
    shortest = [shorter]  # the bound: no plan found yet, or the shortest found
    found: list[tuple[int, int, list[dict]]] = []

    def search(group) -> AllocationSearch:
        allocations = [d for d, *_ in group]
        kind = RelaySearch if task.relays else AllocationSearch
        search = kind(task, [(one, other) for _, one, other in group], max_bytes)
        try:
            result = search.run(lambda: 0 if stop.is_set() else shortest[0], deadline)
        except BaseException:
            stop.set()  # (the others stop too)
            raise
        if result is not None:
            with lock:
                found.append((len(result[1]), allocations[result[0]], result[1]))
                shortest[0] = min(shortest[0], len(result[1]))
                if shortest[0] <= floor:
                    stop.set()
        return search

    with ThreadPoolExecutor(len(groups)) as pool:
        futures = [pool.submit(search, group) for group in groups]
        try:
            wait(futures)
        finally:  # (an interrupt: the searches stop at their next frame)
            stop.set()
    errors = [f.exception() for f in futures if f.exception() is not None]
    if any(not isinstance(e, (TimeoutError, MemoryError)) for e in errors):
        raise next(e for e in errors if not isinstance(e, (TimeoutError, MemoryError)))
    searches = [f.result() if f.exception() is None else None for f in futures]
    return (min(found)[2] if found else None), searches, (errors[0] if errors else None)


def deal_out(allocations: list[int], work: dict[int, int], parallel: int) -> list[list[int]]:
    """The allocations dealt out to `parallel` searches of about the same work: each pass
    searches about the same multiple of what the last did (new allocations, little), so the
    largest first, each to the search with the least so far."""
    groups: list[list[int]] = [[] for _ in range(min(parallel, len(allocations)))]
    load = [0] * len(groups)
    for d in sorted(allocations, key=lambda d: -work.get(d, 1)):
        least = load.index(min(load))
        groups[least].append(d)
        load[least] += work.get(d, 1)
    return groups
