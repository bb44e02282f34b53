"""Prioritized planning for any number of arms (`--engine prioritized` beyond two arms): the
arms planned one at a time, each around the joint plan of those before it.

The arms are planned on the task without the waypoints an arm can never be at (its body meets
another arm's wherever that one is: pickplan.task.task.without_blocked_waypoints), so that an arm
planned first does not pass where no arm after it could be.

1. Every part goes to one arm (pickplan.planners.bounds.candidate_allocations: the allocation
   of the least longest tour, the partition bound's, where the parts are few enough; the
   balanced one by the arms' work), and each arm's least tour over its parts alone comes from
   the tour bound's Held-Karp table, as with two arms (pickplan.planners.prioritized.planner).
2. The arms are ranked by their tours, the longest first (it decides the makespan; the
   others fit around it), arms without parts last (they only keep out of the way).
3. The first arm follows its tour; each next arm's least plan is made around the joint plan
   of the arms before it (pickplan.planners.prioritized.around: those arms follow their
   plan together and wait together wherever none is in the middle of a pick or drop; a drop
   of theirs onto a part this arm picks waits for its pick, and one onto a part of an arm
   planned later is left for that arm's turn), first with its parts in the order of its own
   tour, then, if that plan is longer than both the plan so far and its own tour and it has at
   most ANY_ORDER_PARTS parts, with the order free. The plan with it is the next arm's leader.
4. Where an arm has no plan around the others (they never leave it room), it is moved to the
   front of the ranking and the arms are planned again, up to RANKINGS_TRIED rankings; where
   none has a plan, the same again with every arm going back to its start at the end (an arm
   that ends its tour where it blocks the parts of the arms after it then leaves).

Arms that never meet (no waypoint pair of theirs too close: every pair free) do not slow each
other down here: each plan around the others is then its own least. The plan is checked
against the full scene and comes with the full task's lower bound; it is optimal when it
meets that bound.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

from pickplan.errors import InputError
from pickplan.planners.base import Prepared, Solution, combined_failure, combined_solution
from pickplan.planners.bounds import MAX_TOUR_PARTS, Candidate, candidate_allocations
from pickplan.planners.outcome import Outcome
from pickplan.planners.prioritized.around import (
    around_in_any_order,
    around_in_order,
    joint_tour,
    one_blas_thread,
)
from pickplan.planners.prioritized.planner import allocation_legs, delivery_order, searched, tour_alone
from pickplan.task.task import Task, without_blocked_waypoints

# Rankings of the arms tried per allocation: the first by tour length, then each arm that found
# no plan around the arms before it moved to the front.
RANKINGS_TRIED = 4
# The order-free search around the arms before: up to this many parts of the arm (its rows grow
# with every set of the arm's parts: 28,672 loads at 12).
ANY_ORDER_PARTS = 12
# Allocations planned, the shortest plan kept: the partition bound's (the least longest tour)
# and the balanced one (the busiest arm's work the least).
ALLOCATIONS_TRIED = 2


def solve_arms_in_turn(
    prepared: Prepared,
    *,
    time_limit: float | None = None,
    allocations_tried: int | None = None,
    shorter_than: int | None = None,
    on_plan: Callable | None = None,
) -> Solution:
    """Prioritized planning's plan for any number of arms (the module text); with `shorter_than`,
    only a plan of fewer steps counts. on_plan(plan) gets each allocation's plan that is shorter
    than those before it, checked."""
    task = prepared.task
    if task.relays:
        raise InputError("prioritized planning of more than two arms plans no parts handed over between arms")
    started = time.perf_counter()
    deadline = None if time_limit is None else started + time_limit
    allocations = candidate_allocations(task, allocations_tried or ALLOCATIONS_TRIED, prepared.allocations)
    planned = without_blocked_waypoints(task)
    best: list[dict] | None = None
    how = ""
    limit = float("inf") if shorter_than is None else shorter_than
    timed_out = False
    counts: dict = {}  # the searches' states expanded and generated

    def bound() -> float:  # a plan counts below this many steps
        return limit if best is None else min(limit, len(best))

    with one_blas_thread():
        for allocation in allocations:
            if allocation.bound is not None and allocation.bound >= bound():
                continue
            try:
                steps, ranking = _plan_allocation(planned, allocation, bound, deadline, counts)
            except TimeoutError:
                timed_out = True
                break
            if steps is not None and (best is None or len(steps) < len(best)):
                best, how = steps, f"the arms in turn ({', '.join(task.arms[a].name for a in ranking)})"
                if on_plan is not None:
                    on_plan(combined_solution(prepared, best, "prioritized", _config(how), started, {}).plan)
    stats = {"allocations tried": len(allocations), "searches": [searched([counts], started)]}
    if best is None:
        outcome = Outcome.TIMEOUT if timed_out else Outcome.NO_PLAN
        shorter = "" if shorter_than is None else f" shorter than {shorter_than}"
        why = "out of time" if timed_out else f"no plan{shorter}"
        config = f"{_config('the arms in turn')}: {why}"
        return combined_failure(prepared, outcome, "prioritized", config, started, stats)
    return combined_solution(prepared, best, "prioritized", _config(how), started, stats)


def _config(how: str) -> str:
    return f"parts allocated to the arms, each arm's tour the least alone (Held-Karp), {how}, each around those before"


def _plan_allocation(
    task: Task, allocation: Candidate, bound: Callable[[], float], deadline: float | None, counts: dict
) -> tuple[list[dict] | None, list[int]]:
    """Steps 2-4 of the module text for one allocation: the joint steps and the ranking that made
    them (None: no ranking tried has a plan shorter than bound())."""
    legs = allocation_legs(task, allocation)
    for n, arm in enumerate(task.arms):
        if len(legs[n]) > MAX_TOUR_PARTS:
            raise InputError(
                f"prioritized planning: at most {MAX_TOUR_PARTS} parts per arm, and its allocation of the parts "
                f"gives {arm.name} {len(legs[n])}"
            )
    ranking: list[int] = []
    for variant in (task, _homed(task)):
        tours = [tour_alone(variant, n, legs[n]) for n in range(len(task.arms))]
        if any(t is None for t in tours):
            return None, []  # (an arm cannot deliver its parts alone)
        ranking = sorted(range(len(task.arms)), key=lambda n: (not legs[n], -len(tours[n]), n))
        tried = []
        while len(tried) < RANKINGS_TRIED and ranking not in tried:
            tried.append(ranking)
            steps, stuck = _plan_ranking(variant, ranking, legs, tours, bound, deadline, counts)
            if steps is not None:
                return steps, ranking
            if stuck is None:
                break  # (no shorter plan: another ranking would not beat the bound either)
            ranking = [stuck, *(n for n in ranking if n != stuck)]
    return None, ranking


def _homed(task: Task) -> Task:
    """The task with every arm that may end anywhere ending where it starts: an arm planned
    before others then leaves the waypoints it ends at, where it may block their parts, and
    goes back to where they found it."""
    return replace(task, arms=tuple(a if a.park is not None else replace(a, park=a.start) for a in task.arms))


def _plan_ranking(
    task: Task,
    ranking: list[int],
    legs: list[list],
    tours: list[list],
    bound: Callable[[], float],
    deadline: float | None,
    counts: dict,
) -> tuple[list[dict] | None, int | None]:
    """The arms planned in the ranking's order: the joint steps, or None and the first arm that has no
    plan around those before it (None where the plan so far is no shorter than the bound)."""
    first = ranking[0]
    if len(tours[first]) >= bound():
        return None, None
    plan = joint_tour(task, first, tours[first])
    for k, follower in enumerate(ranking[1:], start=1):
        leaders = ranking[:k]
        later = frozenset(leg.name for n in ranking[k + 1 :] for leg in legs[n])
        order = delivery_order(legs[follower], tours[follower])
        found = around_in_order(task, leaders, plan, follower, order, bound, deadline, later, counts)
        longer = found is None or len(found) > max(len(plan), len(tours[follower]))
        if longer and 1 < len(legs[follower]) <= ANY_ORDER_PARTS:
            beat = bound if found is None else lambda found=found: min(bound(), len(found))  # (only a shorter one)
            freed = around_in_any_order(task, leaders, plan, follower, legs[follower], beat, deadline, later, counts)
            if freed is not None and (found is None or len(freed) < len(found)):
                found = freed
        if found is None:
            # (where the plan so far or the arm's own tour reaches the bound, no ranking helps)
            return None, follower if max(len(plan), len(tours[follower])) < bound() else None
        plan = found
    return plan, None
