"""The least makespan over some allocations of the parts to the arms where parts are handed over
between the arms through relay cells: the allocation searches' breadth first
(pickplan.planners.allocation.joint_search) with where the handed-over parts lie as a third
part of each state.

A state at a step end is (the relay cells' parts, the first arm's state, the second arm's), the
first the set of (part, relay cell) pairs of the parts one arm has left for the next, interned
as a number (_Relays). One step expands the first arm's steps state by state (each state of a
frame, each step its arm may take from there: numpy gathers), then the second arm's by sparse
products, as the joint search does. What the relay cells hold decides a few steps, each known
by the state it leads to (ArmStates._relay_steps):

- leave: a drop's first phase at a relay cell, which must be free; the part lies there from then
  on (no arm but the one dropping it can be at that waypoint until it rises);
- take: a pick's first phase at a relay cell, where a part this arm may pick next must lie;
- taken: a pick's last phase, which takes that part off the cell into the arm's hand.

The rest is as in the joint search: drops onto a part of the other arm wait for its pick, swaps
where forbidden are taken away from the ways into a state, the step must end collision-free,
and a state an earlier frame holds, or from which no plan ends before the bound, is dropped.
The first frame that holds a goal state gives the least makespan of the allocations searched.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from pickplan.planners.allocation.joint_search import ArmStates, _resident_bytes, _Stack, adjacency, swap_steps
from pickplan.planners.arm_space import Bound
from pickplan.task.task import Task


class _Relays:
    """The sets of (part, relay cell) pairs, numbered as they come (0: none); at[set, cell] is the
    part lying at a cell (-1: none)."""

    def __init__(self, n_cells: int):
        self.sets: list[tuple] = [()]
        self.number = {(): 0}
        self._at = np.full((64, n_cells), -1, np.int64)  # (rows beyond len(sets) unused: grown by doubling)

    @property
    def at(self) -> np.ndarray:
        return self._at

    def _numbers(self, sets: list[tuple]) -> list[int]:
        out = []
        for key in sets:
            if key not in self.number:
                n = self.number[key] = len(self.sets)
                self.sets.append(key)
                if n == len(self._at):
                    self._at = np.concatenate([self._at, np.full_like(self._at, -1)])
                for part, cell in key:
                    self._at[n, cell] = part
            out.append(self.number[key])
        return out

    def added(self, sets: np.ndarray, parts: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """The sets with each (part, cell) added."""
        triples, back = np.unique(np.stack([sets, parts, cells], axis=1), axis=0, return_inverse=True)
        new = [tuple(sorted({*self.sets[s], (int(p), int(c))})) for s, p, c in triples]
        return np.array(self._numbers(new), np.int64)[back.ravel()] if len(triples) else sets

    def removed(self, sets: np.ndarray, parts: np.ndarray) -> np.ndarray:
        """The sets with each part taken away."""
        pairs, back = np.unique(np.stack([sets, parts], axis=1), axis=0, return_inverse=True)
        new = [tuple(pc for pc in self.sets[s] if pc[0] != p) for s, p in pairs]
        return np.array(self._numbers(new), np.int64)[back.ravel()] if len(pairs) else sets


class _KeySet:
    """The states earlier frames hold, as an open-addressing hash table of their keys."""

    EMPTY = -1

    def __init__(self):
        self.bits = 16
        self.table = np.full(1 << self.bits, self.EMPTY, np.int64)
        self.count = 0

    def _slots(self, keys: np.ndarray) -> np.ndarray:
        mixed = keys.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)  # (Fibonacci hashing; wraps)
        return (mixed >> np.uint64(64 - self.bits)).astype(np.int64)

    def add_new(self, keys: np.ndarray) -> np.ndarray:
        """bool [key]: which of these (distinct) keys no earlier call added; they are added now."""
        if 2 * (self.count + len(keys)) > len(self.table):
            held = self.table[self.table != self.EMPTY]
            while 2 * (self.count + len(keys)) > (1 << self.bits):
                self.bits += 1
            self.table = np.full(1 << self.bits, self.EMPTY, np.int64)
            self.count = 0
            self.add_new(held)
        new = np.zeros(len(keys), bool)
        pending = np.arange(len(keys))
        slots = self._slots(keys)
        mask = (1 << self.bits) - 1
        while len(pending):
            held = self.table[slots[pending]]
            empty = held == self.EMPTY
            claim = pending[empty]
            taken, first = np.unique(slots[claim], return_index=True)  # (one claim per slot at a time)
            winners = claim[first]
            self.table[taken] = keys[winners]
            new[winners] = True
            self.count += len(winners)
            other = (held != keys[pending]) & ~empty  # (a slot of another key: the next one)
            slots[pending[other]] = (slots[pending[other]] + 1) & mask
            pending = np.concatenate([pending[other], np.setdiff1d(claim, winners, assume_unique=True)])
        return new


class RelaySearch:
    """Breadth first on the tasks of several allocations at once where parts are handed over (the
    module text): the same interface as pickplan.planners.allocation.joint_search.AllocationSearch."""

    def __init__(self, task: Task, allocations: list[tuple[ArmStates, ArmStates]], max_bytes: int | None = None):
        self.task, self.max_bytes = task, max_bytes
        self.states, self.cut, self.peak_bytes = 0, False, 0
        self.expanded = self.generated = 0  # by the last run: the states stepped from, the states a step reached
        self.states_of = np.zeros(len(allocations), np.int64)
        self.allocations = [d for d, (one, other) in enumerate(allocations) if one.possible and other.possible]
        if not self.allocations:
            return
        self.arms = first, second = tuple(_Stack([allocations[d][n] for d in self.allocations]) for n in (0, 1))
        self.free = task.free(0, 1)
        self.swaps_forbidden = task.scene.swaps == "forbid"
        if self.swaps_forbidden:
            self.adjacent = adjacency(task)
        self.nA, self.nB = first.n_states, second.n_states
        # the first arm's steps, each with its kind: 0 alone, 1 leave, 2 take, 3 taken, 4 a drop gated on a pick
        kinds = [first.steps, first.leave, first.take, first.taken_steps, first.gated]
        coo = [m.tocoo() for m in kinds]
        frm = np.concatenate([c.row for c in coo])
        to = np.concatenate([c.col for c in coo])
        kind = np.concatenate([np.full(c.nnz, n, np.int8) for n, c in enumerate(coo)])
        order = np.lexsort((to, frm))
        self.a_to, self.a_kind = to[order].astype(np.int64), kind[order]
        self.a_from = frm[order].astype(np.int64)
        self.a_start = np.searchsorted(self.a_from, np.arange(self.nA + 1))
        self.starts = np.array(
            [
                (first.offset[n] + one.start_state) * self.nB + second.offset[n] + other.start_state
                for n, (one, other) in enumerate(zip(first.models, second.models))
            ],
            np.int64,
        )

    def _key(self, relays, a, b):
        return (relays * self.nA + a) * self.nB + b

    def _split(self, keys):
        relays, ab = np.divmod(keys, self.nA * self.nB)
        a, b = np.divmod(ab, self.nB)
        return relays, a, b

    def run(self, shorter_than: Bound = float("inf"), deadline: float | None = None) -> tuple[int, list[dict]] | None:
        """(the allocation, its joint steps) of the least makespan if it is below `shorter_than`,
        else None; TimeoutError past the deadline, MemoryError beyond max_bytes (resident)."""
        if not self.allocations:
            return None
        bound = shorter_than if callable(shorter_than) else lambda: shorter_than
        first, second = self.arms
        self.relays = _Relays(self.task.grid.n_cells)
        keys = np.unique(self.starts)
        seen = _KeySet()
        seen.add_new(keys)
        frames = [keys]
        self.states, self.cut, self.peak_bytes = len(keys), False, 0
        self.expanded = self.generated = 0
        self.states_of[:] = 0
        self.states_of[self.allocations] = 1
        while len(keys):
            relays, a, b = self._split(keys)
            if len(goal := np.flatnonzero(first.goal[a] & second.goal[b])):
                key = int(keys[goal[0]])
                return self.allocations[first.allocation[self._split(key)[1]]], self._trace_back(frames, key)
            limit = bound()
            if len(frames) >= limit:
                self.cut = True
                return None
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("relay search: past the deadline")
            if self.max_bytes is not None and _resident_bytes() > self.max_bytes:
                raise MemoryError("relay search: over the memory limit")
            self.expanded += len(keys)
            keys, cut = self._step(relays, a, b, len(frames), limit, deadline)
            self.generated += len(keys)
            self.cut |= cut
            keys = keys[seen.add_new(keys)]
            frames.append(keys)
            self.states += len(keys)
            self.peak_bytes = max(self.peak_bytes, seen.table.nbytes + 8 * self.states)
            self.states_of[self.allocations] += np.bincount(
                first.allocation[self._split(keys)[1]], minlength=len(self.allocations)
            )
        return None

    def _first_steps(self, relays, a, b):
        """Every step of the first arm from each state (relays, a, b) the relay cells and the other
        arm allow: (the state's index, the relays after it, the first arm's state after it)."""
        first, second = self.arms
        begin, end = self.a_start[a], self.a_start[a + 1]
        count = end - begin
        state = np.repeat(np.arange(len(a)), count)
        edge = np.repeat(begin - np.concatenate([[0], np.cumsum(count)[:-1]]), count) + np.arange(count.sum())
        to, kind, after = self.a_to[edge], self.a_kind[edge], relays[state]
        ok = np.ones(len(edge), bool)
        at = self.relays.at
        leave = kind == 1
        part, cell = first.leaving[to[leave]].T
        ok[leave] = at[after[leave], cell] < 0
        take = kind == 2
        lying = at[after[take], first.taking[to[take]]]
        ok[take] = (lying >= 0) & (first.take_bits[to[take]] >> np.maximum(lying, 0) & 1 > 0)
        taken = kind == 3
        got, got_at = first.taken[to[taken]].T
        ok[taken] = at[after[taken], got_at] == got
        gated = kind == 4
        waits = first.waits_for[a[state[gated]]]
        ok[gated] = second.picked_bits[b[state[gated]]] >> np.maximum(waits, 0) & 1 > 0
        if leave.any():
            after[leave] = self.relays.added(after[leave], part, cell)
        if taken.any():
            after[taken] = self.relays.removed(after[taken], got)
        return state[ok], after[ok], to[ok]

    def _step(self, relays, a, b, t: int, limit: float, deadline: float | None = None) -> tuple[np.ndarray, bool]:
        """The states one step reaches from the frame's (keys, sorted and distinct), from which a
        plan may end before `limit`; whether the bound dropped any. A big frame's step takes
        seconds: TimeoutError between its stages once past the deadline."""
        first, second = self.arms

        def in_time():
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("relay search: past the deadline")

        state, after, a2 = self._first_steps(relays, a, b)
        in_time()
        rows, row = np.unique(after * self.nA + a2, return_inverse=True)  # (relays, first arm's state) pairs
        row_relays, row_a = np.divmod(rows, self.nA)
        y = sp.csr_matrix(
            (np.ones(len(state), np.float32), (row.ravel(), b[state])), shape=(len(rows), self.nB)
        )  # the ways into (row, the second arm's state before its step)
        at = self.relays.at
        parts = []

        def entries(product, kind):
            coo = product.tocoo()
            r, b2, ways = coo.row, coo.col.astype(np.int64), coo.data
            rel = row_relays[r]
            ok = np.ones(len(r), bool)
            if kind == "leave":
                part, cell = second.leaving[b2].T
                ok = at[rel, cell] < 0
                rel = rel.copy()
                if ok.any():
                    rel[ok] = self.relays.added(rel[ok], part[ok], cell[ok])
            elif kind == "take":
                lying = at[rel, second.taking[b2]]
                ok = (lying >= 0) & (second.take_bits[b2] >> np.maximum(lying, 0) & 1 > 0)
            elif kind == "taken":
                got, got_at = second.taken[b2].T
                ok = at[rel, got_at] == got
                rel = rel.copy()
                if ok.any():
                    rel[ok] = self.relays.removed(rel[ok], got[ok])
            parts.append((self._key(rel[ok], row_a[r[ok]], b2[ok]), ways[ok]))

        entries(y @ second.steps, "alone")
        in_time()
        entries(y @ second.leave, "leave")
        entries(y @ second.take, "take")
        entries(y @ second.taken_steps, "taken")
        in_time()
        # the second arm's drops onto a part of the first arm's wait until the first has picked it
        coo = y.tocoo()
        waits = second.waits_for[coo.col]
        may = (waits >= 0) & (first.picked_bits[row_a[coo.row]] >> np.maximum(waits, 0) & 1 > 0)
        if may.any():
            gated = sp.csr_matrix((coo.data[may], (coo.row[may], coo.col[may])), shape=y.shape)
            entries(gated @ second.gated, "alone")
        keys = np.concatenate([k for k, _ in parts])
        ways = np.concatenate([w for _, w in parts])
        in_time()
        keys, back = np.unique(keys, return_inverse=True)
        count = np.bincount(back.ravel(), weights=ways, minlength=len(keys))
        if self.swaps_forbidden and len(keys):  # the first arm moving from cell p to q as the second moves from q to p
            swap, a_to, b_to = swap_steps(first, second, self.adjacent, a, b)
            swapped = self._key(relays[swap], a_to, b_to)  # (a move touches no relay cell's part)
            at_key = np.minimum(np.searchsorted(keys, swapped), len(keys) - 1)
            count[at_key[keys[at_key] == swapped]] -= 1  # (one way at most into a state is a swap)
        _, a2, b2 = self._split(keys)
        left = np.maximum(first.left[a2], second.left[b2])
        room = left < limit - t
        keep = (count > 0.5) & room & self.free[first.cell[a2], second.cell[b2]]
        return keys[keep], bool(np.isfinite(left[~room]).any())

    def _trace_back(self, frames: list[np.ndarray], key: int) -> list[dict]:
        """The steps from the start to state `key` of the last frame, one frame back at a time."""
        first, second = self.arms
        into_a = first.steps + first.leave + first.take + first.taken_steps + first.gated
        into_b = second.steps + second.leave + second.take + second.taken_steps + second.gated
        back = (into_a.T.tocsr(), into_b.T.tocsr())
        steps = []
        for frame in reversed(frames[:-1]):
            before = self._step_back(key, frame, back)
            _, a0, b0 = self._split(before)
            _, a, b = self._split(key)
            steps.append({first.models[0].name: first.step(a0, a), second.models[0].name: second.step(b0, b)})
            key = before
        steps = steps[::-1]
        for name in (first.models[0].name, second.models[0].name):  # the part of a pick at a relay cell
            part = None
            for step in reversed(steps):
                kind, phase, what, cell = step[name]
                if kind == "pick" and phase == 3:
                    part = what
                elif kind == "pick" and what is None:
                    step[name] = (kind, phase, part, cell)
        return steps

    def _step_back(self, key: int, frame: np.ndarray, back) -> int:
        """A state of `frame` from which one step leads to `key`: the candidates the arms' steps
        into it allow, stepped forward as the search steps (so every rule is checked alike)."""
        relays, a, b = self._split(key)
        a0 = back[0][int(a)].indices.astype(np.int64)
        b0 = back[1][int(b)].indices.astype(np.int64)
        a0, b0 = np.repeat(a0, len(b0)), np.tile(b0, len(a0))
        # the relays before: each frame state whose arms' states fit, whatever its relays
        _, fa, fb = self._split(frame)
        candidates = frame[np.isin(fa * self.nB + fb, a0 * self.nB + b0)]

        def leads(group: np.ndarray) -> bool:  # whether one step from some state of the group reaches key
            ahead, _ = self._step(*self._split(group), 0, float("inf"))
            return bool(np.isin(key, ahead))

        if not len(candidates) or not leads(candidates):
            raise AssertionError("the search's frames hold no way to this state")
        while len(candidates) > 1:  # (halving: a step's products cost the same for one state or many)
            half = candidates[: len(candidates) // 2]
            candidates = half if leads(half) else candidates[len(candidates) // 2 :]
        return int(candidates[0])
