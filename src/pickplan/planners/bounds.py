"""A cheap admissible lower bound on the makespan, from the task alone (no search).

Every argument ignores the other arms' obstruction (so it can only underestimate). Every
plan allocates the parts to the arms: a route for each part (pickplan.task.task.TaskPart.routes:
the arm that carries it alone, or the arms that hand it over in turn through relay cells), so
that each arm carries its legs (a part, or its share of a route: pickplan.task.task.Leg).
Each arm then does by itself at least the work of the best tour over its legs:

- the tour bound (at most MAX_ALLOCATIONS allocations, and MAX_TOUR_PARTS legs an arm may
  carry): an arm alone delivers its legs one after another (it holds one at a time): from
  its start to the first leg's pick, 3 steps to pick it, its carry to the place, 3 steps to
  drop it, on to the next leg's pick, and so on (where a leg is picked or dropped at a relay
  cell, the nearest one counts). The least such tour for every set of legs comes from one
  Held-Karp dynamic programme per arm (2^n sets x n last legs), which also keeps the one
  precedence an arm alone must obey: a part lying at another part's place is picked before
  that part is dropped. The makespan is at least the longest of the arms' least tours, for
  the best allocation.
- beyond MAX_ALLOCATIONS allocations (many arms), the same least longest tour over the
  allocations without listing them (partition_bound: up to MAX_PARTITION_PARTS parts, none
  handed over): a dynamic programme over the sets of parts, one arm at a time, of the least
  longest tour in which the arms so far deliver each set.
- beyond that, a looser one: every part p is carried by one arm a, which must reach p,
  pick it, carry it and drop it (at least min_a d_a(start_a, pick) + 3 + d_a(pick, place)
  + 3 steps); before picking p it arrives at p's pick from its start or from the place
  of another part, so it spends at least approach_a(p) = min(d_a(start_a, pick_p), min
  over other parts q of d_a(place_q, pick_p)) moving there, then 3 + d_a(pick, place) + 3
  steps on p itself, and the busiest arm's sum of these is at least the total divided
  by the number of arms. A part handed over counts its chain (relay_steps).

d_a is the number of moves between two waypoints in arm a's reachable grid.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from pickplan.task.step_model import PHASE_STEPS
from pickplan.task.task import Task, TaskPart, move_distances, route_legs

MAX_ALLOCATIONS = 4096


MAX_TOUR_PARTS = 16  # tour_order's Held-Karp table: 2^n sets x n parts (8 MB at 16, ~40 MB while built)
# The partition bound's table: every set of parts with each of its subsets, 3^n pairs (531,441 at 12).
MAX_PARTITION_PARTS = 12


@dataclass(frozen=True)
class Allocations:
    """Every allocation of the parts still to deliver to the arms (a route for each: the arm that
    carries it alone, or the arms that hand it over in turn), with its tour bound."""

    parts: list[TaskPart]
    arm_of: np.ndarray  # int [allocation, part]: the arm that carries the part alone (-1: handed over)
    tours: np.ndarray  # float [arm, allocation]: the arm's least tour over its legs (inf: it cannot carry one)
    legs: list[list] = None  # per arm, every leg it may carry (a part, or a Leg of a route handing it over)
    leg_bits: np.ndarray = None  # int [arm, allocation]: the arm's legs in each (bit k: legs[arm][k])
    chains: np.ndarray = None  # float [allocation]: the longest chain of its routes that hand a part over

    @property
    def bounds(self) -> np.ndarray:
        """float [allocation]: no plan that allocates the parts so is shorter."""
        return np.maximum(self.tours.max(axis=0), self.chains)

    def legs_of(self, arm: int, allocation: int) -> list:
        """The legs the arm carries in the allocation."""
        bits = int(self.leg_bits[arm, allocation])
        return [leg for k, leg in enumerate(self.legs[arm]) if bits >> k & 1]


def makespan_lower_bound(task: Task, allocations: Allocations | None = None) -> int | None:
    """The bound; None where it proves that no plan exists: in every allocation some arm cannot
    deliver its parts in any order (parts that must each be picked before the other's drop).
    `allocations`: allocation_bounds(task), if already at hand."""
    allocations = allocations if allocations is not None else allocation_bounds(task)
    if allocations is not None:
        bound = allocations.bounds.min()
        return int(bound) if np.isfinite(bound) else None
    parts, finish, busy = _work(task)
    for n, part in enumerate(parts):  # a part handed over: the chain's steps, and the work its arms share
        if part.relayed:
            finish[:, n], busy[:, n] = relay_steps(task, part)
    parking = max(_park_moves(task, a, [])[1] for a in range(len(task.arms)))
    partition = partition_bound(task)
    if partition is not None and not np.isfinite(partition[0]):
        return None
    tours = 0 if partition is None else partition[0]
    return int(max(finish.min(axis=0).max(), math.ceil(busy.min(axis=0).sum() / len(task.arms)), parking, tours))


def partition_bound(task: Task) -> tuple[float, np.ndarray] | None:
    """The least, over the allocations of the parts still to deliver to the arms, of the longest of
    the arms' least tours (the tour bound), and an allocation that has it (int [part]: its arm);
    inf where no allocation lets each arm deliver its parts alone. A dynamic programme over sets
    instead of the allocations one by one: best[S], the least longest tour in which the first arms
    deliver the set S, is for one more arm the least over the subsets T of S it takes of the larger
    of best[S - T] and its own least tour over T. None beyond MAX_PARTITION_PARTS parts, or where
    parts are handed over."""
    parts = list(task.pending)
    if task.relays or len(parts) > MAX_PARTITION_PARTS:
        return None
    sets, taken, starts = _sets_and_subsets(len(parts))
    tours = [tour_steps(task, a, parts) for a in range(len(task.arms))]
    best = [tours[0]]
    for a in range(1, len(task.arms)):
        longest = np.maximum(best[-1][sets ^ taken], tours[a][taken])
        best.append(np.minimum.reduceat(longest, starts))
    full = (1 << len(parts)) - 1
    arm_of, left = np.zeros(len(parts), np.intp), full
    for a in range(len(task.arms) - 1, 0, -1):  # back through the table: each arm's subset of what is left
        subsets = taken[starts[left] : starts[left + 1] if left < full else len(taken)]
        mine = int(subsets[np.argmin(np.maximum(best[a - 1][left ^ subsets], tours[a][subsets]))])
        arm_of[(mine >> np.arange(len(parts))) & 1 > 0] = a
        left ^= mine
    return float(best[-1][full]), arm_of


def _sets_and_subsets(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (S, T) of a set of n bits and a subset of it, by S (and the index where each S
    begins): each bit outside S, in S only, or in T as well."""
    digits = np.arange(3**n)
    sets = np.zeros(3**n, np.int64)
    taken = np.zeros(3**n, np.int64)
    for k in range(n):
        digit = digits // 3**k % 3
        sets |= (digit > 0).astype(np.int64) << k
        taken |= (digit == 2).astype(np.int64) << k
    order = np.argsort(sets, kind="stable")
    sets, taken = sets[order], taken[order]
    return sets, taken, np.searchsorted(sets, np.arange(1 << n))


def relay_steps(task: Task, part: TaskPart) -> tuple[float, float]:
    """For a part that may be handed over: the least steps until it is delivered, and the least
    work its arms do on it together, over its routes (route_steps)."""
    steps = [route_steps(task, part, route) for route in part.routes]
    return min(t for t, _ in steps), min(w for _, w in steps)


def route_steps(task: Task, part: TaskPart, route: tuple[str, ...]) -> tuple[float, float]:
    """The least steps until the part is delivered along the route (each arm of a chain gets to
    the relay cell once the one before it has left: one step after its drop), and the least work
    its arms do on it together (carries, picks and drops; the caller spreads it over the arms)."""
    grid, names = task.grid, [a.name for a in task.arms]
    arms = [names.index(a) for a in route]
    d = [task.arm_distances(a) for a in arms]
    first = task.arms[arms[0]]
    picked = np.full(grid.n_cells, np.inf)  # [cell]: the least step at which the part is in hand there
    work = np.full(grid.n_cells, np.inf)  # [cell]: the least work on it until then, and its next drop
    if part.pick is None:  # (in the first arm's hand)
        picked[grid.flat(first.start)], work[grid.flat(first.start)] = 0, PHASE_STEPS
    else:  # (what is left of its pick, if that is under way)
        left = PHASE_STEPS - (first.underway.phase if first.underway is not None else 0)
        picked[grid.flat(part.pick)] = d[0][grid.flat(first.start), grid.flat(part.pick)] + left
        work[grid.flat(part.pick)] = left + PHASE_STEPS
    for n, arm in enumerate(arms):
        last = n == len(arms) - 1
        ends = [grid.flat(part.place)] if last else task.relays_between(arm, arms[n + 1])
        carried = (picked[:, None] + d[n][:, ends]).min(axis=0) + PHASE_STEPS  # dropped at each end
        carry_work = (work[:, None] + d[n][:, ends]).min(axis=0)
        if last:
            return float(carried.min()), float(carry_work.min())
        taker = task.arms[arms[n + 1]]
        arrive = d[n + 1][grid.flat(taker.start), ends]
        picked = np.full(grid.n_cells, np.inf)
        picked[ends] = np.maximum(carried + 1, arrive) + PHASE_STEPS
        work = np.full(grid.n_cells, np.inf)
        work[ends] = carry_work + 2 * PHASE_STEPS
    raise AssertionError("a route ends with the arm that places the part")


def allocation_bounds(task: Task) -> Allocations | None:
    """The tour bound of every allocation (None beyond MAX_ALLOCATIONS, or beyond MAX_TOUR_PARTS
    legs an arm may carry)."""
    parts = list(task.pending)
    names = [a.name for a in task.arms]
    routes = [p.routes for p in parts]
    if math.prod(len(r) for r in routes) > MAX_ALLOCATIONS:
        return None
    choices = list(itertools.product(*(range(len(r)) for r in routes)))  # (one, empty, where no part is left)
    route_of = np.array(choices, np.intp).reshape(len(choices), len(parts))
    legs: list[list] = [[] for _ in task.arms]
    leg_bits = np.zeros((len(task.arms), len(route_of)), np.int64)
    for n, part in enumerate(parts):
        for r, route in enumerate(part.routes):
            for arm, leg in zip(route, route_legs(task, part, route)):
                a = names.index(arm)
                if leg not in legs[a]:
                    legs[a].append(leg)
                leg_bits[a, route_of[:, n] == r] |= 1 << legs[a].index(leg)
    if max(len(arm_legs) for arm_legs in legs) > MAX_TOUR_PARTS:
        return None
    lasts = [_held_karp(task, a, legs[a])[0] if legs[a] else None for a in range(len(task.arms))]
    # an arm that takes parts handed over waits for them: its tours again, each pick of such a
    # leg no earlier than the other arm can have left it (and the others before it)
    releases = handed_releases(task, legs, [_dropped(last) for last in lasts])
    lasts = [
        last if r is None else _held_karp(task, a, legs[a], r)[0] for a, (last, r) in enumerate(zip(lasts, releases))
    ]
    tables = [_with_park(task, a, legs[a], last) for a, last in enumerate(lasts)]
    tours = np.stack([tables[a][leg_bits[a]] for a in range(len(task.arms))])
    # an arm's parts handed over still need the arms after it once the last is dropped (its tour
    # over those alone, and the part it has at the start, which comes first, ending with one of
    # them; then that one's tail; not where the arm goes on to a park after them)
    for a, arm in enumerate(task.arms):
        out = sum(1 << k for k, leg in enumerate(legs[a]) if leg.place_relays)
        if out and arm.park is None:
            tails = np.array([_tail(task, a, leg) if leg.place_relays else np.inf for leg in legs[a]])
            had = sum(1 << k for k in _first_parts(task, a, legs[a]) or [])
            handed = leg_bits[a] & out
            has = (handed[:, None] >> np.arange(len(legs[a]))) & 1 > 0
            after = np.where(has, lasts[a][handed | (leg_bits[a] & had)] + tails[None], np.inf).min(axis=1)
            tours[a] = np.maximum(tours[a], np.where(handed > 0, after, 0))
    alone = [[names.index(route[0]) if len(route) == 1 else -1 for route in r] for r in routes]
    arm_of = np.array([[alone[n][r] for n, r in enumerate(row)] for row in route_of], np.intp).reshape(route_of.shape)
    # (a part handed over: its chain of arms, each waiting for the one before it, which no tour sees)
    chain = [[route_steps(task, p, route)[0] if len(route) > 1 else 0 for route in p.routes] for p in parts]
    chains = np.array([max([chain[n][r] for n, r in enumerate(row)], default=0) for row in route_of], float)
    return Allocations(parts, arm_of, tours, legs, leg_bits, chains.reshape(len(route_of)))


@dataclass(frozen=True)
class Candidate:
    """An allocation of the parts still to deliver to the arms, worth planning."""

    arm_of: dict[str, int]  # part name -> the arm (index) that carries it (-1: handed over)
    work: list[float]  # each arm's approaches and carries, as in the looser bound
    bound: float | None  # no plan that allocates the parts so is shorter (None: beyond MAX_ALLOCATIONS)
    legs: list[list] | None = None  # where parts are handed over: each arm's legs, the relay cells chosen


def candidate_allocations(task: Task, count: int = 1, allocations: Allocations | None = None) -> list[Candidate]:
    """Up to `count` allocations worth planning. While there are at most MAX_ALLOCATIONS: first
    the balanced one (the busiest arm's work the least, ties to the least total), then those
    of the least tour bounds (ties to the least busiest arm's work), only allocations in which
    each arm can deliver its parts alone (not two that must trade places; where none can,
    the balanced one alone, which no plan follows). Neither measure sees the arms'
    interference, and each misleads on some instances: on some, prioritized planning's plan
    from the least-tours allocation is far above the optimum where the balanced one's is
    close, on others the other way round; hence both. Beyond MAX_ALLOCATIONS, one allocation
    whatever `count`, greedily: parts fewer arms can carry first, each to the arm whose work
    stays the smaller, after the allocation of the partition bound where that has one (up to
    `count` of the two). `allocations`: allocation_bounds(task), if at hand."""
    parts, _, busy = _work(task)
    allocations = allocations if allocations is not None else allocation_bounds(task)
    if allocations is not None:
        arm_of = allocations.arm_of
        per_arm = np.stack([np.where(arm_of == a, busy[a], 0).sum(axis=1) for a in range(len(task.arms))])
        feasible = np.isfinite(allocations.bounds)
        busiest = np.where(feasible, per_arm.max(axis=0), np.inf)
        balanced = np.lexsort((per_arm.sum(axis=0), busiest))[0]
        by_bound = [d for d in np.lexsort((busiest, allocations.bounds)) if feasible[d] and d != balanced]
        chosen = [(arm_of[d], allocations.bounds[d]) for d in [balanced, *by_bound][:count]]
    else:
        greedy, work = np.zeros(len(parts), np.intp), np.zeros(len(task.arms))
        for n in sorted(range(len(parts)), key=lambda n: np.isfinite(busy[:, n]).sum()):
            greedy[n] = np.argmin(work + busy[:, n])
            work[greedy[n]] += busy[greedy[n], n]
        chosen = [(greedy, None)]
        partition = partition_bound(task)
        if partition is not None and np.isfinite(partition[0]):  # (the least longest tour's first)
            chosen = [(partition[1], partition[0]), *chosen][: max(count, 1)]
    return [
        Candidate(
            {p.name: int(a) for p, a in zip(parts, arms)},
            [float(busy[a, arms == a].sum()) for a in range(len(task.arms))],
            None if bound is None else float(bound),
        )
        for arms, bound in chosen
    ]


# Prioritized planning plans each part handed over through one relay cell, chosen before it plans:
# each such part gets one of its RELAY_CELLS_EACH cells of the least carries (the giver's to the
# cell and the taker's from it; ties to the more even split), and the assignments of the least
# carries in all are planned, RELAY_CANDIDATES of them. The carries do not see where the arms
# meet: on parts handed over both ways a cell one step further is often several steps shorter
# in all (docs/performance.md, "Relays").
RELAY_CELLS_EACH = 3
RELAY_CANDIDATES = 12


def relay_candidates(task: Task, allocations: Allocations, count: int = RELAY_CANDIDATES) -> list[Candidate]:
    """Up to `count` candidates from the allocations of the least bounds where parts are handed
    over once (routes of two arms), each part handed over given one relay cell (RELAY_CELLS_EACH),
    one for each where there are enough, so that prioritized planning plans its legs like parts (the follower's pick
    of a leg left for it waits for the leader's drop: Leg.handed)."""
    grid = task.grid
    order = sorted(np.flatnonzero(np.isfinite(allocations.bounds)), key=lambda d: allocations.bounds[d])
    chosen = []
    for d in order:
        legs = [allocations.legs_of(a, d) for a in range(len(task.arms))]
        if any(leg.pick_relays and leg.place_relays for arm_legs in legs for leg in arm_legs):
            continue  # (a part handed over twice)
        options = {}  # part -> [(relay cell, carries)], the least carries first
        for a, arm_legs in enumerate(legs):
            for leg in (leg for leg in arm_legs if leg.place_relays):
                taker = next(b for b in range(len(legs)) if b != a and any(x.name == leg.name for x in legs[b]))
                start = grid.flat(task.arms[a].start if leg.pick is None else leg.pick)
                end = grid.flat(next(x for x in legs[taker] if x.name == leg.name).place)
                cells = list(leg.place_relays)
                give, take = task.arm_distances(a)[start, cells], task.arm_distances(taker)[cells, end]
                ranked = sorted(range(len(cells)), key=lambda n: (give[n] + take[n], abs(give[n] - take[n])))
                options[leg.name] = [(cells[n], give[n] + take[n]) for n in ranked[:RELAY_CELLS_EACH]]
        names = list(options)

        def shared_then_carries(assignment):  # (two parts through one cell wait for each other: last)
            return len(assignment) - len({cell for cell, _ in assignment}), sum(carries for _, carries in assignment)

        for assignment in sorted(itertools.product(*options.values()), key=shared_then_carries):
            cell_of = {name: cell for name, (cell, _) in zip(names, assignment)}
            fixed = [[_fixed(leg, cell_of, grid) for leg in arm_legs] for arm_legs in legs]
            work = [float(allocations.tours[a, d]) for a in range(len(task.arms))]
            arm_of = {p.name: int(allocations.arm_of[d, n]) for n, p in enumerate(allocations.parts)}
            chosen.append(Candidate(arm_of, work, float(allocations.bounds[d]), fixed))
            if len(chosen) == count:
                return chosen
    return chosen


def _fixed(leg, cell_of: dict[str, int], grid):
    """The leg with the relay cell chosen for its part: dropped there, or picked there once left."""
    if leg.place_relays:
        return replace(leg, place=grid.cell(cell_of[leg.name]), place_relays=())
    if leg.pick_relays:
        return replace(leg, pick=grid.cell(cell_of[leg.name]), pick_relays=(), handed=True)
    return leg


def tour_steps(task: Task, arm: int, parts: list[TaskPart]) -> np.ndarray:
    """float [2^n]: the least steps in which the arm alone delivers the parts of each set
    (bit k: parts[k]), inf where it cannot carry one of them."""
    return _with_park(task, arm, parts, _held_karp(task, arm, parts)[0] if parts else None)


def _with_park(task: Task, arm: int, parts: list[TaskPart], last: np.ndarray | None) -> np.ndarray:
    """The tours of a Held-Karp table (_held_karp's `last`), on to the arm's park after the last drop."""
    after, from_start = _park_moves(task, arm, parts)
    if last is None:
        return np.full(1, from_start)
    tours = (last + after).min(axis=1)
    tours[0] = from_start
    return tours


def _dropped(last: np.ndarray | None) -> np.ndarray:
    """[set]: the least step at which the arm has dropped the set (_held_karp's `last`; none: 0)."""
    if last is None:
        return np.zeros(1)
    dropped = last.min(axis=1)
    dropped[0] = 0
    return dropped


def _by_supersets(dropped: np.ndarray) -> np.ndarray:
    """[set]: the least of dropped[T] over the sets T that hold it. An arm has dropped a set of
    legs only once it has dropped some set T of legs holding it (the part it has at the start
    first, others between), which takes it at least dropped[T]."""
    least = dropped.copy()
    for k in range(int(len(least)).bit_length() - 1):
        without = np.flatnonzero((np.arange(len(least)) >> k & 1) == 0)
        least[without] = np.minimum(least[without], least[without | 1 << k])
    return least


def _tail(task: Task, arm: int, leg) -> float:
    """What a leg the arm leaves at a relay cell takes after its drop. Of two arms, the other
    takes it to its place: its pick, carry and drop, one step after the giver moves off, the two
    carries through one relay cell together at least their least sum (less the giver's carry to
    the nearest cell, which its tour counts already). Otherwise, or for a part in the giver's
    hand from where it starts, Leg.tail."""
    if len(task.arms) != 2 or leg.pick is None:
        return leg.tail
    cells, pick, place = list(leg.place_relays), task.grid.flat(leg.pick), task.grid.flat(task.part(leg.name).place)
    give, take = task.arm_distances(arm)[pick, cells], task.arm_distances(1 - arm)[cells, place]
    return max(leg.tail, 1 + 2 * PHASE_STEPS + float((give + take).min() - give.min()))


def handed_releases(task: Task, legs: list[list], delivered: list[np.ndarray]) -> list[np.ndarray | None]:
    """Per arm, float [2^n, n] over its legs (None: it takes no part handed over): the earliest
    step at which it may start to pick leg k at a relay cell, having picked the set of legs
    given (k among them). Every leg handed to it before and with k lies there only once the
    other arm has dropped them all and left, which it cannot do before its least tours over
    its legs that leave them (delivered[arm][set of its legs], _by_supersets) plus the step it
    takes to move off; the taker may not be at the cell before. (Two arms: the giver of a leg
    is the other.)"""
    if len(task.arms) != 2:
        return [None] * len(task.arms)
    out = []
    for a, arm_legs in enumerate(legs):
        giver = legs[1 - a]
        given = np.zeros(len(arm_legs), np.int64)  # bit of the giver's leg that leaves each of ours
        for k, leg in enumerate(arm_legs):
            if leg.pick_relays:
                given[k] = sum(1 << j for j, g in enumerate(giver) if g.name == leg.name and g.place_relays)
        if not given.any():
            out.append(None)
            continue
        sets = np.arange(1 << len(arm_legs))
        theirs = np.zeros(len(sets), np.int64)
        for k in np.flatnonzero(given):
            theirs |= np.where(sets >> k & 1 > 0, given[k], 0)
        waits = _by_supersets(delivered[1 - a])[theirs] + 1  # [set]: all of them left, the giver moved off
        out.append(np.where(given[None] > 0, waits[:, None], 0.0))
    return out


def tour_order(task: Task, arm: int, parts: list[TaskPart]) -> list[int] | None:
    """The order (indices into parts) in which the arm alone delivers all of them in the
    least steps (tour_steps' tour of the full set), None if it cannot. Followed back through
    the Held-Karp table: the last part, then a part before it whose steps add up, and so on."""
    if not parts:
        return []
    last, _, carry, between = _held_karp(task, arm, parts)
    done = (1 << len(parts)) - 1
    k = int(np.argmin(last[done] + _park_moves(task, arm, parts)[0]))
    if not np.isfinite(last[done, k]):
        return None
    order = [k]
    while (rest := done & ~(1 << k)) != 0:  # (the table's steps are whole numbers: exact sums)
        k = next(
            j for j in range(len(parts)) if rest >> j & 1 and last[rest, j] + between[j, k] + carry[k] == last[done, k]
        )
        order.append(k)
        done = rest
    return order[::-1]


def _held_karp(task: Task, arm: int, parts: list[TaskPart], release: np.ndarray | None = None):
    """float [2^n, n]: the least steps in which the arm alone delivers each set of parts with
    part k last (inf: not at all), built up by set size; and _distances' arrays. With
    `release` (tour_steps), it waits at k's pick until release[set, k] (earliest arrival is
    never worse: the table stays exact)."""
    n = len(parts)
    from_start, carry, between = _distances(task, arm, parts)
    bits = 1 << np.arange(n)
    # a part lying at another part's place must be picked before that part is dropped there
    blocked_by = np.array(
        [sum(int(bits[q]) for q, o in enumerate(parts) if o.place is not None and o.place == p.pick) for p in parts],
        dtype=np.int64,
    )
    last = np.full((1 << n, n), np.inf)
    last[bits, np.arange(n)] = first_part_steps(task, arm, parts, from_start, carry)
    if release is not None:  # (only legs handed over wait: never the part an arm has at the start)
        waits, first = release[bits, np.arange(n)], last[bits, np.arange(n)]
        last[bits, np.arange(n)] = np.where(waits > 0, np.maximum(first - carry, waits) + carry, first)
    sets = np.arange(1 << n)
    size = ((sets[:, None] >> np.arange(n)) & 1).sum(axis=1)
    for r in range(1, n):
        done = sets[size == r]
        # [set, k]: steps to deliver the set, then go on to k's pick and deliver k
        then = (last[done][:, :, None] + between[None]).min(axis=1)  # at k's pick
        rows, k = np.nonzero(((done[:, None] & bits) == 0) & ((done[:, None] & blocked_by) == 0))
        after = done[rows] | bits[k]
        arrive = then[rows, k] if release is None else np.maximum(then[rows, k], release[after, k])
        last[after, k] = np.minimum(last[after, k], arrive + carry[k])
    return last, from_start, carry, between


def first_part_steps(task: Task, arm: int, parts: list[TaskPart], from_start, carry) -> np.ndarray:
    """float [n]: the least steps in which the arm alone delivers each part first, from its state
    at the start: from its start to the pick, the carry; where it has a part already (in its
    hand, or a pick or drop of it under way) only that one, and only what is left of it."""
    spec, job = task.arms[arm], task.arms[arm].underway
    first = _first_parts(task, arm, parts)
    if first is None:
        return from_start + carry
    steps = np.full(len(parts), np.inf)  # (none where the part it has is not among these)
    for k in first:  # (the part, or its leg: whichever route an allocation takes)
        if job is not None and job.kind == "drop":
            steps[k] = PHASE_STEPS - job.phase
        else:  # (what is left of the pick, if under way), the carry from the start, the drop
            grid, left_of_pick = task.grid, 0 if job is None else PHASE_STEPS - job.phase
            moves = move_distances(grid, task.moves, spec, grid.flat(spec.start))[_ends(grid, parts[k])[1]].min()
            steps[k] = left_of_pick + moves + PHASE_STEPS
    return steps


def _park_moves(task: Task, arm: int, parts: list[TaskPart]) -> tuple[np.ndarray, float]:
    """The moves on to the arm's park at the end: from each part's place, and from its start
    (zeros where it has no park)."""
    grid, spec = task.grid, task.arms[arm]
    if spec.park is None:
        return np.zeros(len(parts)), 0.0
    into = move_distances(grid, task.moves[:, ::-1], spec, grid.flat(spec.park))  # (moves into the park)
    return np.array([into[_ends(grid, p)[1]].min() for p in parts]), float(into[grid.flat(spec.start)])


def _first_parts(task: Task, arm: int, parts: list[TaskPart]) -> list[int] | None:
    """The indices of the part the arm has at the start (in its hand, or a pick of it under way)
    among `parts` (the part itself, or its legs of several routes); None if it has none."""
    spec = task.arms[arm]
    first = spec.holding or (spec.underway.part if spec.underway is not None else None)
    if first is None:
        return None
    return [k for k, p in enumerate(parts) if p.name == first]


def _distances(task: Task, arm: int, parts: list[TaskPart]):
    """Per part (or leg), for one arm: moves from its start to the pick, steps to carry it
    (pick, move, drop), and [q, n] moves from q's place to n's pick (inf on the diagonal and
    for parts it cannot carry; a part in a hand at the start is never picked: inf to its pick;
    where a leg is picked or dropped at one of several relay cells, the nearest counts)."""
    grid, spec = task.grid, task.arms[arm]
    picks, places = zip(*(_ends(grid, p) for p in parts)) if parts else ((), ())
    in_hand = np.array([not cells for cells in picks], bool)
    cells = sorted({grid.flat(spec.start), *(c for ends in picks + places for c in ends)})
    column = {c: n for n, c in enumerate(cells)}
    d = move_distances(grid, task.moves, spec, cells)[:, cells]  # [from, to] among these cells

    def least(rows: list[list[int]], cols: list[list[int]]) -> np.ndarray:  # [row set, col set]: the least moves
        out = np.full((len(rows), len(cols)), np.inf)
        if all(len(a) <= 1 for a in rows + cols):  # (one cell each, or none: a table lookup)
            r, c = [n for n, a in enumerate(rows) if a], [k for k, b in enumerate(cols) if b]
            out[np.ix_(r, c)] = d[np.ix_([column[rows[n][0]] for n in r], [column[cols[k][0]] for k in c])]
            return out
        for n, a in enumerate(rows):
            for k, b in enumerate(cols):
                if a and b:
                    out[n, k] = d[np.ix_([column[c] for c in a], [column[c] for c in b])].min()
        return out

    carried = np.array([spec.name in p.carriers for p in parts], dtype=bool)
    from_start = np.where(carried & ~in_hand, least([[grid.flat(spec.start)]], list(picks))[0], np.inf)
    carry = np.where(in_hand, np.inf, 2 * PHASE_STEPS + np.diagonal(least(list(picks), list(places))))
    between = least(list(places), list(picks))
    np.fill_diagonal(between, np.inf)
    between[~carried] = np.inf
    between[:, ~carried | in_hand] = np.inf
    return from_start, carry, between


def _ends(grid, part) -> tuple[list[int], list[int]]:
    """The flat cells where a part (or leg) may be picked (none: it is in the arm's hand) and dropped."""
    picks = [grid.flat(part.pick)] if part.pick is not None else list(part.pick_relays)
    places = [grid.flat(part.place)] if part.place is not None else list(part.place_relays)
    return picks, places


def _work(task: Task):
    """The parts still to deliver and, per arm and part, the steps to finish it alone and the
    steps the arm is busy with it (inf: it cannot carry it)."""
    parts = list(task.pending)
    finish = np.full((len(task.arms), len(parts)), np.inf)
    busy = np.full((len(task.arms), len(parts)), np.inf)
    for a in range(len(task.arms)):
        from_start, carry, between = _distances(task, a, parts)
        first = first_part_steps(task, a, parts, from_start, carry)
        approach = np.minimum(from_start, between.min(axis=0, initial=np.inf))
        finish[a] = np.minimum(first, (first[:, None] + between).min(axis=0, initial=np.inf) + carry)
        busy[a] = approach + carry
        for k in _first_parts(task, a, parts) or []:
            busy[a, k] = first[k]  # (only what is left of it)
    return parts, finish, busy
