"""An arm's shortest plan around the plan of the arms planned before it, by a breadth-first
search in numpy (prioritized planning's plans around each tour; no planner process).

The leaders (one arm's tour, or the joint plan of several arms: pickplan.planners.prioritized.
planner) follow their steps together, all waiting where none is in the middle of a pick or drop;
the follower moves, stays, picks and drops its parts one at a time, in a given order
(around_in_order) or in any (around_in_any_order). A state at a step end is (the leaders' steps done, the
follower's load: the set of its parts delivered and the part in its hand, if any; where
the follower is, or which phase of a pick or drop it is in). A step is the follower's then
the leaders', each allowed as in the step model: the follower may not stay in the
middle of a pick or drop, nor the leaders after a step one of them may not wait after
(pickplan.task.step_model.BUSY_KINDS); a drop onto the pick waypoint of a part still lying
there waits for that part's pick to end; the step must end collision-free with every leader; and where
the scene forbids swaps, the follower may not move from b to a while a leader moves from a to b.

Frame t of the search holds the states that t steps reach and no fewer, as rows of bits,
one row per (the leaders' steps done, the follower's load), one column per waypoint of the
follower and per phase done of a pick or drop; one matrix product per frame makes the
follower's moves, stays and second phases. What may follow a state does not depend on when it is
reached, so a state an earlier frame holds is dropped (a closed list: every step costs the
same, so breadth first is exact), and so is one from which no plan can end before the
bound (t plus the larger of the leaders' steps left and the follower's least steps left
alone, nothing in its way: an admissible estimate, from a Held-Karp table over its parts
with the order free). The first frame that holds the end of both gives the least makespan,
and the steps are traced back through the frames.

With the order free and one leader this is the task that A* solves on the joint SAS task in
which the leader follows its tour (the reference in tests/reference/around_astar.py); the search gives
A*'s optimum (the tests check it, and docs/performance.md on 338 tours) in a fraction of
its time. Its rows grow as the loads do, every set of the follower's parts with one in
hand (28,672 at 12 parts), so the order-free search takes at most MAX_ANY_ORDER_PARTS.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager

import numpy as np
from threadpoolctl import threadpool_limits

from pickplan.planners.arm_space import ArmSpace, Bound
from pickplan.task.step_model import BUSY_KINDS, PDDL_KINDS
from pickplan.task.task import Task, TaskPart

MAX_ANY_ORDER_PARTS = 12


class _BlasUsers:
    """The threads inside one_blas_thread: the first to enter sets the limit, the last to leave restores it."""

    lock = threading.Lock()
    count = 0
    limits: threadpool_limits | None = None


@contextmanager
def one_blas_thread():
    """BLAS on one thread while inside (a setting of the whole process, restored when the
    last of overlapping users leaves): the search's matrix products are small, and more
    threads only spin after each, taking the CPU of the planner processes beside it (twice
    the search's CPU time, no faster)."""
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


def may_wait_after(tour: list[dict], ready: bool = True) -> np.ndarray:
    """bool [steps of the tour + 1]: whether the arms following the tour (joint steps: arm name
    -> step) may all wait once they have done so many of its steps (where one is in the middle
    of a pick or drop, no; at the start, if `ready`: none is under way)."""
    idle = [all(PDDL_KINDS[(kind, phase)] not in BUSY_KINDS for kind, phase, *_ in step.values()) for step in tour]
    return np.array([ready, *idle], bool)


def joint_tour(task: Task, arm: int, tour: list[tuple]) -> list[dict]:
    """One arm's tour (steps: (kind, phase, part, cell after the step)) as joint steps of that arm alone."""
    name = task.arms[arm].name
    return [{name: step} for step in tour]


def around_in_order(
    task: Task,
    leaders: list[int],
    tour: list[dict],
    follower: int,
    order: list[TaskPart],
    shorter_than: Bound = float("inf"),
    deadline: float | None = None,
    later: frozenset[str] = frozenset(),
    counts: dict | None = None,
) -> list[dict] | None:
    """The joint steps (arm name -> (kind, phase, part, cell after the step)) of the least
    makespan in which the leaders follow `tour` (such steps, one entry per leader) and the
    follower delivers `order`, one after another; None if there is none of fewer than
    `shorter_than` steps. Raises TimeoutError once time.perf_counter() has passed `deadline`.
    `later`: the parts of arms planned after these, whose picks neither the leaders' drops nor
    the follower's wait for yet (their arms' turns make the arms before them wait). `counts`, if
    given, gains the states expanded and generated."""
    return _Search(task, leaders, tour, follower, order, True, later).run(shorter_than, deadline, counts)


def around_in_any_order(
    task: Task,
    leaders: list[int],
    tour: list[dict],
    follower: int,
    parts: list[TaskPart],
    shorter_than: Bound = float("inf"),
    deadline: float | None = None,
    later: frozenset[str] = frozenset(),
    counts: dict | None = None,
) -> list[dict] | None:
    """The same with the follower's parts (at most MAX_ANY_ORDER_PARTS) in any order: the
    least makespan around the tour."""
    if len(parts) > MAX_ANY_ORDER_PARTS:
        raise ValueError(f"around_in_any_order: {len(parts)} parts, at most {MAX_ANY_ORDER_PARTS}")
    return _Search(task, leaders, tour, follower, parts, False, later).run(shorter_than, deadline, counts)


class _Search(ArmSpace):
    """One search's task, as arrays: the follower's model (its loads numbered: all of them with
    the order free, those along the order else) and the leaders' tour."""

    def __init__(
        self,
        task: Task,
        leaders: list[int],
        tour: list[dict],
        follower: int,
        parts: list[TaskPart],
        in_order: bool,
        later: frozenset[str],
    ):
        grid = task.grid
        super().__init__(task, follower, parts, in_order)
        self.task, self.tour, self.later = task, tour, later
        self.leader_names = [task.arms[n].name for n in leaders]
        starts = [grid.flat(task.arms[n].start) for n in leaders]
        along = [starts, *([grid.flat(step[name][3]) for name in self.leader_names] for step in tour)]
        self.along = along = np.array(along, np.intp).reshape(len(tour) + 1, len(leaders))  # [steps done, leader]
        self.n_steps = len(along)  # the leaders' steps done: 0..n_steps-1
        if not self.possible:
            return
        self.possible = self._precedences()
        if not self.possible:
            return
        self.may_wait = may_wait_after(tour, all(task.arms[n].underway is None for n in leaders))
        cells, number = self.cells, self.number
        self.clear = np.ones((self.n_steps, len(cells)), bool)  # [leaders' steps done, follower's waypoint]
        for n, leader in enumerate(leaders):
            self.clear &= task.free(leader, follower)[along[:, n]][:, cells]
        # where swaps are forbidden, each leader's step from a to b after so many steps, which the
        # follower may not mirror (moving from b onto a): a and b by steps done and leader (-1: none)
        self.mirror_a = np.full(along.shape, -1, np.intp)
        self.mirror_b = np.full(along.shape, -1, np.intp)
        if task.scene.swaps == "forbid":
            a, b = number[along[:-1]], number[along[1:]]
            rows, n = np.nonzero((along[:-1] != along[1:]) & (a >= 0) & (b >= 0))
            self.mirror_a[rows, n], self.mirror_b[rows, n] = a[rows, n], b[rows, n]
        # a state's row: the follower's columns (pickplan.planners.arm_space); one matrix product per
        # frame with self.steps makes the follower's moves, stays and the ops' second phases
        self.clear_at = np.concatenate([self.clear, np.repeat(self.clear[:, self.pick_w], 2, axis=1)], axis=1)

    def _precedences(self) -> bool:
        """The waits for a part to be picked before a drop onto its waypoint, as tables by
        (the leader's steps done, the follower's load): may_lead, the leader may take its
        next step (a drop onto a follower's part waits for its pick); may_drop, the follower
        may start the drop of the part in its hand (onto the leader's part: once the leader
        has risen with it; onto its own: once delivered); and by (steps done, leg) may_pick, the
        follower may pick a leg the leader leaves for it at a relay cell (once its drop ended),
        as the leader's pick of one the follower leaves waits for the follower's drop (may_lead).
        False if a drop is onto a part no arm picks (or the leader picks only later), or a part
        handed over is never left."""
        lies_at = {p.pick: p.name for p in self.task.pending if p.pick is not None}
        own = self.own_picks(self.task)
        events = [(i, *step[name]) for i, step in enumerate(self.tour) for name in self.leader_names]
        risen = {part: i + 1 for i, kind, phase, part, _ in events if kind == "pick" and phase == 3}
        risen |= {p.name: 0 for p in self.task.pending if p.pick is None}  # (in a hand from the start)
        steps = np.arange(self.n_steps)[:, None]

        may_drop, others = self.drops_alone(self.task)
        self.may_drop = np.broadcast_to(may_drop, (self.n_steps, self.n_loads)).copy()
        for k, lying in enumerate(others):
            if lying is None or lying in self.later:
                continue
            if lying not in risen:
                return False
            self.may_drop[:, self.carried == k] &= steps >= risen[lying]
        # a leg the leader leaves for the follower: picked once the leader's drop of it has ended
        dropped = {part: i + 1 for i, kind, phase, part, _ in events if kind == "drop" and phase == 3}
        self.may_pick = np.ones((self.n_steps, len(self.parts)), bool)
        for k, leg in enumerate(self.parts):
            if leg.handed:
                if leg.name not in dropped:
                    return False
                self.may_pick[:, k] = steps[:, 0] >= dropped[leg.name]
        self.may_lead = np.ones((self.n_steps, self.n_loads), bool)
        self.may_lead[-1] = False  # (the tour's end)
        for i, kind, phase, part, cell in events:
            lying = lies_at.get(cell) if kind == "drop" and phase == 1 else None
            if lying is None or lying == part or lying in self.later or risen.get(lying, self.n_steps) <= i:
                continue
            if lying not in own:
                return False
            self.may_lead[i] &= self.picked(own[lying])
        lies = {p.name: p.pick for p in self.task.pending}
        legs = {p.name: k for k, p in enumerate(self.parts)}
        for i, kind, phase, part, cell in events:  # a part the follower leaves for a leader
            if kind == "pick" and phase == 1 and lies.get(part) != cell:
                if part not in legs:
                    return False
                self.may_lead[i] &= self.has(legs[part])  # (its drop at the relay cell has ended)
        return True

    def run(self, shorter_than: Bound, deadline: float | None, counts: dict | None = None) -> list[dict] | None:
        """counts, if given, gains the states expanded and generated (outcome.COUNTS' keys)."""
        counts = {} if counts is None else counts
        if not self.possible:
            return None
        bound = shorter_than if callable(shorter_than) else lambda: shorter_than
        n_loads = self.n_loads
        # a frame: keys (steps done * n_loads + load), sorted, and bits [row, column]: the
        # follower's waypoints, then the phases of a pick (two per part) and of a drop
        keys = np.array([self.start_load], dtype=np.int64)
        bits = np.zeros((1, self.n_columns), bool)
        bits[0, self.start] = True
        frames = [(keys, bits)]
        seen = _ClosedRows(self.n_steps * n_loads, self.n_columns)
        seen.first_reaches(keys, bits)
        goal = (self.n_steps - 1) * n_loads + self.done
        ends = self.end_columns(self.task)
        while (reached := _row(frames[-1], goal)) is None or not reached[ends].any():
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("around a tour: past the deadline")
            limit = bound()
            if len(frames) >= limit:
                return None
            counts["expanded"] = counts.get("expanded", 0) + int(bits.sum())
            keys, bits = self._next_frame(keys, bits)
            counts["generated"] = counts.get("generated", 0) + int(bits.sum())
            t = len(frames)  # steps to reach the new frame
            led, loads = np.divmod(keys, n_loads)
            bits &= t + np.maximum(self.n_steps - 1 - led[:, None], self.left_at(loads)) < limit
            keys, bits = seen.first_reaches(keys, bits)
            if not len(keys):
                return None  # no state left that a plan shorter than the bound goes through
            frames.append((keys, bits))
        # (the bound may have fallen while the last frame was made; or there was nothing to do at all)
        if len(frames) - 1 >= bound():
            return None
        return self._trace_back(frames, goal, ends, deadline)

    def _next_frame(self, keys, bits):
        """The states one step reaches from a frame's (collision-free; not yet pruned)."""
        n_loads, W, m = self.n_loads, len(self.cells), len(self.parts)
        led, loads = np.divmod(keys, n_loads)
        carried = self.carried[loads]
        # the follower's step: moves, stays and a pick's or drop's next phase in one product; the
        # starts of picks and drops; the ends of picks and drops (into the next load's row)
        moved = bits.astype(np.float32) @ self.steps > 0
        moved[:, W : W + 2 * m : 2] = bits[:, self.pick_w] & (self.after_pick[loads] >= 0) & self.may_pick[led]
        if m:  # (with no parts, no drop either)
            in_hand = np.maximum(carried, 0)
            moved[:, W + 2 * m] = self.may_drop[led, loads] & bits[np.arange(len(keys)), self.place_w[in_hand]]
        row, k = np.nonzero(bits[:, W + 1 : W + 2 * m : 2])  # a pick's last phase
        dropped = np.flatnonzero(bits[:, W + 2 * m + 1])  # a drop's
        e_led = np.concatenate([led[row], led[dropped]])
        e_before = np.concatenate([loads[row], loads[dropped]])
        e_after = np.concatenate([self.after_pick[loads[row], k], self.after_drop[loads[dropped]]])
        e_cell = np.concatenate([self.pick_w[k], self.place_w[carried[dropped]]])
        # the leader's step: it waits where it may, or takes its next step as the follower's load
        # when the step began allows (and the follower did not mirror it)
        leads = self.may_lead[led, loads]
        mirrored = moved.copy() if (self.mirror_a[led[leads]] >= 0).any() else moved
        for n in range(self.mirror_a.shape[1]):  # (two leaders never step onto one waypoint: apart)
            at_mirror = np.flatnonzero(leads & (self.mirror_a[led, n] >= 0))
            if len(at_mirror):
                a, b = self.mirror_a[led[at_mirror], n], self.mirror_b[led[at_mirror], n]
                came = bits[at_mirror, :W] & (self.moves[:, a].T > 0)
                came[np.arange(len(at_mirror)), b] = False
                mirrored[at_mirror, a] = came.any(axis=1)
        waits, e_waits, e_leads = self.may_wait[led], self.may_wait[e_led], self.may_lead[e_led, e_before]
        blocks = [
            led[waits] * n_loads + loads[waits],
            (led[leads] + 1) * n_loads + loads[leads],
            e_led[e_waits] * n_loads + e_after[e_waits],
            (e_led[e_leads] + 1) * n_loads + e_after[e_leads],
        ]
        # the same states reached several ways merged (each moved row's key is one of a kind in
        # its block; an op's end is one waypoint), then the step-end collisions
        keys, row = np.unique(np.concatenate(blocks), return_inverse=True)
        ends = np.cumsum([len(b) for b in blocks]).tolist()
        bits = np.zeros((len(keys), self.n_columns), bool)
        bits[row[: ends[0]]] = moved[waits]
        bits[row[ends[0] : ends[1]]] |= mirrored[leads]
        bits[row[ends[1] : ends[2]], e_cell[e_waits]] = True
        bits[row[ends[2] :], e_cell[e_leads]] = True
        led, carried = keys // n_loads, self.carried[keys % n_loads]
        bits[:, : W + 2 * m] &= self.clear_at[led]
        if m:
            bits[:, W + 2 * m :] &= self.clear[led, self.place_w[np.maximum(carried, 0)]][:, None]
        return keys, bits

    def _trace_back(self, frames, goal: int, ends: np.ndarray, deadline: float | None) -> list[dict]:
        """The steps from the start to the goal state, one frame back at a time: each state a
        frame holds, some state of the frame before leads to (the frames hold first reaches)."""
        grid = self.task.grid
        led, load = divmod(goal, self.n_loads)
        state = (led, load, int(ends[_row(frames[-1], goal)[ends]][0]))
        steps = []
        for frame in reversed(frames[:-1]):
            if deadline is not None and time.perf_counter() > deadline:
                raise TimeoutError("around a tour: past the deadline")
            before, follow_step = self._step_back(state, frame)
            led, led_before = state[0], before[0]
            if led_before < led:
                led_step = self.tour[led_before]
            else:
                led_step = {n: ("stay", 0, None, grid.cell(int(c))) for n, c in zip(self.leader_names, self.along[led])}
            steps.append({**led_step, self.name: follow_step})
            state = before
        return steps[::-1]

    def _step_back(self, state, frame):
        """A state of `frame` from which one step leads to `state` ((steps done, load, column)),
        and the follower's step."""
        grid, n_loads, W, m = self.task.grid, self.n_loads, len(self.cells), len(self.parts)
        led, load, column = state
        delivered, carried = int(self.delivered[load]), int(self.carried[load])

        def cell(w):
            return grid.cell(int(self.cells[w]))

        def holds(led_b, load_b, column_b):
            row = _row(frame, led_b * n_loads + load_b)
            return row is not None and row[column_b]

        for led_b in ([led] if self.may_wait[led] else []) + ([led - 1] if led > 0 else []):

            def leader_may(load_b, led_b=led_b):
                return led_b == led or self.may_lead[led_b, load_b]

            if column < W:
                w = column
                # the last phase of a pick (of the part in hand) or of a drop (of a part delivered)
                ends = (
                    [(self.load_of[delivered, 0], W + 2 * carried + 1, carried, "pick")]
                    if carried >= 0 and w == self.pick_w[carried]
                    else []
                )
                ends += [
                    (self.load_of[delivered & ~(1 << k), k + 1], W + 2 * m + 1, k, "drop")
                    for k in range(m)
                    if carried < 0 and delivered >> k & 1 and w == self.place_w[k]
                ]
                for load_b, column_b, k, op in ends:
                    if load_b >= 0 and leader_may(load_b) and holds(led_b, load_b, column_b):
                        return (led_b, load_b, column_b), (op, 3, self.parts[k].name, cell(w))
                row = _row(frame, led_b * n_loads + load)
                if row is not None and leader_may(load):
                    came = row[:W] & (self.moves[:, w] > 0)
                    if led_b < led:
                        came[self.mirror_b[led_b][self.mirror_a[led_b] == w]] = False
                    if came.any():
                        w_b = w if came[w] else int(np.flatnonzero(came)[0])
                        return (led_b, load, w_b), ("stay" if w_b == w else "move", 0, None, cell(w))
                continue
            if not leader_may(load):
                continue
            dropping = column >= W + 2 * m
            k = carried if dropping else (column - W) // 2
            phases = (column - W) % 2 + 1  # phases done in this state
            op, w = ("drop", self.place_w[k]) if dropping else ("pick", self.pick_w[k])
            if phases == 2 and holds(led_b, load, column - 1):
                return (led_b, load, column - 1), (op, 2, self.parts[k].name, cell(w))
            may = self.may_drop[led_b, load] if dropping else self.may_pick[led_b, k]
            if phases == 1 and holds(led_b, load, w) and may:
                return (led_b, load, int(w)), (op, 1, self.parts[k].name, cell(w))
        raise AssertionError("the search's frames hold no way to this state")


def _row(frame, key: int) -> np.ndarray | None:
    """The frame's waypoint bits of an "at" key (its keys are sorted), None if it has none."""
    keys, bits = frame[:2]
    n = np.searchsorted(keys, key)
    return bits[n] if n < len(keys) and keys[n] == key else None


class _ClosedRows:
    """The states earlier frames hold: by key (steps done * n_loads + load), their columns."""

    def __init__(self, n_keys: int, n_columns: int):
        self.row_of = np.full(n_keys, -1, np.int32)  # key -> its row here (-1: none yet)
        self.held = np.zeros((64, n_columns), bool)
        self.rows = 0

    def first_reaches(self, keys, bits):
        """Of a frame's states, those no earlier frame holds (from now on held, too)."""
        live = bits.any(axis=1)
        keys, bits = keys[live], bits[live]
        new = np.unique(keys[self.row_of[keys] < 0])
        self.row_of[new] = self.rows + np.arange(len(new))
        self.rows += len(new)
        if self.rows > len(self.held):
            grow = max(self.rows, 2 * len(self.held)) - len(self.held)
            self.held = np.concatenate([self.held, np.zeros((grow, self.held.shape[1]), bool)])
        rows = self.row_of[keys]
        bits &= ~self.held[rows]
        self.held[rows] |= bits
        live = bits.any(axis=1)
        return keys[live], bits[live]
