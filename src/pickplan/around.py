"""The other arm's shortest plan around a leader's tour: no search, a breadth-first sweep
in numpy (pickplan.split's plans around each tour).

The leader follows its tour (pickplan.split), waiting where it may; the follower moves,
stays, picks and drops its parts one at a time, in a given order (around_in_order) or in
any (around_in_any_order). A state at a step end is (the leader's steps done, the
follower's parts delivered and the one it carries, where the follower is or which phase of
a pick or drop it is in). A step is the follower's then the leader's, each allowed as in
the joint encoding: the follower may not stay in the middle of a pick or drop, nor the
leader after a step it may not wait after (pickplan.sas.BUSY_KINDS); a drop onto the pick
waypoint of a part the other arm picks waits for that pick's end; the step must end
collision-free, and where the scene forbids swaps, the follower may not move from b to a
while the leader moves from a to b.

Frame t of the sweep holds the states that t steps reach and no fewer, as rows of waypoint
bits, a row per (the leader's steps done, the follower's parts), the follower's moves one
matrix product per frame. What may follow a state does not depend on when it is reached, so
a state an earlier frame holds is dropped, and so is one from which no plan can end before
`shorter_than` steps (t plus the larger of the leader's steps left and the follower's least
steps left alone: its parts left in their best order, nothing in its way, from a Held-Karp
table). The first frame that holds the end of both gives the least makespan, and the steps
are traced back through the frames.

With the order free, this is the task that pickplan.split solved with A* before (the joint
SAS task with the leader tied to its tour, pickplan.sas.joint_sas(follow=)): the sweep
gives A*'s optimum (tests check it) in a fifth to a twentieth of its time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from contextlib import contextmanager

import numpy as np
from threadpoolctl import threadpool_limits

from .plan import PDDL_KINDS
from .sas import BUSY_KINDS
from .task import Task, TaskPiece, arm_moves, move_distances


class _BlasUsers:
    """The threads inside one_blas_thread: the first to enter sets the limit, the last to leave restores it."""

    lock = threading.Lock()
    count = 0
    limits: threadpool_limits | None = None


@contextmanager
def one_blas_thread():
    """BLAS on one thread while inside (a setting of the whole process, restored when the
    last of overlapping users leaves): the sweep's matrix products are small, and more
    threads only spin after each, taking the CPU of the planner processes beside it (twice
    the sweep's CPU time, no faster)."""
    with _BlasUsers.lock:
        if _BlasUsers.count == 0:
            _BlasUsers.limits = threadpool_limits(1, "blas")
        _BlasUsers.count += 1
    try:
        yield
    finally:
        with _BlasUsers.lock:
            _BlasUsers.count -= 1
            if _BlasUsers.count == 0:
                _BlasUsers.limits.restore_original_limits()


def may_wait_after(tour: list[tuple]) -> np.ndarray:
    """bool [steps of the tour + 1]: whether the arm may wait once it has done so many of its
    steps (at the start, yes; in the middle of a pick or drop, no)."""
    return np.array([True, *(PDDL_KINDS[(kind, phase)] not in BUSY_KINDS for kind, phase, *_ in tour)])


def around_in_order(task: Task, leader: int, tour: list[tuple], order: list[TaskPiece],
                    shorter_than: float = float("inf")) -> list[dict] | None:
    """The joint steps (arm name -> (kind, phase, piece, cell after the step)) of the least
    makespan in which the leader follows `tour` (such steps) and the other arm delivers
    `order`, one after another; None if there is none of fewer than `shorter_than` steps."""
    return _Sweep(task, leader, tour, order, in_order=True).run(lambda: shorter_than)


def around_in_any_order(task: Task, leader: int, tour: list[tuple], pieces: list[TaskPiece],
                        shorter_than: Callable[[], float] = lambda: float("inf"),
                        deadline: float | None = None) -> list[dict] | None:
    """The same with the other arm's parts in any order: the least makespan of all. None if
    there is no plan of fewer than shorter_than() steps (asked again at every frame: it may
    fall meanwhile), or time.perf_counter() passes `deadline` first."""
    return _Sweep(task, leader, tour, pieces, in_order=False).run(shorter_than, deadline)


class _Sweep:
    """One sweep's task, as arrays. Part states ("parts"): (delivered, the set of the
    follower's parts delivered as bits, carried: the part it holds or -1), numbered: all of
    them with the order free, those along the order else."""

    def __init__(self, task: Task, leader: int, tour: list[tuple], pieces: list[TaskPiece], in_order: bool):
        follower, grid = 1 - leader, task.grid
        self.task, self.tour, self.pieces = task, tour, pieces
        self.names = (task.arms[leader].name, task.arms[follower].name)
        spec = task.arms[follower]
        self.cells = cells = np.flatnonzero(spec.usable)  # the follower's waypoints, numbered 0..W-1 here
        number = np.full(grid.n_cells, -1)
        number[cells] = np.arange(len(cells))
        self.start = number[grid.flat(spec.start)]
        self.along = along = np.array([grid.flat(task.arms[leader].start), *(grid.flat(cell) for *_, cell in tour)])
        self.n_steps = len(along)  # the leader's steps done: 0..n_steps-1
        self.possible = all(spec.grip[grid.flat(c)] for p in pieces for c in (p.pick, p.place))
        if not self.possible:
            return
        m = len(pieces)
        self.pick_w = np.array([number[grid.flat(p.pick)] for p in pieces], dtype=np.intp)
        self.place_w = np.array([number[grid.flat(p.place)] for p in pieces], dtype=np.intp)

        # the part states, and parts[delivered, carried + 1] -> their number (-1: none)
        if in_order:
            prefix = (1 << np.arange(m + 1)) - 1  # order[:n] delivered
            delivered = np.concatenate([prefix, prefix[:-1]])
            carried = np.concatenate([np.full(m + 1, -1), np.arange(m)])
        else:
            sets = np.arange(1 << m)
            free_of = [sets[(sets >> k & 1) == 0] for k in range(m)]
            delivered = np.concatenate([sets, *free_of])
            carried = np.concatenate([np.full(1 << m, -1), *(np.full(len(f), k) for k, f in enumerate(free_of))])
        self.delivered, self.carried = delivered.astype(np.int64), carried.astype(np.intp)
        self.parts = np.full((1 << m, m + 1), -1, np.intp)
        self.parts[self.delivered, self.carried + 1] = np.arange(len(delivered))
        self.n_parts = len(delivered)
        self.all_delivered = self.parts[(1 << m) - 1, 0]

        self.may_wait = may_wait_after(tour)
        self.possible = self._vacancies()
        if not self.possible:
            return
        self.moves = np.zeros((len(cells), len(cells)), np.float32)  # [from, to]: a move or a stay
        own = arm_moves(task.moves, spec)
        self.moves[number[own[:, 0]], number[own[:, 1]]] = 1
        np.fill_diagonal(self.moves, 1)
        free = task.free(0, 1) if leader == 0 else task.free(0, 1).T  # [leader's cell, follower's cell]
        self.clear = free[along][:, cells]  # [leader's steps done, follower's waypoint]
        # where swaps are forbidden, the leader's step from a to b after so many steps, which the
        # follower may not mirror (moving from b onto a): a and b by steps done (-1: none)
        self.mirror_a = np.full(self.n_steps, -1, np.intp)
        self.mirror_b = np.full(self.n_steps, -1, np.intp)
        if task.scene.swaps == "forbid":
            a, b = number[along[:-1]], number[along[1:]]
            mirrored = np.flatnonzero((along[:-1] != along[1:]) & (a >= 0) & (b >= 0))
            self.mirror_a[mirrored], self.mirror_b[mirrored] = a[mirrored], b[mirrored]
        self._least_steps_left_alone(task, spec, cells)

    def _vacancies(self) -> bool:
        """The waits for a part to be picked before another is dropped onto its waypoint:
        drop_after[k], the leader's steps done before the follower may drop part k (the leader's
        part lying there has risen); drop_needs[k], the follower's part that must be delivered
        before (-1: none); lead_needs[steps done], the follower's part that must be picked before
        the leader's next step (a drop onto it; -1: none). False if a drop is onto a part no arm
        picks (or the leader picks only later)."""
        lies_at = {p.pick: p.name for p in self.task.pending}
        own = {p.name: k for k, p in enumerate(self.pieces)}
        risen = {part: i + 1 for i, (kind, phase, part, _) in enumerate(self.tour) if kind == "pick" and phase == 3}
        self.drop_after = np.zeros(len(self.pieces), np.intp)
        self.drop_needs = np.full(len(self.pieces), -1, np.intp)
        for k, piece in enumerate(self.pieces):
            part = lies_at.get(piece.place)
            if part is None or part == piece.name:
                continue
            if part in risen:
                self.drop_after[k] = risen[part]
            elif part in own:
                self.drop_needs[k] = own[part]
            else:
                return False
        self.lead_needs = np.full(self.n_steps, -1, np.intp)
        for i, (kind, phase, piece, cell) in enumerate(self.tour):
            part = lies_at.get(cell) if kind == "drop" and phase == 1 else None
            if part is None or part == piece or risen.get(part, self.n_steps) <= i:
                continue
            if part not in own:
                return False
            self.lead_needs[i] = own[part]
        return True

    def _least_steps_left_alone(self, task: Task, spec, cells: np.ndarray) -> None:
        """The follower's least steps left alone, for the pruning: to_pick[k, w] and
        to_place[k, w], the moves from waypoint w to part k's pick and place; onward[R, k], the
        least steps from k's place to deliver the set R (without k), one after another; and
        start_cost[D, k], the steps from k's pick to deliver k and then the rest of the
        parts not in D (inf where k is in D)."""
        m = len(self.pieces)
        targets = np.concatenate([cells[self.pick_w], cells[self.place_w]])
        to = move_distances(task.grid, task.moves[:, ::-1], spec, targets)[:, cells]  # (moves into the targets)
        self.to_pick, self.to_place = to[:m], to[m:]
        carry = 2 * 3 + self.to_place[np.arange(m), self.pick_w]  # the pick's three phases, the carry, the drop's
        between = self.to_pick[:, self.place_w].T  # [k, j]: from k's place to j's pick
        sets = np.arange(1 << m)
        bits = 1 << np.arange(m)
        has = (sets[:, None] & bits) > 0  # [set, k]
        onward = np.zeros((1 << m, m))
        size = has.sum(axis=1)
        for r in range(1, m + 1):
            done = sets[size == r]
            then = np.where(has[done], carry + onward[done[:, None] & ~bits, np.arange(m)], np.inf)  # [set, j]
            onward[done] = (then[:, None, :] + between[None]).min(axis=2)
        left = ((1 << m) - 1) & ~sets  # the parts not delivered, by delivered set
        self.onward = onward
        self.start_cost = np.where(has[left], carry + onward[left[:, None] & ~bits, np.arange(m)], np.inf)
        self._left = np.empty((self.n_parts, len(cells)), np.float32)  # steps_left's rows, as asked for
        self._left_known = np.zeros(self.n_parts, bool)

    def steps_left(self, parts: np.ndarray) -> np.ndarray:
        """float [row, w]: the follower's least steps left alone at waypoint w, its parts in
        state parts[row] (nothing in hand, or about to drop what it carries)."""
        new = np.unique(parts[~self._left_known[parts]])
        if len(new):
            delivered, carried = self.delivered[new], self.carried[new]
            held = carried >= 0
            rest = ((1 << len(self.pieces)) - 1) & ~delivered[held] & ~(1 << carried[held])
            self._left[new[held]] = self.to_place[carried[held]] + 3 + self.onward[rest, carried[held]][:, None]
            idle = new[~held]
            self._left[idle] = (self.to_pick[None] + self.start_cost[self.delivered[idle]][:, :, None]).min(
                axis=1, initial=np.inf)
            self._left[idle[self.delivered[idle] == (1 << len(self.pieces)) - 1]] = 0  # (all delivered)
            self._left_known[new] = True
        return self._left[parts]

    def inside_steps_left(self, inside: np.ndarray) -> np.ndarray:
        """float [row]: the same for inside states (rows of steps done, parts, part, phases done)."""
        parts, k, phases = inside[:, 1], inside[:, 2], inside[:, 3]
        delivered, carried = self.delivered[parts], self.carried[parts]
        rest = ((1 << len(self.pieces)) - 1) & ~delivered & ~(1 << k)
        dropping = carried >= 0
        return np.where(dropping, 3 - phases + self.onward[rest, k], self.start_cost[delivered, k] - phases)

    def may_lead(self, led: np.ndarray, parts: np.ndarray) -> np.ndarray:
        """bool: the leader, so many steps done, may take its next step with the follower's parts
        in these states (its next drop waits for the pick of the follower's part lying there)."""
        needs = self.lead_needs[led]
        return (led < self.n_steps - 1) & ((needs < 0) | (self.delivered[parts] >> np.maximum(needs, 0) & 1 > 0) |
                                           (self.carried[parts] == needs))

    def may_drop(self, led: np.ndarray, parts: np.ndarray) -> np.ndarray:
        """bool: the follower may start the drop of what it carries."""
        carried = self.carried[parts]
        if not len(self.pieces):
            return np.zeros(len(parts), bool)
        needs = self.drop_needs[np.maximum(carried, 0)]
        return (carried >= 0) & (led >= self.drop_after[np.maximum(carried, 0)]) & (
            (needs < 0) | (self.delivered[parts] >> np.maximum(needs, 0) & 1 > 0))

    def run(self, shorter_than: Callable[[], float], deadline: float | None = None) -> list[dict] | None:
        if not self.possible:
            return None
        n_parts, W = self.n_parts, len(self.cells)
        # a frame: rows of "at" states, keys (steps done * n_parts + parts) and bits [row, waypoint];
        # inside states, rows (steps done, parts, the part picked or dropped, phases done 1 or 2)
        keys = np.array([self.parts[0, 0]], dtype=np.int64)
        bits = np.zeros((1, W), bool)
        bits[0, self.start] = True
        inside = np.zeros((0, 4), np.intp)
        frames = [(keys, bits, inside)]
        seen = _Seen(self.n_steps, n_parts, W, len(self.pieces))
        seen.first_reaches(keys, bits, inside)
        goal = (self.n_steps - 1) * n_parts + self.all_delivered
        while (reached := self._row(frames[-1], goal)) is None or not reached.any():
            bound = shorter_than()
            if len(frames) >= bound or deadline is not None and time.perf_counter() > deadline:
                return None
            keys, bits, inside = self._next_frame(keys, bits, inside)
            t = len(frames)  # steps to reach the new frame
            led, parts = np.divmod(keys, n_parts)
            bits &= t + np.maximum(self.n_steps - 1 - led[:, None], self.steps_left(parts)) < bound
            inside = inside[t + np.maximum(self.n_steps - 1 - inside[:, 0], self.inside_steps_left(inside)) < bound]
            keys, bits, inside = seen.first_reaches(keys, bits, inside)
            if not len(keys) and not len(inside):
                return None  # no state left that a plan shorter than the bound goes through
            frames.append((keys, bits, inside))
        if len(frames) - 1 >= shorter_than():  # (nothing to do at all: a plan of no steps)
            return None
        return self._trace_back(frames, goal)

    def _next_frame(self, keys, bits, inside):
        """The states one step reaches from a frame's (collision-free; not yet pruned)."""
        n_parts = self.n_parts
        led, parts = np.divmod(keys, n_parts)
        delivered, carried = self.delivered[parts], self.carried[parts]
        # the follower's step: moves and stays, starts of picks and drops, the phases after
        moved = bits.astype(np.float32) @ self.moves > 0
        row, k = np.nonzero(bits[:, self.pick_w] & (self.parts[delivered, 1:] >= 0) & (carried < 0)[:, None])
        starts = [np.column_stack([led[row], parts[row], k, np.ones_like(k)])]
        row = np.flatnonzero(self.may_drop(led, parts))
        row = row[bits[row, self.place_w[carried[row]]]]
        starts.append(np.column_stack([led[row], parts[row], carried[row], np.ones_like(row)]))
        second = inside[inside[:, 3] == 1] + np.array([0, 0, 0, 1])
        inside_next = np.concatenate([*starts, second]).astype(np.intp)
        ending = inside[inside[:, 3] == 2]
        e_parts, e_part = ending[:, 1], ending[:, 2]
        dropped = self.carried[e_parts] >= 0
        ended_parts = np.where(dropped, self.parts[self.delivered[e_parts] | 1 << e_part, 0],
                               self.parts[self.delivered[e_parts], e_part + 1])
        end_cell = np.where(dropped, self.place_w[e_part], self.pick_w[e_part])
        # the leader's step: it waits where it may, or takes its next step as the follower's
        # parts when the step began allow (and the follower did not mirror it)
        mirrored = moved
        advancing = self.may_lead(led, parts)
        at_mirror = np.flatnonzero(advancing & (self.mirror_a[led] >= 0))
        if len(at_mirror):
            mirrored = moved.copy()
            a, b = self.mirror_a[led[at_mirror]], self.mirror_b[led[at_mirror]]
            came = bits[at_mirror] & (self.moves[:, a].T > 0)
            came[np.arange(len(at_mirror)), b] = False
            mirrored[at_mirror, a] = came.any(axis=1)
        waits, e_waits = self.may_wait[led], self.may_wait[ending[:, 0]]
        e_leads = self.may_lead(ending[:, 0], e_parts)
        blocks = [led[waits] * n_parts + parts[waits], (led[advancing] + 1) * n_parts + parts[advancing],
                  ending[e_waits, 0] * n_parts + ended_parts[e_waits],
                  (ending[e_leads, 0] + 1) * n_parts + ended_parts[e_leads]]
        # the same states reached several ways merged (each moved row's key is one of a kind in
        # its block; an op's end is one waypoint), then the step-end collisions
        keys, row = np.unique(np.concatenate(blocks), return_inverse=True)
        rows = np.split(row, np.cumsum([len(b) for b in blocks])[:-1])
        bits = np.zeros((len(keys), len(self.cells)), bool)
        bits[rows[0]] = moved[waits]
        bits[rows[1]] |= mirrored[advancing]
        bits[rows[2], end_cell[e_waits]] = True
        bits[rows[3], end_cell[e_leads]] = True
        bits &= self.clear[keys // n_parts]
        waits = self.may_wait[inside_next[:, 0]]
        leads = self.may_lead(inside_next[:, 0], inside_next[:, 1])
        inside = np.concatenate([inside_next[waits], inside_next[leads] + np.array([1, 0, 0, 0])])
        m = max(len(self.pieces), 1)
        code = ((inside[:, 0] * n_parts + inside[:, 1]) * m + inside[:, 2]) * 2 + inside[:, 3] - 1
        inside = inside[np.unique(code, return_index=True)[1]]
        op_cell = np.where(self.carried[inside[:, 1]] >= 0, self.place_w[inside[:, 2]], self.pick_w[inside[:, 2]])
        inside = inside[self.clear[inside[:, 0], op_cell]]
        return keys, bits, inside

    def _trace_back(self, frames, goal: int) -> list[dict]:
        """The steps from the start to the goal state, one frame back at a time: each state a
        frame holds, some state of the frame before leads to (the frames hold first reaches)."""
        grid, n_parts = self.task.grid, self.n_parts
        state = ("at", *divmod(goal, n_parts), int(np.flatnonzero(self._row(frames[-1], goal))[0]))
        steps = []
        for frame in reversed(frames[:-1]):
            before, follow_step = self._step_back(state, frame)
            led, led_before = state[1], before[1]
            led_step = self.tour[led_before] if led_before < led else ("stay", 0, None, grid.cell(int(self.along[led])))
            steps.append({self.names[0]: led_step, self.names[1]: follow_step})
            state = before
        return steps[::-1]

    def _row(self, frame, key: int) -> np.ndarray | None:
        keys, bits, _ = frame
        n = np.searchsorted(keys, key)
        return bits[n] if n < len(keys) and keys[n] == key else None

    def _step_back(self, state, frame):
        """A state of `frame` from which one step leads to `state` (("at", steps done, parts,
        waypoint) or ("inside", steps done, parts, part, phases done)), and the follower's step."""
        grid, n_parts = self.task.grid, self.n_parts
        _, _, inside = frame
        inside_before = set(map(tuple, inside.tolist()))
        kind, led, parts = state[:3]
        delivered, carried = int(self.delivered[parts]), int(self.carried[parts])

        def cell(w):
            return grid.cell(int(self.cells[w]))

        def led_ok(led_b, parts_b):
            return led_b == led or bool(self.may_lead(np.array([led_b]), np.array([parts_b]))[0])

        for led_b in ([led] if self.may_wait[led] else []) + ([led - 1] if led > 0 else []):
            if kind == "at":
                w = state[3]
                # the last phase of a pick (of the part it carries) or of a drop (of a part delivered)
                ends = [(self.parts[delivered, 0], carried, "pick")] if carried >= 0 and w == self.pick_w[carried] else []
                ends += [(self.parts[delivered & ~(1 << k), k + 1], k, "drop") for k in range(len(self.pieces))
                         if carried < 0 and delivered >> k & 1 and w == self.place_w[k]]
                for parts_b, k, op in ends:
                    if parts_b >= 0 and (led_b, parts_b, k, 2) in inside_before and led_ok(led_b, parts_b):
                        return ("inside", led_b, parts_b, k, 2), (op, 3, self.pieces[k].name, cell(w))
                row = self._row(frame, led_b * n_parts + parts)
                if row is not None and led_ok(led_b, parts):
                    came = row & (self.moves[:, w] > 0)
                    if led_b < led and self.mirror_a[led_b] == w:
                        came[self.mirror_b[led_b]] = False
                    if came.any():
                        w_b = w if came[w] else int(np.flatnonzero(came)[0])
                        return ("at", led_b, parts, w_b), ("stay" if w_b == w else "move", 0, None, cell(w))
            else:
                k, phases = state[3:]
                op = "drop" if carried >= 0 else "pick"
                w = self.place_w[k] if op == "drop" else self.pick_w[k]
                if not led_ok(led_b, parts):
                    continue
                if phases == 2 and (led_b, parts, k, 1) in inside_before:
                    return ("inside", led_b, parts, k, 1), (op, 2, self.pieces[k].name, cell(w))
                row = self._row(frame, led_b * n_parts + parts)
                if phases == 1 and row is not None and row[w] and (
                        op == "pick" or self.may_drop(np.array([led_b]), np.array([parts]))[0]):
                    return ("at", led_b, parts, int(w)), (op, 1, self.pieces[k].name, cell(w))
        raise AssertionError("the sweep's frames hold no way to this state")


class _Seen:
    """The states earlier frames hold, by key (steps done * n_parts + parts): at which
    waypoints, and which phases of which part's pick or drop."""

    def __init__(self, n_steps: int, n_parts: int, n_cells: int, n_pieces: int):
        self.n_parts = n_parts
        self.row_of = np.full(n_steps * n_parts, -1, np.int64)  # key -> its row here (-1: none yet)
        self.at = np.zeros((64, n_cells), bool)
        self.inside = np.zeros((64, max(n_pieces, 1), 2), bool)
        self.rows = 0

    def first_reaches(self, keys, bits, inside):
        """Of a frame's states, those no earlier frame holds (from now on held, too)."""
        rows = self._rows(keys)
        bits &= ~self.at[rows]
        self.at[rows] |= bits
        live = bits.any(axis=1)
        rows = self._rows(inside[:, 0] * self.n_parts + inside[:, 1])
        fresh = ~self.inside[rows, inside[:, 2], inside[:, 3] - 1]
        inside = inside[fresh]
        self.inside[rows[fresh], inside[:, 2], inside[:, 3] - 1] = True
        return keys[live], bits[live], inside

    def _rows(self, keys: np.ndarray) -> np.ndarray:
        """The rows of these keys, new ones numbered (and the arrays grown to hold them)."""
        new = np.unique(keys[self.row_of[keys] < 0])
        self.row_of[new] = self.rows + np.arange(len(new))
        self.rows += len(new)
        if self.rows > len(self.at):
            grow = max(self.rows, 2 * len(self.at)) - len(self.at)
            self.at = np.concatenate([self.at, np.zeros((grow, self.at.shape[1]), bool)])
            self.inside = np.concatenate([self.inside, np.zeros((grow, *self.inside.shape[1:]), bool)])
        return self.row_of[keys]
