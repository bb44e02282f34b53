"""The least plan over the few allocations of the parts to the arms with the least tour bounds
(`--engine best-allocations`; fast's plan on two arms where prioritized planning has none, or
one far from the lower bound).

Prioritized planning fixes one arm's tour, planned alone, and fits the other arm around it.
Where the arms' interference decides the plan (arms that start next to each other, parts dropped
where the other arm's parts lie), no tour planned alone may leave the other arm room, and every
allocation fails. This is the joint search of the allocation proof (pickplan.planners.allocation.joint_search:
breadth first over both arms' states) over the BEST_ALLOCATIONS allocations of the least bounds,
in passes for plans of fewer than lower bound + 1, + 2, + 4, ... steps (each pass prunes every
state that cannot end below its bound; doubling the room each pass keeps the passes few where
the interference puts the plan far above the bound): the first plan found is the least of those
allocations', both arms free. It proves nothing about the other allocations.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from pickplan.planners.allocation.prove import ArmModels, deal_out, ranked, run_pass
from pickplan.planners.bounds import Allocations
from pickplan.planners.fast_downward.process import cores
from pickplan.planners.outcome import search_entry
from pickplan.task.task import Task

# Allocations searched together. Neither tour bounds nor work see the interference that
# decides which allocation is best, so one alone can be far off; each more costs about as
# much again (docs/performance.md, "fast").
BEST_ALLOCATIONS = 2


@dataclass
class BestAllocationsPlan:
    """What the search found."""

    steps: list[dict] | None  # the least plan of the allocations searched, if shorter than the one to beat
    time_s: float
    out_of_time: bool = False  # stopped at the time limit (or the memory limit) before a plan
    stats: dict = field(default_factory=dict)  # allocations searched, states


def search_best_allocations(
    task: Task,
    allocations: Allocations,
    lower_bound: int,
    shorter_than: int | None = None,
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    count: int = BEST_ALLOCATIONS,
) -> BestAllocationsPlan:
    """The least plan over the `count` allocations of the least bounds, shorter than
    `shorter_than` steps (None: any), within the time limit and the memory limit (pickplan's
    own process, resident)."""
    started = time.perf_counter()
    chosen = ranked(allocations)[:count]
    model = ArmModels(task, allocations)
    groups = [[(d, model(0, d), model(1, d)) for d in group] for group in deal_out(chosen, {}, cores())]
    deadline = None if time_limit is None else started + time_limit
    max_bytes = None if memory_limit_mb is None else memory_limit_mb * 2**20
    most = float("inf") if shorter_than is None else shorter_than
    floor, room, steps, stopped, states = lower_bound, 1, None, None, 0
    expanded = generated = 0
    while steps is None and stopped is None and floor < most:
        bound = min(floor + room, most)
        steps, searches, stopped = run_pass(task, groups, bound, floor, deadline, max_bytes)
        states += sum(s.states for s in searches if s is not None)
        expanded += sum(s.expanded for s in searches if s is not None)
        generated += sum(s.generated for s in searches if s is not None)
        if steps is None and not any(s.cut for s in searches if s is not None):
            break  # (searched to the end: these allocations hold no plan)
        floor, room = bound, 2 * room
    elapsed = time.perf_counter() - started
    counts = dict(ground_actions=model.n_steps, expanded=expanded, generated=generated, search_s=round(elapsed, 6))
    stats = {"allocations": len(chosen), "states": states, "searches": [search_entry("best-allocations", **counts)]}
    return BestAllocationsPlan(steps, elapsed, steps is None and stopped is not None, stats)
