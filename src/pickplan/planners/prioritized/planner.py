"""Prioritized planning (`--engine prioritized`), one arm at a time: a good plan for up to
about ten parts from small optimal searches, in numpy (no planner process).

1. Every part goes to one arm, in each of a few allocations of the parts to the arms
   (pickplan.planners.bounds.candidate_allocations: the one in which the busiest arm has the
   least work, its approaches and carries, and those of the least tour bounds); steps 2-4
   plan each (one per core at a time) and the shortest plan wins.
2. The busier arm's least tour over its parts alone (the other arm parked, no collisions)
   comes from the tour bound's Held-Karp table (pickplan.planners.bounds.tour_order), between
   its waypoints one of the ways of the least moves (pickplan.task.task.move_path): no search.
3. The other arm's plan is made around that tour, the leader following it and waiting
   wherever it may (pickplan.planners.prioritized.around: breadth-first searches in numpy):
   first with the other arm's parts in the order it would take alone (tens of milliseconds),
   then, where that plan is longer than the longer of the two tours (which no plan around
   the tour can beat), with its order free: the least makespan around the tour (up to
   around.MAX_ANY_ORDER_PARTS parts; about a tenth of a second on ten parts).
   Neither goes on once it has shown that it cannot beat the shortest plan so far, nor
   past the time limit.
4. If the plan is more than LEADER_SLACK times the leader's tour or the lower bound (the
   leader is in the way), or there is none, step 3 runs again with the other arm leading;
   the shorter plan wins. A tour that leaves the other arm no room for one of its picks or
   drops (the leader, waits and all, never clear of that waypoint long enough: _leaves_room)
   is not planned around.

The plan is checked against the full scene like every other plan. It is not optimal
(the leader's tour is chosen blind to the other arm, the allocations are guesses), but
close on most instances: the published 10-part instance in mode 4 gets 76 steps, the
optimum is 73 (docs/performance.md). It comes with the full task's lower bound.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from pickplan.errors import InputError
from pickplan.planners.base import combined_failure, combined_solution
from pickplan.planners.bounds import (
    MAX_TOUR_PARTS,
    RELAY_CANDIDATES,
    Candidate,
    candidate_allocations,
    relay_candidates,
    tour_order,
)
from pickplan.planners.fast_downward.process import cores
from pickplan.planners.outcome import Outcome, search_entry
from pickplan.planners.prioritized.around import (
    MAX_ANY_ORDER_PARTS,
    around_in_any_order,
    around_in_order,
    joint_tour,
    may_wait_after,
    one_blas_thread,
)
from pickplan.task.step_model import PHASE_STEPS
from pickplan.task.task import Task, move_path

Step = tuple  # (kind, phase, part, cell after the step), as pickplan.encodings.decode.steps_from_actions gives them
# A plan longer than this times the larger of its leader's tour and the lower bound (the leader
# is in the way): try the other arm as the leader too.
LEADER_SLACK = 1.2
# Allocations planned, the best plan kept (candidate_allocations: the balanced one, then those of
# the least tour bounds). Neither measure sees the arms' interference, so one allocation alone
# can be twice the optimum where the interference decides the best one; with four, prioritized
# planning's plans stay within 1.14x the optimum on 6-10 parts (docs/performance.md).
ALLOCATIONS_TRIED = 4


def solve_prioritized(
    prepared,
    *,
    time_limit: float | None = None,
    allocations_tried: int | None = None,
    shorter_than: int | None = None,
    on_plan: Callable | None = None,
):
    """Prioritized planning's plan (see the module text); with `shorter_than`, only a plan of
    fewer steps counts: an allocation whose bound is no less is not planned, and a search around a tour
    stops as soon as it has shown that it holds none (no plan then). on_plan(plan), if given,
    gets each allocation's plan that is shorter than all before it, checked, as soon as it
    is made (one call at a time, from the threads planning allocations)."""
    task = prepared.task
    if len(task.arms) > 2:
        from pickplan.planners.prioritized.arms_in_turn import solve_arms_in_turn  # (it builds on this module)

        return solve_arms_in_turn(
            prepared,
            time_limit=time_limit,
            allocations_tried=allocations_tried,
            shorter_than=shorter_than,
            on_plan=on_plan,
        )
    if prepared.pddl.encoding != "joint":
        raise InputError("prioritized planning plans two arms in the joint encoding (--encoding joint)")
    started = time.perf_counter()
    if task.relays:  # (each part handed over gets a relay cell; its legs are planned like parts)
        if prepared.allocations is None:
            raise InputError("prioritized planning: parts handed over need every allocation's bound (few routes)")
        allocations = relay_candidates(task, prepared.allocations, allocations_tried or RELAY_CANDIDATES)
    else:
        allocations = candidate_allocations(task, allocations_tried or ALLOCATIONS_TRIED, prepared.allocations)
    for allocation in allocations:
        for n, arm in enumerate(task.arms):
            if (count := len(allocation_legs(task, allocation)[n])) > MAX_TOUR_PARTS:
                raise InputError(
                    f"prioritized planning: at most {MAX_TOUR_PARTS} parts per arm, and its allocation of "
                    f"the parts gives {arm.name} {count}"
                )
    # One allocation per core at a time (numpy works outside the interpreter's lock). The shortest
    # plan so far is the one to beat: an allocation whose bound is no less is not planned, and a search
    # around a tour stops once it has shown that it holds nothing shorter.
    workers = max(1, min(len(allocations), cores()))  # (no allocation to plan: no plan, below)
    deadline = None if time_limit is None else started + time_limit
    counts = float("inf") if shorter_than is None else shorter_than  # a plan counts below this many steps
    shortest = _Shortest()
    shortest.offer(counts)
    reported = _Shortest()  # the shortest plan given to on_plan

    def report(steps: list[dict], how: str, tours: list[int | None]) -> None:
        """An allocation's plan as soon as it is made: the one to beat, and to on_plan if it is
        shorter than all before it (one report at a time)."""
        shortest.offer(len(steps))
        if on_plan is not None:
            with reported.lock:
                if len(steps) < min(reported.steps, counts):
                    reported.steps = len(steps)
                    on_plan(
                        combined_solution(
                            prepared, steps, "prioritized", _config("one allocation", how), started, {"tours": tours}
                        ).plan
                    )

    def attempt(allocation: Candidate) -> _Attempt | None:
        if allocation.bound is not None and shortest.steps < float("inf") and allocation.bound >= shortest.steps:
            return None
        return _plan_allocation(prepared, allocation, deadline, shortest, report)

    with one_blas_thread(), ThreadPoolExecutor(workers) as pool:  # (the searches' small matrix products)
        try:
            tries = [t for t in pool.map(attempt, allocations) if t is not None]
        except BaseException:  # Ctrl-C: the other threads' searches stop at their next frame
            shortest.offer(-float("inf"))
            raise
    planned = [t for t in tries if t.steps is not None]
    which = {0: "none planned: every allocation's bound too high", 1: "one allocation"}.get(
        len(tries), f"the best of {len(tries)} allocations"
    )
    stats = {"allocations tried": len(tries), "searches": [searched([t.counts for t in tries], started)]}
    if not planned:
        if any(t.timed_out for t in tries):
            return combined_failure(
                prepared,
                Outcome.TIMEOUT,
                "prioritized",
                f"parts allocated to the arms ({which}): out of time",
                started,
                stats,
            )
        shorter = "" if shorter_than is None else f" shorter than {shorter_than} steps"
        return combined_failure(
            prepared,
            Outcome.NO_PLAN,
            "prioritized",
            f"parts allocated to the arms ({which}): no plan{shorter}",
            started,
            stats,
        )
    best = min(planned, key=lambda t: len(t.steps))
    stats = {"tours": best.tours} | stats
    return combined_solution(prepared, best.steps, "prioritized", _config(which, best.how), started, stats)


def _config(which: str, how: str) -> str:
    return f"parts allocated to the arms ({which}), each arm's tour the least alone (Held-Karp), {how}"


class _Shortest:
    """The steps of the shortest plan found so far, shared by the threads planning allocations."""

    def __init__(self):
        self.steps = float("inf")
        self.lock = threading.Lock()

    def offer(self, steps: float) -> None:
        with self.lock:
            self.steps = min(self.steps, steps)


@dataclass
class _Attempt:
    """Prioritized planning's plan for one allocation of the parts."""

    steps: list[dict] | None  # None: no plan
    how: str
    tours: list[int | None]  # each arm's tour (None: it cannot deliver its parts alone)
    timed_out: bool = False  # a search around a tour stopped at the deadline
    counts: dict = field(default_factory=dict)  # its searches around a tour: states expanded and generated


def _plan_allocation(
    prepared,
    allocation: Candidate,
    deadline: float | None,
    shortest: _Shortest,
    report: Callable[[list[dict], str, list], None],
) -> _Attempt:
    """Steps 2-4 of the module text for one allocation (none of its searches around a tour goes
    on once it has shown that it cannot beat `shortest`, or past the deadline);
    report(steps, how, tours) gets each plan it makes that is shorter than its plans before."""
    task = prepared.task
    legs = allocation_legs(task, allocation)
    tours = [tour_alone(task, n, legs[n]) for n in range(len(task.arms))]
    tours = [tour if tour is None else _step_aside(task, n, tour, legs[n]) for n, tour in enumerate(tours)]
    lengths = [None if t is None else len(t) for t in tours]
    steps, how = None, ""

    def found(plan: list[dict] | None, made: str) -> None:
        nonlocal steps, how
        if plan is not None and (steps is None or len(plan) < len(steps)):
            steps, how = plan, made
            report(steps, how, lengths)

    # The busier arm leads, and the other arm's plan is made around its tour: first in the
    # order it would take alone, then, unless that plan is as short as the longer tour (no
    # plan around the tour is shorter), in the best order. If that plan is much longer than
    # it should be or none exists, the other arm leads as well, and the shorter plan wins.
    if None in tours:
        return _Attempt(None, "", lengths)  # an arm cannot deliver its parts alone (no plan follows)
    counts: dict = {}
    busier = int(allocation.work[1] > allocation.work[0])
    for leader in (busier, 1 - busier):
        follower = 1 - leader
        if len(tours[leader]) >= shortest.steps or not _leaves_room(task, leader, tours[leader], legs[follower]):
            continue  # (no plan around this tour is shorter, or none follows it at all)
        around = f"{task.arms[follower].name}'s plan made around {task.arms[leader].name}'s tour"
        leading = joint_tour(task, leader, tours[leader])
        try:
            found(
                around_in_order(
                    task,
                    [leader],
                    leading,
                    follower,
                    delivery_order(legs[follower], tours[follower]),
                    lambda: shortest.steps,
                    deadline,
                    counts=counts,
                ),
                f"{around}, its parts in the order it would take alone",
            )
            if (steps is None or len(steps) > max(lengths)) and len(legs[follower]) <= MAX_ANY_ORDER_PARTS:
                found(
                    around_in_any_order(
                        task,
                        [leader],
                        leading,
                        follower,
                        legs[follower],
                        lambda: shortest.steps,
                        deadline,
                        counts=counts,
                    ),
                    f"{around}, its parts in the best order",
                )
        except TimeoutError:
            return _Attempt(steps, how, lengths, timed_out=True, counts=counts)
        if steps is not None and len(steps) <= LEADER_SLACK * max(len(tours[leader]), prepared.lower_bound):
            break
    return _Attempt(steps, how, lengths, counts=counts)


def searched(counted: list[dict], started: float) -> dict:
    """Prioritized planning's statistics entry: the states its searches around a tour expanded and generated."""
    work = {k: sum(c.get(k, 0) for c in counted) for k in ("expanded", "generated")}
    return search_entry("prioritized", **work, search_s=round(time.perf_counter() - started, 6))


def allocation_legs(task: Task, allocation: Candidate) -> list[list]:
    """Each arm's parts (or legs, where parts are handed over) in the allocation."""
    if allocation.legs is not None:
        return allocation.legs
    return [[p for p in task.parts if allocation.arm_of.get(p.name) == n] for n in range(len(task.arms))]


def delivery_order(legs: list, tour: list[Step]) -> list:
    """The arm's parts (legs) in the order its tour delivers them."""
    by_name = {leg.name: leg for leg in legs}
    return [by_name[part] for kind, phase, part, _ in tour if kind == "drop" and phase == PHASE_STEPS]


def tour_alone(task: Task, arm: int, parts: list) -> list[Step] | None:
    """The arm's least tour over its parts (or legs) alone (the steps an optimal search on its
    task alone would find, the other arm parked and no collisions, without the search), as
    steps: to each part's pick, the pick's three phases, on to its place, the drop's. None if
    it cannot deliver them."""
    order = tour_order(task, arm, parts)
    if order is None:
        return None
    grid, spec = task.grid, task.arms[arm]
    steps, here = [], grid.flat(spec.start)
    done = {"pick": 0, "drop": 0}  # phases of the first part's pick and drop done at the start
    if spec.holding is not None:
        done["pick"] = PHASE_STEPS
    if spec.underway is not None:
        done[spec.underway.kind] = spec.underway.phase
    for n, part in enumerate(parts[k] for k in order):
        for kind, cell in (("pick", part.pick), ("drop", part.place)):
            start = done[kind] if n == 0 else 0
            if start == PHASE_STEPS:
                continue
            way = move_path(grid, task.moves, spec, here, grid.flat(cell))
            steps += [("move", 0, None, grid.cell(c)) for c in way]
            steps += [(kind, phase, part.name, cell) for phase in range(start + 1, PHASE_STEPS + 1)]
            here = grid.flat(cell)
    if spec.park is not None:  # (on to where it ends the plan)
        way = move_path(grid, task.moves, spec, here, grid.flat(spec.park))
        steps += [("move", 0, None, grid.cell(c)) for c in way]
    return steps


def _step_aside(task: Task, arm: int, tour: list[Step], legs: list) -> list[Step]:
    """The tour, and where it ends at a relay cell it leaves a part at, on to the nearest waypoint
    clear of it (so that the other arm can pick the part up there)."""
    grid, spec = task.grid, task.arms[arm]
    if spec.park is not None or not tour:  # (a tour to a park ends there)
        return tour
    if not any(leg.place == tour[-1][3] and leg.place != _place_of(task, leg) for leg in legs):
        return tour
    here = grid.flat(tour[-1][3])
    free = task.free(0, 1) if arm == 0 else task.free(0, 1).T  # [this arm's waypoint, the other's]
    moves = task.arm_distances(arm)[here]
    clear = np.flatnonzero(free[:, here] & np.isfinite(moves))
    if not len(clear):
        return tour
    away = int(clear[np.argmin(moves[clear])])
    return tour + [("move", 0, None, grid.cell(c)) for c in move_path(grid, task.moves, spec, here, away)]


def _place_of(task: Task, leg) -> tuple:
    """The place of the part a leg carries (where a leg ends elsewhere, it hands the part over there)."""
    return task.part(leg.name).place


def _leaves_room(task: Task, leader: int, tour: list[Step], parts: list) -> bool:
    """Whether the leader's tour leaves the other arm room for each pick and drop of its
    parts: an arm picking or dropping at a waypoint is there at four step ends in a row (it
    arrives, then three phases), and the leader meanwhile either waits at one waypoint of
    its tour (after a step it may wait after) or goes on along it, clear of that waypoint
    each time. Where some pick or drop has neither, no plan follows the tour, and a search
    around it would take up to a few tenths of a second on ten parts only to show that."""
    grid = task.grid
    along = np.array([grid.flat(task.arms[leader].start), *(grid.flat(cell) for *_, cell in tour)])
    may_wait = may_wait_after(joint_tour(task, leader, tour), task.arms[leader].underway is None)
    free = task.free(0, 1) if leader == 1 else task.free(0, 1).T  # [the other arm's waypoint, the leader's]
    for part in parts:
        for cell in (c for c in (part.pick, part.place) if c is not None):
            clear = free[grid.flat(cell), along]
            if not (clear & may_wait).any() and not (np.convolve(clear, np.ones(4), "valid") == 4).any():
                return False
    return True
