"""The least makespan over some allocations of the parts to the arms, both arms free: breadth
first over sparse matrices (numpy, scipy.sparse; the searches of pickplan.planners.allocation.prove).

In an allocation each part goes to one arm. A state at a step end is a state of each arm
(its load and its column, pickplan.planners.arm_space), numbered load * columns + column;
the allocations searched together put their arms' states one after another (first arm's
states of allocation 0, of allocation 1, ...; the same for the second arm), so that a set
of joint states of all of them is one sparse matrix of bits [first arm's state, second
arm's state], each allocation's in its own block. One step of both arms is two sparse
products, T1^T X T2, Ti holding arm i's moves, stays and the phases of its picks and drops
(a drop onto one of its own parts waits for that part's delivery), then what the joint
encoding (pickplan.encodings.sas) forbids on top:

- a drop onto a part of the other arm waits until the other arm has picked it: those drops
  are left out of Ti and made by products of their own, from the states in which the
  other arm has;
- where the scene forbids swaps, the arms may not trade waypoints in one step: the products
  count the ways into each state, and a swap among them is taken away;
- the step must end collision-free.

Frame t holds the states t steps reach and no fewer: what may follow a state does not depend
on when it is reached, so a state an earlier frame holds is dropped (every step costs the
same: breadth first is exact), and so is one from which no plan can end before the bound:
t plus the larger of the arms' least steps left alone (ArmSpace.left_at, admissible). The
first frame that holds a goal state (both arms done) gives the least makespan of all the
allocations searched, and the steps are traced back through the frames.
"""

from __future__ import annotations

import os
import time

import numpy as np
import scipy.sparse as sp

from pickplan.planners.arm_space import ArmSpace, Bound
from pickplan.task.task import Task, TaskPart

Step = tuple  # (kind, phase, part, cell after the step), as pickplan.encodings.decode.steps_from_actions gives them


class ArmStates(ArmSpace):
    """An arm's states (load * n_columns + column) with its parts in any order, and its steps
    alone as sparse matrices [from, to]: `state_steps` all but the drops onto a part of the
    other arm, `gated_steps` those (each waits_for that part: its index in task.pending);
    picked_bits, the bits (of task.pending) of its parts it has picked."""

    def __init__(self, task: Task, arm: int, parts: list[TaskPart]):
        super().__init__(task, arm, parts, in_order=False)
        if not self.possible:
            return
        self.grid, W, m, C = task.grid, len(self.cells), len(self.parts), self.n_columns
        self.n_states = n = self.n_loads * C
        loads = np.arange(self.n_loads)
        held = np.flatnonzero(self.carried >= 0)
        in_hand = self.carried[held]
        cell = np.full((self.n_loads, C), -1, np.int64)  # where each state is (a flat cell; -1: no state)
        cell[:, :W] = self.cells
        cell[:, W : W + 2 * m] = np.repeat(self.cells[self.pick_w], 2)
        cell[held, W + 2 * m : W + 2 * m + 2] = self.cells[self.place_w[in_hand]][:, None]
        R = len(self.relay_w)
        relay_cells = np.repeat(self.cells[self.relay_w], 2)
        cell[:, self.relay_pick_column(0) : self.relay_pick_column(0) + 2 * R] = relay_cells
        cell[held, self.relay_drop_column(0) : self.relay_drop_column(0) + 2 * R] = relay_cells
        self.cell = cell.ravel()
        self.column = np.tile(np.arange(C), self.n_loads)
        self.left = self.left_at(loads).ravel()  # least steps left alone
        self.left = np.maximum(self.left + np.repeat(self._handed_on(task), C), self._hand_over_times().ravel())
        self.goal = np.zeros(n, bool)
        self.goal[self.done * C + self.end_columns(task)] = True
        self.start_state = self.start_load * C + self.start
        # within a load: moves, stays, second phases; then the starts and ends of picks, the ends of drops
        within = np.argwhere(self.steps > 0)
        frm = [(loads[:, None] * C + within[None, :, 0]).ravel()]
        to = [(loads[:, None] * C + within[None, :, 1]).ravel()]
        idle, k = np.nonzero((self.after_pick >= 0) & self.fixed_pick)
        fixed = ~self.to_relay[in_hand]  # (the drops at the place of the part in hand)
        frm += [idle * C + self.pick_w[k], idle * C + W + 2 * k + 1, held[fixed] * C + W + 2 * m + 1]
        to += [
            idle * C + W + 2 * k,
            self.after_pick[idle, k] * C + self.pick_w[k],
            self.after_drop[held[fixed]] * C + self.place_w[in_hand[fixed]],
        ]
        pending = [p.name for p in task.pending]
        self._relay_steps(pending, held, in_hand, frm, to)
        # the starts of drops: onto a part of its own once that is delivered, onto one of the
        # other arm's gated on its pick, else free
        may_drop, others = self.drops_alone(task)
        held, in_hand = held[fixed], in_hand[fixed]
        drop_from, drop_to = held * C + self.place_w[in_hand], held * C + W + 2 * m
        allowed = may_drop[held]
        waits_for = (
            np.array([-1 if part is None else pending.index(part) for part in others], int)[in_hand]
            if m
            else np.zeros(0, int)
        )  # the other arm's part lying at the place
        free, gated = allowed & (waits_for < 0), allowed & (waits_for >= 0)
        self.state_steps = _matrix(np.concatenate([*frm, drop_from[free]]), np.concatenate([*to, drop_to[free]]), n)
        self.gated_steps = _matrix(drop_from[gated], drop_to[gated], n)
        self.waits_for = np.full(n, -1)
        self.waits_for[drop_from[gated]] = waits_for[gated]
        # bits of task.pending: the parts of its own it has picked
        bits = [self.picked(k).astype(np.int64) << pending.index(p.name) for k, p in enumerate(self.parts)]
        self.picked_bits = np.repeat(np.sum(bits, axis=0, dtype=np.int64) if m else np.zeros(self.n_loads, np.int64), C)

    def _handed_on(self, task: Task) -> np.ndarray:
        """float [load]: the steps the arms after it need at least once the arm's last drop is done,
        where all it has left is parts to hand over (and no park to go to after them): its legs'
        least tail."""
        m = len(self.parts)
        extra = np.zeros(self.n_loads)
        if not self.to_relay.any() or task.arms[[a.name for a in task.arms].index(self.name)].park is not None:
            return extra
        tails = np.array([p.tail for p in self.parts], float)
        left = ((1 << m) - 1) & ~self.delivered  # (the part in hand is not delivered yet)
        out = int(np.sum(1 << np.flatnonzero(self.to_relay)))
        only_out = (left != 0) & ((left & ~out) == 0)
        has = (left[:, None] >> np.arange(m)) & 1 > 0
        extra[only_out] = np.where(has[only_out], tails[None], np.inf).min(axis=1)
        return extra

    def _hand_over_times(self) -> np.ndarray:
        """float [load, column]: the least steps until the arm has left every part it still hands
        over for the next arm, then that part's tail: no plan ends sooner. A part in hand: to the
        nearest relay cell and the drop (what is left of it); one not picked yet: what is left of
        the leg in hand, if any (its carry and drop), then on to it and its pick, carry and drop."""
        W, C = len(self.cells), self.n_columns
        out = np.flatnonzero(self.to_relay)
        times = np.zeros((self.n_loads, C))
        if not len(out):
            return times
        tail = np.array([p.tail for p in self.parts], float)
        drops = self.relay_drop_column(np.arange(len(self.relay_w)))
        for k in out:
            done = self.has(k)
            held = self.carried == k
            other = (self.carried >= 0) & ~held
            j = np.maximum(self.carried, 0)
            t = np.zeros((self.n_loads, C))
            # at a waypoint
            t[:, :W] = self.to_pick[k][None] + self.carry[k]
            t[held, :W] = self.to_place[k][None] + 3
            via = self.to_place[j[other]] + 3 + self.between[j[other], k][:, None] + self.carry[k]
            t[other, :W] = via
            # in the phases of a pick (at least what is left of this part's), or of its drop at a relay cell
            t[:, W:] = self.carry[k] - 2
            t[np.ix_(held, drops)], t[np.ix_(held, drops + 1)] = 2, 1
            t[~done] += tail[k]
            t[done] = 0
            times = np.maximum(times, t)
        return times

    def _relay_steps(self, pending: list[str], held: np.ndarray, in_hand: np.ndarray, frm: list, to: list) -> None:
        """The steps of picks and drops at relay cells: their second phases join `frm`/`to`; the
        steps that depend on which part lies at which relay cell (pickplan.planners.allocation.
        relay_search) are matrices of their own. leave: a drop's first phase at relay cell j
        (it needs j free; the part lies there from then on), leaving[state] = (the part's index in
        task.pending, j's flat cell); take: a pick's first phase at j (some part this arm picks next
        lies there), taking[state] = j's flat cell; taken: a pick's last phase, which takes the part
        lying at j into the arm's hand (taken[to state] = (part, cell))."""
        C, n, R = self.n_columns, self.n_loads * self.n_columns, len(self.relay_w)
        self.leaving = np.full((n, 2), -1, np.int64)
        self.taking = np.full(n, -1, np.int64)
        self.take_bits = np.zeros(n, np.int64)  # at a take: the parts (bits of task.pending) it may pick there
        self.taken = np.full((n, 2), -1, np.int64)
        none = np.zeros(0, np.int64)
        leave, take, taken = (none, none), (none, none), (none, none)
        if R:
            index = np.array([pending.index(p.name) for p in self.parts], np.int64)
            flat = self.cells[self.relay_w]
            # drops at relay cells: the part in hand is left for the next arm
            rows, j = np.nonzero(self.drop_at[in_hand])
            loads = held[rows]
            start = loads * C + self.relay_drop_column(j)
            leave = (loads * C + self.relay_w[j], start)
            self.leaving[start] = np.stack([index[in_hand[rows]], flat[j]], axis=1)
            frm.append(start + 1)
            to.append(self.after_drop[loads] * C + self.relay_w[j])
            # picks at relay cells: any leg it may pick next that may lie there
            idle, k = np.nonzero((self.after_pick >= 0) & self.from_relay)
            at, j = np.nonzero(self.pick_at[k])
            loads, k = idle[at], k[at]
            start = loads * C + self.relay_pick_column(j)
            take = (loads * C + self.relay_w[j], start)
            self.taking[start] = flat[j]
            np.bitwise_or.at(self.take_bits, start, np.int64(1) << index[k])
            end = self.after_pick[loads, k] * C + self.relay_w[j]
            taken = (start + 1, end)
            self.taken[end] = np.stack([index[k], flat[j]], axis=1)
        self.leave_steps, self.take_steps, self.taken_steps = (_matrix(*pair, n) for pair in (leave, take, taken))

    @property
    def n_steps(self) -> int:
        """Its steps alone, every kind: the ground actions a search pairs into joint steps."""
        if not self.possible:
            return 0
        kinds = (self.state_steps, self.gated_steps, self.leave_steps, self.take_steps, self.taken_steps)
        return sum(m.nnz for m in kinds)

    def step(self, frm: int, to: int) -> Step:
        """The arm's step from state `frm` to state `to`."""
        W, m, C = len(self.cells), len(self.parts), self.n_columns
        (load, column), (load_to, column_to) = divmod(frm, C), divmod(to, C)
        where = self.grid.cell(int(self.cell[to]))
        if load_to == load and column < W and column_to < W:
            return ("stay" if column == column_to else "move", 0, None, where)
        if load_to != load:  # the last phase: of a pick (the part now in hand) or of a drop
            k, kind = (self.carried[load_to], "pick") if self.carried[load_to] >= 0 else (self.carried[load], "drop")
            return (kind, 3, self.parts[k].name, where)
        if column_to >= self.relay_drop_column(0):
            return ("drop", (column_to - W) % 2 + 1, self.parts[self.carried[load]].name, where)
        if column_to >= self.relay_pick_column(0):  # (the part: the one its last phase takes, said then)
            return ("pick", (column_to - W) % 2 + 1, None, where)
        if column_to >= W + 2 * m:
            return ("drop", column_to - W - 2 * m + 1, self.parts[self.carried[load]].name, where)
        return ("pick", (column_to - W) % 2 + 1, self.parts[(column_to - W) // 2].name, where)


def _matrix(frm: np.ndarray, to: np.ndarray, n: int) -> sp.csr_matrix:
    """The 0/1 matrix [from, to] of the given steps."""
    matrix = sp.csr_matrix((np.ones(len(frm), np.float32), (frm, to)), shape=(n, n))
    matrix.sum_duplicates()
    matrix.data[:] = 1
    return matrix


class _Stack:
    """One arm's states in several allocations, one allocation's after another (offset[d] on)."""

    def __init__(self, models: list[ArmStates]):
        self.models = models
        sizes = [m.n_states for m in models]
        self.offset = np.concatenate([[0], np.cumsum(sizes)])
        self.n_states = int(self.offset[-1])
        self.allocation = np.repeat(np.arange(len(models)), sizes)

        def stacked(name):
            return np.concatenate([getattr(m, name) for m in models])

        self.cell, self.column, self.left, self.goal = (stacked(k) for k in ("cell", "column", "left", "goal"))
        self.waits_for, self.picked_bits = stacked("waits_for"), stacked("picked_bits")
        self.leaving, self.taking, self.take_bits, self.taken = (
            stacked(k) for k in ("leaving", "taking", "take_bits", "taken")
        )
        self.waypoint = np.where(self.column < np.repeat([len(m.cells) for m in models], sizes), self.column, -1)
        self.number = np.stack([m.number for m in models])  # [allocation, flat cell] -> its waypoint (-1: none)
        self.load = np.concatenate([np.arange(m.n_states) // m.n_columns for m in models])
        self.steps = sp.block_diag([m.state_steps for m in models], format="csr")
        self.gated = sp.block_diag([m.gated_steps for m in models], format="csr")
        relay = ("leave_steps", "take_steps", "taken_steps")
        self.leave, self.take, self.taken_steps = (
            sp.block_diag([getattr(m, k) for m in models], format="csr") for k in relay
        )

    @property
    def n_bytes(self) -> int:
        return sum(m.data.nbytes + m.indices.nbytes + m.indptr.nbytes for m in (self.steps, self.gated))

    def step(self, frm: int, to: int) -> Step:
        d = self.allocation[frm]
        return self.models[d].step(frm - self.offset[d], to - self.offset[d])


class AllocationSearch:
    """Breadth first on the tasks of several allocations at once (the module text): run() gives
    the least makespan among them below a bound, with its allocation and steps."""

    def __init__(self, task: Task, allocations: list[tuple[ArmStates, ArmStates]], max_bytes: int | None = None):
        self.task, self.max_bytes = task, max_bytes
        self.states = 0  # searched by the last run
        self.expanded = self.generated = 0  # by the last run: the states stepped from, the states a step reached
        self.states_of = np.zeros(len(allocations), np.int64)  # the same per allocation
        self.cut = False  # whether the last run dropped a state for the bound (else it searched all there is)
        self.peak_bytes = 0  # the most the last run held: the arms' steps, the states searched, a step's ways
        self.allocations = [d for d, (one, other) in enumerate(allocations) if one.possible and other.possible]
        if not self.allocations:
            return
        self.arms = first, second = tuple(_Stack([allocations[d][n] for d in self.allocations]) for n in (0, 1))
        self.free = task.free(0, 1)  # [first arm's cell, second arm's cell]
        self.swaps_forbidden = task.scene.swaps == "forbid"
        if self.swaps_forbidden:
            self.adjacent = adjacency(task)
        self.width = second.n_states  # key = first's state * width + second's state
        self.starts = np.array(
            [
                (first.offset[n] + one.start_state) * self.width + second.offset[n] + other.start_state
                for n, (one, other) in enumerate(zip(first.models, second.models))
            ],
            np.int64,
        )

    def run(self, shorter_than: Bound = float("inf"), deadline: float | None = None) -> tuple[int, list[dict]] | None:
        """(the allocation, its joint steps: arm name -> (kind, phase, part, cell after the
        step)) of the least makespan if it is below `shorter_than` (a callable is asked at
        every frame), else None. Raises TimeoutError once time.perf_counter() has passed
        `deadline`, MemoryError once the process holds more than max_bytes (resident)."""
        if not self.allocations:
            return None
        bound = shorter_than if callable(shorter_than) else lambda: shorter_than
        first, second = self.arms
        keys = self.starts
        seen = _ClosedBlocks(first, second)
        seen.add(keys)
        frames = [keys]  # frame t: the states t steps reach and no fewer
        self.states, self.cut, self.peak_bytes = len(keys), False, 0
        self.expanded = self.generated = 0
        self.states_of[:] = 0
        self.states_of[self.allocations] = 1
        fixed = first.n_bytes + second.n_bytes
        while len(keys):
            a, b = np.divmod(keys, self.width)
            if len(goal := np.flatnonzero(first.goal[a] & second.goal[b])):
                key = int(keys[goal[0]])
                return self.allocations[first.allocation[key // self.width]], self._trace_back(frames, key)
            limit = bound()
            if len(frames) >= limit:
                self.cut = True
                return None
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("allocation search: past the deadline")
            if self.max_bytes is not None and _resident_bytes() > self.max_bytes:
                raise MemoryError("allocation search: over the memory limit")
            self.expanded += len(keys)
            keys, ways, cut = self._step(a, b, len(frames), limit)
            self.generated += len(keys)
            self.cut |= cut
            # (the ways a step counts, as a matrix and as arrays: about three copies of 12 bytes each)
            self.peak_bytes = max(self.peak_bytes, fixed + seen.n_bytes + 8 * self.states + 36 * ways)
            keys = keys[~seen.holds(keys)]
            seen.add(keys)
            frames.append(keys)
            self.states += len(keys)
            self.states_of[self.allocations] += np.bincount(
                first.allocation[keys // self.width], minlength=len(self.allocations)
            )
        return None

    def _step(self, a: np.ndarray, b: np.ndarray, t: int, limit: float) -> tuple[np.ndarray, int, bool]:
        """The joint states one step reaches from states (a, b) (keys, sorted) in t steps,
        from which a plan may still end before `limit`; the number of ways counted; whether
        the bound dropped any (from which a plan could end, given more steps)."""
        first, second = self.arms
        shape = (first.n_states, second.n_states)
        room = limit - t  # the least steps left alone must be fewer
        cut = []

        def ways(rows, first_steps, second_steps):  # from the states (a, b)[rows]
            # (x^T first_steps)^T second_steps: each product's work goes with its left factor's
            # entries; between them the first arm's states without room go
            xt = sp.csr_matrix((np.ones(int(rows.sum()), np.float32), (b[rows], a[rows])), shape=shape[::-1])
            moved = xt @ first_steps
            left = first.left[moved.indices]
            if (without_room := left >= room).any():  # (a dead end, left inf, is no cut)
                cut.append(bool(np.isfinite(left[without_room]).any()))
                moved.data[without_room] = 0
                moved.eliminate_zeros()
            return moved.T.tocsr() @ second_steps

        # the drops that wait for the other arm's pick may start where it has picked
        may_first = (first.waits_for[a] >= 0) & (second.picked_bits[b] >> np.maximum(first.waits_for[a], 0) & 1 > 0)
        may_second = (second.waits_for[b] >= 0) & (first.picked_bits[a] >> np.maximum(second.waits_for[b], 0) & 1 > 0)
        total = ways(np.ones(len(a), bool), first.steps, second.steps)
        if may_first.any():
            total = total + ways(may_first, first.gated, second.steps)
        if may_second.any():
            total = total + ways(may_second, first.steps, second.gated)
        if (both := may_first & may_second).any():
            total = total + ways(both, first.gated, second.gated)
        total.sort_indices()
        total = total.tocoo()
        ra, rb, count = total.row, total.col, total.data
        keys = ra.astype(np.int64) * self.width + rb  # (sorted)
        if self.swaps_forbidden and len(keys):  # the first arm moving from cell p to q as the second moves from q to p
            _, a_to, b_to = swap_steps(first, second, self.adjacent, a, b)
            swapped = a_to * self.width + b_to
            at = np.minimum(np.searchsorted(keys, swapped), len(keys) - 1)
            count[at[keys[at] == swapped]] -= 1  # (one way at most into a state is a swap)
        left = second.left[rb]
        without_room = left >= room
        keep = (count > 0.5) & ~without_room & self.free[first.cell[ra], second.cell[rb]]
        return keys[keep], len(keys), any(cut) or bool(np.isfinite(left[without_room]).any())

    def _trace_back(self, frames: list[np.ndarray], key: int) -> list[dict]:
        """The steps from the start to state `key` of the last frame: one frame back at a
        time, a state of the frame before from which one step leads there."""
        first, second = self.arms
        back = [(arm.steps.T.tocsr(), arm.gated.T.tocsr()) for arm in self.arms]  # [to, from]
        steps = []
        for frame in reversed(frames[:-1]):
            a, b = divmod(key, self.width)
            key_before = self._step_back(a, b, frame, back)
            a_before, b_before = divmod(key_before, self.width)
            steps.append(
                {first.models[0].name: first.step(a_before, a), second.models[0].name: second.step(b_before, b)}
            )
            key = key_before
        return steps[::-1]

    def _step_back(self, a: int, b: int, frame: np.ndarray, back) -> int:
        """A state of `frame` from which one step leads to (a, b); back: each arm's steps and
        gated drops, transposed."""
        first, second = self.arms
        (first_back, first_gated), (second_back, second_gated) = back
        i = np.concatenate([first_back[a].indices, first_gated[a].indices])
        j = np.concatenate([second_back[b].indices, second_gated[b].indices])
        gated_i = np.arange(len(i)) >= first_back[a].nnz
        gated_j = np.arange(len(j)) >= second_back[b].nnz
        i, j = np.repeat(i, len(j)), np.tile(j, len(i))
        gated_i, gated_j = np.repeat(gated_i, len(gated_j)), np.tile(gated_j, len(gated_i))
        ok = np.isin(i.astype(np.int64) * self.width + j, frame)
        ok &= ~gated_i | (second.picked_bits[j] >> np.maximum(first.waits_for[i], 0) & 1 > 0)
        ok &= ~gated_j | (first.picked_bits[i] >> np.maximum(second.waits_for[j], 0) & 1 > 0)
        if self.swaps_forbidden:
            ok &= ~(
                (first.waypoint[i] >= 0)
                & (second.waypoint[j] >= 0)
                & (first.cell[i] == second.cell[b])
                & (second.cell[j] == first.cell[a])
                & (first.cell[i] != first.cell[a])
            )
        hits = np.flatnonzero(ok)
        if not len(hits):
            raise AssertionError("the search's frames hold no way to this state")
        return int(i[hits[0]]) * self.width + int(j[hits[0]])


def adjacency(task: Task) -> np.ndarray:
    """bool [from, to] over flat cells: one move of the mode."""
    adjacent = np.zeros((task.grid.n_cells,) * 2, bool)
    adjacent[task.moves[:, 0], task.moves[:, 1]] = True
    return adjacent


def swap_steps(first: _Stack, second: _Stack, adjacent: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Of the joint states (a, b), those from which one step would be a swap: both arms at
    neighbouring waypoints, each able to stand at the other's. (bool [state], the first arm's
    state after the swap, the second's, for those.)"""
    p, q = first.cell[a], second.cell[b]
    to_q, to_p = first.number[first.allocation[a], q], second.number[second.allocation[b], p]
    swap = (first.waypoint[a] >= 0) & (second.waypoint[b] >= 0) & (to_q >= 0) & (to_p >= 0)
    swap[swap] &= adjacent[p[swap], q[swap]]
    return swap, (a - first.waypoint[a] + to_q)[swap], (b - second.waypoint[b] + to_p)[swap]


def _resident_bytes() -> int:
    """The memory this process holds now (Linux; 0 where /proc is not there)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


class _ClosedBlocks:
    """The joint states searched: per pair of loads (of one allocation) reached, a block of bits
    [the first arm's column, the second arm's]; a look-up is two gathers."""

    def __init__(self, first: _Stack, second: _Stack):
        self.first, self.second = first, second
        loads = [(one.n_loads, other.n_loads) for one, other in zip(first.models, second.models)]
        base = np.concatenate([[0], np.cumsum([n * m for n, m in loads])])
        # [first arm's state]: its load pair row; [second arm's state]: its load, the column in that row
        self.row = base[first.allocation] + first.load * np.array([m for _, m in loads])[first.allocation]
        self.block_of = np.full(int(base[-1]), -1, np.int32)  # load pair -> its block (-1: none yet)
        self.shape = (max(m.n_columns for m in first.models), max(m.n_columns for m in second.models))
        self.blocks = np.zeros((16, *self.shape), bool)
        self.n_blocks = 0

    def _where(self, keys: np.ndarray):
        a, b = np.divmod(keys, self.second.n_states)
        return self.row[a] + self.second.load[b], self.first.column[a], self.second.column[b]

    def holds(self, keys: np.ndarray) -> np.ndarray:
        pair, ca, cb = self._where(keys)
        block = self.block_of[pair]
        held = block >= 0
        held[held] = self.blocks[block[held], ca[held], cb[held]]
        return held

    def add(self, keys: np.ndarray) -> None:
        pair, ca, cb = self._where(keys)
        fresh = pair[self.block_of[pair] < 0]  # the keys' pairs without a block yet, with repeats
        if len(fresh):  # each pair once: the repeat whose mark stays (whichever it is)
            mark = -2 - np.arange(len(fresh))
            self.block_of[fresh] = mark
            new = fresh[self.block_of[fresh] == mark]
            self.block_of[new] = self.n_blocks + np.arange(len(new))
            self.n_blocks += len(new)
            if self.n_blocks > len(self.blocks):
                grow = max(self.n_blocks, 2 * len(self.blocks)) - len(self.blocks)
                self.blocks = np.concatenate([self.blocks, np.zeros((grow, *self.shape), bool)])
        self.blocks[self.block_of[pair], ca, cb] = True

    @property
    def n_bytes(self) -> int:
        return self.blocks.nbytes + self.block_of.nbytes
