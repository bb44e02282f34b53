"""One arm and its parts as the breadth-first searches see it (prioritized planning's searches
around a tour, pickplan.planners.prioritized.around, and the allocation searches,
pickplan.planners.allocation.joint_search): its waypoints, its loads, the columns of its states, its moves
and its least steps left alone.

A load is the set of the arm's parts delivered and the one in its hand, if any; with the
order free every such pair is a load (28,672 at 12 parts), along an order only its prefixes.
A column is where the arm is at a step end: one of its W waypoints, or a phase done of a
pick (W + 2 k + phases - 1, at part k's pick) or of a drop (W + 2 m + phases - 1, at the
place of the part in hand). The third phase of a pick or drop ends it: the arm is at that
waypoint again with the next load.

Where parts are handed over between arms, the arm's "parts" are legs (pickplan.task.task.Leg):
a leg picked where the arm before it left it has, instead of its pick columns, two per relay
cell j (relay_pick_column(j) + phases - 1: which part, the relay cell's says, so the arm's
legs share them); a leg left at a relay cell for the arm after it is dropped at any of them
(relay_drop_column(j) + phases - 1). The relay cells are the arm's R waypoints relay_w, those
of all its legs.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pickplan.task.task import Task, TaskPart, arm_moves, move_distances

Bound = float | Callable[[], float]  # a plan counts if it has fewer steps (a callable is asked at every frame)


class ArmSpace:
    """Arm `arm` of the task with `parts` to deliver (those already at their place are dropped),
    in any order or along the order given (in_order; a part in the arm's hand at the start comes
    first). `possible` is False where it cannot grip at some pick or place, or where a part in its
    hand is not among its parts; then nothing else is set. start_load and start (a column) are the
    arm's state at the start: a part in its hand, a pick or drop under way."""

    def __init__(self, task: Task, arm: int, parts: list[TaskPart], in_order: bool):
        grid, spec = task.grid, task.arms[arm]
        self.name = spec.name
        self.parts = parts = [p for p in parts if not p.delivered_at_start]
        self.cells = cells = np.flatnonzero(spec.usable)  # the arm's waypoints, numbered 0..W-1 here
        self.number = number = np.full(grid.n_cells, -1)
        number[cells] = np.arange(len(cells))
        names = [p.name for p in parts]
        first = spec.holding or (spec.underway.part if spec.underway is not None else None)
        self.possible = all(spec.grip[grid.flat(c)] for p in parts for c in (p.pick, p.place) if c is not None)
        self.possible &= first is None or first in names
        if not self.possible:
            return
        if in_order and first is not None:  # (the part it has must be delivered first)
            self.parts = parts = [parts[names.index(first)], *(p for p in parts if p.name != first)]
        W, m = len(cells), len(parts)
        self.from_relay = np.array([bool(p.pick_relays) for p in parts], bool)  # picked where another arm left it
        self.to_relay = np.array([bool(p.place_relays) for p in parts], bool)  # left for another arm
        in_hand = np.array([p.pick is None for p in parts], bool) & ~self.from_relay  # never picked: in its hand
        self.fixed_pick = ~in_hand & ~self.from_relay
        self.relay_w = number[sorted({c for p in parts for c in (*p.pick_relays, *p.place_relays)})]
        self.pick_w = np.array([0 if p.pick is None else number[grid.flat(p.pick)] for p in parts], dtype=np.intp)
        self.place_w = np.array([0 if p.place is None else number[grid.flat(p.place)] for p in parts], dtype=np.intp)
        # [leg, relay cell]: where a leg may be picked up, or left
        at = {w: j for j, w in enumerate(self.relay_w)}
        self.pick_at = np.zeros((m, len(self.relay_w)), bool)
        self.drop_at = np.zeros((m, len(self.relay_w)), bool)
        for k, p in enumerate(parts):
            self.pick_at[k, [at[number[c]] for c in p.pick_relays]] = True
            self.drop_at[k, [at[number[c]] for c in p.place_relays]] = True
        self._number_loads(m, in_order)
        self.after_pick[:, in_hand] = -1
        k = names.index(first) if first is not None and not in_order else 0
        job = spec.underway
        self.start_load = self.load_of[0, 1 + k] if spec.holding is not None else self.load_of[0, 0]
        self.start = number[grid.flat(spec.start)]  # its waypoint, else the column of the phases done:
        if job is not None and job.kind == "pick":
            self.start = W + 2 * k + job.phase - 1
        elif job is not None:
            self.start = W + 2 * m + job.phase - 1
        self.moves = np.zeros((W, W), np.float32)  # [from, to]: a move or a stay
        own = arm_moves(task.moves, spec)
        self.moves[number[own[:, 0]], number[own[:, 1]]] = 1
        np.fill_diagonal(self.moves, 1)
        # [column, column]: the moves and stays, and the second phases of a pick or drop
        R = len(self.relay_w)
        self.n_columns = W + 2 * m + 2 + 4 * R
        self.steps = np.zeros((self.n_columns, self.n_columns), np.float32)
        self.steps[:W, :W] = self.moves
        first_phase = W + np.arange(0, 2 * m + 2 + 4 * R, 2)
        self.steps[first_phase, first_phase + 1] = 1
        self._steps_left_alone(task, spec, in_order)

    def relay_pick_column(self, j):
        """The column of the first phase of a pick at relay cell j (the second is the next)."""
        return len(self.cells) + 2 * len(self.parts) + 2 + 2 * np.asarray(j)

    def relay_drop_column(self, j):
        """The column of the first phase of a drop at relay cell j."""
        return len(self.cells) + 2 * len(self.parts) + 2 + 2 * len(self.relay_w) + 2 * np.asarray(j)

    def _number_loads(self, m: int, in_order: bool) -> None:
        """delivered[load], carried[load]; load_of[delivered, carried + 1] -> load (-1: none);
        after_pick[load, k], the load once part k is picked (-1: it may not be picked next);
        after_drop[load], once the part in hand is dropped."""
        if in_order:
            prefix = (1 << np.arange(m + 1)) - 1  # parts[:n] delivered
            delivered = np.concatenate([prefix, prefix[:-1]])
            carried = np.concatenate([np.full(m + 1, -1), np.arange(m)])
        else:
            sets = np.arange(1 << m)
            free_of = [sets[(sets >> k & 1) == 0] for k in range(m)]
            delivered = np.concatenate([sets, *free_of])
            carried = np.concatenate([np.full(1 << m, -1), *(np.full(len(f), k) for k, f in enumerate(free_of))])
        self.delivered, self.carried = delivered.astype(np.int64), carried.astype(np.intp)
        self.n_loads = len(delivered)
        self.load_of = np.full((1 << m, m + 1), -1, np.intp)
        self.load_of[self.delivered, self.carried + 1] = np.arange(self.n_loads)
        self.after_pick = np.where((self.carried < 0)[:, None], self.load_of[self.delivered, 1:], -1)
        self.after_drop = np.full(self.n_loads, -1, np.intp)
        held = self.carried >= 0
        self.after_drop[held] = self.load_of[self.delivered[held] | 1 << self.carried[held], 0]
        self.done = self.load_of[(1 << m) - 1, 0]

    def end_columns(self, task: Task) -> np.ndarray:
        """The waypoints (columns) where the arm may end, its parts delivered: its park, or any."""
        park = task.arms[[a.name for a in task.arms].index(self.name)].park
        return np.arange(len(self.cells)) if park is None else self.number[[task.grid.flat(park)]]

    def has(self, k: int) -> np.ndarray:
        """bool [load]: part k delivered."""
        return (self.delivered >> k & 1) > 0

    def picked(self, k: int) -> np.ndarray:
        """bool [load]: part k picked (delivered or in hand)."""
        return self.has(k) | (self.carried == k)

    def own_picks(self, task: Task) -> dict[str, int]:
        """part name -> the arm's leg (index) that picks it where it lies at the start (the other
        legs of a part handed over pick it at a relay cell: they lift nothing off its start)."""
        lies = {p.name: p.pick for p in task.pending}
        return {p.name: k for k, p in enumerate(self.parts) if p.pick is not None and p.pick == lies.get(p.name)}

    def drops_alone(self, task: Task) -> tuple[np.ndarray, list[str | None]]:
        """The arm's own precedences of its drops: may_drop[load], a part in hand whose drop
        may start as far as the arm's own parts go (a part of its own lying at the place is
        delivered); and for each of its parts, the part of another arm lying at its place
        (None: none), whose pick the drop waits for."""
        lies_at = {p.pick: p.name for p in task.pending if p.pick is not None}
        own = self.own_picks(task)
        may_drop = self.carried >= 0
        others: list[str | None] = []
        for k, part in enumerate(self.parts):
            lying = lies_at.get(part.place)
            if lying in own:
                may_drop = may_drop & ((self.carried != k) | self.has(own[lying]))
            others.append(None if lying in own else lying)
        return may_drop, others

    def _steps_left_alone(self, task: Task, spec, in_order: bool) -> None:
        """The arm's least steps left alone, nothing in its way, for the searches' bound (on to its
        park at the end, if it has one: to_park[w]):
        to_pick[k, w] and to_place[k, w], the moves from waypoint w to part k's pick and
        place; idle_left[load, k], the steps from k's pick (k not yet picked, nothing in hand)
        to the end, inf where k may not be next; held_left[load], from the place of the part
        in hand (not yet dropped) to the end. With the order given the rest follows it; with
        the order free it comes from a Held-Karp table: onward[R, k], the least steps from
        k's place to deliver the set R, one part after another."""
        m, cells, R = len(self.parts), self.cells, len(self.relay_w)
        park = [] if spec.park is None else [task.grid.flat(spec.park)]
        targets = np.concatenate([cells[self.pick_w], cells[self.place_w], cells[self.relay_w], park]).astype(np.intp)
        to = move_distances(task.grid, task.moves[:, ::-1], spec, targets)[:, cells]  # (moves into the targets)
        self.to_park = to[2 * m + R] if park else np.zeros(len(cells))  # the moves left at the end
        to_relay = to[2 * m : 2 * m + R]  # [relay cell, w]

        def nearest(at: np.ndarray) -> np.ndarray:  # [leg, w]: moves from w to the nearest relay cell `at` allows
            return np.where(at[:, :, None], to_relay[None], np.inf).min(axis=1, initial=np.inf)

        self.to_pick = np.where(self.from_relay[:, None], nearest(self.pick_at), to[:m])
        self.to_place = np.where(self.to_relay[:, None], nearest(self.drop_at), to[m : 2 * m])
        # the pick's three phases, the carry (from the nearest place of a relay cell it is picked at), the drop's
        picked_at = np.where(self.from_relay[:, None], self.pick_at, np.arange(R)[None] < 0)
        carry = 2 * 3 + np.where(
            self.from_relay,
            np.where(picked_at, self.to_place[:, self.relay_w], np.inf).min(axis=1, initial=np.inf),
            self.to_place[np.arange(m), self.pick_w],
        )
        in_hand = ~self.fixed_pick & ~self.from_relay
        self.to_pick[in_hand], carry[in_hand] = np.inf, np.inf  # (never picked)
        # [k, j]: from k's place (the nearest relay cell it may be left at) to j's pick
        between = self.to_pick[:, self.place_w].T
        if R:
            via = np.where(self.drop_at[:, :, None], self.to_pick[:, self.relay_w].T[None], np.inf).min(axis=1)
            between = np.where(self.to_relay[:, None], via, between)
        parked = np.where(
            self.to_relay,
            np.where(self.drop_at, self.to_park[self.relay_w][None], np.inf).min(axis=1, initial=np.inf),
            self.to_park[self.place_w],
        )  # [k]: from k's place on to the park
        self.carry, self.between = carry, between
        if in_order:  # after the drop of parts[n], the rest in order
            rest = np.append(np.cumsum((between[np.arange(m - 1), np.arange(1, m)] + carry[1:])[::-1])[::-1], 0)
            rest += parked[-1] if m else 0
            onward = lambda left, k: rest[k]  # noqa: E731  (the set left is the order's tail)
        else:
            sets, bits = np.arange(1 << m), 1 << np.arange(m)
            has = (sets[:, None] & bits) > 0  # [set, k]
            table = np.zeros((1 << m, m))
            table[0] = parked  # (after the last drop, on to the park)
            size = has.sum(axis=1)
            for r in range(1, m + 1):
                done = sets[size == r]
                then = np.where(has[done], carry + table[done[:, None] & ~bits, np.arange(m)], np.inf)  # [set, j]
                table[done] = (then[:, None, :] + between[None]).min(axis=2)
            onward = lambda left, k: table[left, k]  # noqa: E731
        left = ((1 << m) - 1) & ~self.delivered  # [load]: the parts not delivered
        self.idle_left = np.full((self.n_loads, m), np.inf)
        loads, k = np.nonzero(self.after_pick >= 0)
        self.idle_left[loads, k] = carry[k] + onward(left[loads] & ~(1 << k), k)
        held = np.flatnonzero(self.carried >= 0)
        self.held_left = np.full(self.n_loads, np.inf)
        self.held_left[held] = 3 + onward(left[held] & ~(1 << self.carried[held]), self.carried[held])
        # the same per column of a load's row: filled as loads are reached (most never are, with the order free)
        self._left_at = np.empty((self.n_loads, self.n_columns), np.float32)
        self._left_known = np.zeros(self.n_loads, bool)

    def left_at(self, loads: np.ndarray) -> np.ndarray:
        """float [row, column]: the arm's least steps left alone in each state of the rows'
        loads (at a waypoint, or in a phase of a pick or drop; inf where there is no such state)."""
        new = np.unique(loads[~self._left_known[loads]])
        if len(new):
            W, m = len(self.cells), len(self.parts)
            left = np.full((len(new), self.n_columns), np.inf, np.float32)
            held = self.carried[new] >= 0
            left[held, :W] = self.to_place[self.carried[new[held]]] + self.held_left[new[held], None]
            left[held, W + 2 * m] = self.held_left[new[held]] - 1
            left[held, W + 2 * m + 1] = self.held_left[new[held]] - 2
            R = len(self.relay_w)
            drops = self.relay_drop_column(np.arange(R))
            left[np.ix_(held, drops)] = self.held_left[new[held], None] - 1
            left[np.ix_(held, drops + 1)] = self.held_left[new[held], None] - 2
            idle = ~held
            left[idle, :W] = (self.to_pick[None] + self.idle_left[new[idle]][:, :, None]).min(axis=1, initial=np.inf)
            left[idle, W : W + 2 * m : 2] = self.idle_left[new[idle]] - 1
            left[idle, W + 1 : W + 2 * m : 2] = self.idle_left[new[idle]] - 2
            picks = self.relay_pick_column(np.arange(R))  # (whichever of the legs that may lie there)
            per_pick = np.where(self.pick_at.T[None], self.idle_left[new[idle]][:, None, :], np.inf).min(
                axis=2, initial=np.inf
            )
            left[np.ix_(idle, picks)] = per_pick - 1
            left[np.ix_(idle, picks + 1)] = per_pick - 2
            left[new == self.done, :W] = self.to_park
            self._left_at[new] = left
            self._left_known[new] = True
        return self._left_at[loads]
