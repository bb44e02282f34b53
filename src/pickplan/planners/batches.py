"""Many parts: plan a few at a time and chain the plans (fast's plans beyond ten parts).

The parts are taken in batches of `size`, in an order in which no part is placed
where a later one still lies (a part whose pick waypoint is another part's place
goes first). Each batch is a scene of its own: the arms start where the previous
batch left them, and only the batch's parts are in it. The other parts cannot be
in the way: parts never block arms in the step model, and the order keeps every
place vacant when its part arrives. Each batch is planned by prioritized planning
(pickplan.planners.prioritized) and the steps are chained; the whole plan is then
checked against the full scene.

The plan is valid but not optimal (the arms never work on two batches at once),
and it comes with the full task's lower bound. Each batch's task is small, so
this reaches part counts where one search over all parts does not finish.
"""

from __future__ import annotations

import time

from pickplan.errors import InputError
from pickplan.plan.model import steps_of
from pickplan.planners.base import Prepared, combined_failure, combined_solution, prepare, time_left
from pickplan.planners.fast_downward.process import largest_peak
from pickplan.planners.outcome import searches_of
from pickplan.planners.prioritized.planner import solve_prioritized
from pickplan.scene.scene import Arm


def batch_order(task) -> list[str]:
    """Part names in an order that never places a part where a later one still lies, the parts
    the arms have at the start (in a hand, or a pick of them under way) as early as that allows."""
    had = {a.holding or a.underway.part for a in task.arms if a.holding or a.underway}
    remaining = sorted(task.pending, key=lambda p: p.name not in had)
    order = []
    while remaining:
        free = next((p for p in remaining if not any(o.pick == p.place for o in remaining if o is not p)), None)
        if free is None:
            names = ", ".join(p.name for p in remaining)
            raise InputError(
                f"pieces: {names} wait for each other's places (a cycle); batches cannot order them: "
                "use --planner optimal, fast or anytime"
            )
        order.append(free.name)
        remaining.remove(free)
    return order


def solve_in_batches(prepared: Prepared, size: int, time_limit: float | None = None, layers: int | None = None):
    """`layers`: the travel layers the batches may use (default: the scene's); their plans are
    checked against the scene as it is."""
    if size < 1:
        raise InputError(f"--batch-size: must be at least 1, got {size}")
    scene, task = prepared.scene, prepared.task
    order = batch_order(task)
    specs = {p.name: p for p in scene.parts}
    arms = scene.arms  # the first batch starts as the scene does, with the parts the arms have
    had = {a.in_hand or a.underway.piece for a in arms if a.in_hand or a.underway}
    first_size = max([size] + [order.index(name) + 1 for name in had])
    started = time.perf_counter()
    steps, makespans, searched = [], [], []
    for first in (starts := [0, *range(first_size, len(order), size)]):
        names = order[first : first + (first_size if first == 0 else size)]
        parts = [specs[n] for n in names]
        if first != starts[-1]:  # (the arms go to their parks after the last batch)
            arms = [a.model_copy(update={"park_mm": None}) for a in arms]
        sub = scene.model_copy(update={"arms": arms, "parts": parts, "layers": layers or scene.layers})
        batch = solve_prioritized(prepare(sub, prepared.database), time_limit=time_left(time_limit, started))
        if batch.plan is None:
            return combined_failure(
                prepared,
                batch.outcome,
                "batches",
                batch.search.config,
                started,
                {"batches": makespans, "searches": _batch_searches([*searched, batch.search.stats])},
                batch.search.log,
            )
        steps += steps_of(batch.plan)
        makespans.append(batch.plan.makespan)
        searched.append(batch.search.stats)
        ends = batch.plan.frames[-1].arms  # (empty-handed and idle: every plan ends so)
        arms = [  # (a stopped arm stays stopped; each goes to its park after the last batch)
            Arm(name=a.name, start_mm=ends[a.name].cell_mm, stopped=a.stopped, park_mm=a.park_mm) for a in scene.arms
        ]
    narrowed = f", travelling in the bottom {layers} of {task.layers} layers" if layers and layers < task.layers else ""
    config = f"{size} parts per batch{narrowed}, each by prioritized planning"
    stats = {"batches": makespans, "order": order, "searches": _batch_searches(searched)} | largest_peak(searched)
    return combined_solution(prepared, steps, "batches", config, started, stats)


def _batch_searches(searched: list[dict]) -> list[dict]:
    """Each batch's searches (their stats), named by their batch."""
    return [
        entry | {"search": f"batch {n}: {entry['search']}"}
        for n, stats in enumerate(searched, start=1)
        for entry in searches_of(stats)
    ]
