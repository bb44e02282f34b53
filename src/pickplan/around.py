"""The other arm's shortest plan around a leader's tour, its parts in a given order: no
search, a breadth-first sweep in numpy (pickplan.split's first plan for each tour).

The leader follows its tour (pickplan.split), waiting where it may; the follower moves,
stays, picks and drops its parts in the given order. A state at a step end is (the
leader's steps done, the follower's picks and drops done, where the follower is or which
phase of a pick or drop it is in), and frame t of the sweep holds, as boolean arrays,
every state some t steps reach. A step is the follower's move then the leader's, each
allowed as in the joint encoding: the follower may not stay in the middle of a pick or
drop, nor the leader after a step it may not wait after (pickplan.sas.BUSY_KINDS); a drop
onto the pick waypoint of a part the other arm picks waits for that pick's end; the
step must end collision-free, and where the scene forbids swaps, the follower may not move
from b to a while the leader moves from a to b. The first frame that holds the end of both
gives the least makespan for this order, and the steps are traced back through the frames.

The same task with the follower's order free is the SAS task that pickplan.split solves
with A* (pickplan.sas.joint_sas, follow=): this sweep gives its optimum whenever the order
is the one that optimum uses (tests check that), in milliseconds, where A* takes tenths of
a second or more; with the follower's order the one it would take alone, it is often the
optimum, and always an upper bound on it.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
from threadpoolctl import threadpool_limits

from .plan import PDDL_KINDS
from .sas import BUSY_KINDS
from .task import Task, TaskPiece, arm_moves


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
    follower, grid = 1 - leader, task.grid
    spec = task.arms[follower]
    if any(not spec.grip[grid.flat(c)] for p in order for c in (p.pick, p.place)):
        return None
    cells = np.flatnonzero(spec.usable)  # the follower's waypoints, numbered 0..W-1 here
    number = np.full(grid.n_cells, -1)
    number[cells] = np.arange(len(cells))
    along = np.array([grid.flat(task.arms[leader].start), *(grid.flat(cell) for *_, cell in tour)])
    ops = [(kind, piece, number[grid.flat(cell)]) for piece in order
           for kind, cell in (("pick", piece.pick), ("drop", piece.place))]
    op_cell = np.array([cell for *_, cell in ops], dtype=np.intp)
    n_steps, n_ops = len(along), len(ops)  # leader: steps done 0..n_steps-1; follower: ops done 0..n_ops

    may_wait = may_wait_after(tour)
    may_start, may_advance = _vacancies(task, tour, ops, n_steps)
    if may_start is None:
        return None
    moves = np.zeros((len(cells), len(cells)), np.float32)  # [from, to]: a move or a stay
    own = arm_moves(task.moves, spec)
    moves[number[own[:, 0]], number[own[:, 1]]] = 1
    np.fill_diagonal(moves, 1)
    free = task.free(0, 1) if leader == 0 else task.free(0, 1).T  # [leader's cell, follower's cell]
    clear = free[along][:, cells]  # [leader's steps done, follower's waypoint]
    # where swaps are forbidden, the leader's steps from a to b the follower may not mirror:
    # (steps done before, a, b), and for each, the follower's moves onto a but from b
    mirror = np.array([(i, number[a], number[b]) for i, (a, b) in enumerate(zip(along, along[1:]))
                       if task.scene.swaps == "forbid" and a != b and min(number[a], number[b]) >= 0],
                      dtype=np.intp).reshape(-1, 3)
    onto_a_not_from_b = moves[:, mirror[:, 1]].T > 0  # [mirror step, from]
    onto_a_not_from_b[np.arange(len(mirror)), mirror[:, 2]] = False

    # the states at a step end: at[leader's steps done, follower's ops done, its waypoint], and
    # inside[leader's steps done, op, phases done - 1] for phases 1 and 2 of an op (at its waypoint)
    at = np.zeros((n_steps, n_ops + 1, len(cells)), bool)
    at[0, 0, number[grid.flat(spec.start)]] = True
    inside = np.zeros((n_steps, n_ops, 2), bool)
    frames, seen_at, seen_inside = [(at, inside)], at.copy(), inside.copy()
    every_op = np.arange(n_ops)
    while not at[-1, -1].any():
        if len(frames) >= shorter_than:
            return None
        # the follower's step (the leader's steps done so far decide whether a drop may start)
        moved = np.zeros_like(at)  # (a matrix product over the rows any state is in: a few of them)
        rows = np.flatnonzero(at.any(axis=2).ravel())
        moved.reshape(-1, len(cells))[rows] = at.reshape(-1, len(cells))[rows].astype(np.float32) @ moves > 0
        phased = np.empty_like(inside)
        phased[:, :, 0] = at[:, every_op, op_cell] & may_start
        phased[:, :, 1] = inside[:, :, 0]
        done = np.zeros_like(at)  # an op's last phase
        done[:, every_op + 1, op_cell] = inside[:, :, 1]
        # the leader's: it waits where it may, or takes its next step (which the follower may not mirror),
        # as the follower's ops done when the step began allow
        beside = moved
        if len(mirror):
            beside = moved.copy()
            led, onto = mirror[:, 0], mirror[:, 1]
            beside[led, :, onto] = (at[led] & onto_a_not_from_b[:, None, :]).any(axis=2)
        at = (moved | done) & may_wait[:, None, None]
        at[1:] |= beside[:-1] & may_advance[:-1, :, None]
        at[1:, 1:] |= done[:-1, 1:] & may_advance[:-1, :-1, None]
        inside = phased & may_wait[:, None, None]
        inside[1:] |= phased[:-1] & may_advance[:-1, :-1, None]
        at &= clear[:, None, :]
        inside &= clear[:, op_cell][:, :, None]
        # a shortest plan reaches a state no earlier frame holds at every step: with none, there is no plan
        if not (at & ~seen_at).any() and not (inside & ~seen_inside).any():
            return None
        seen_at |= at
        seen_inside |= inside
        frames.append((at, inside))
    if len(frames) > shorter_than:  # (nothing to do at all: a plan of no steps)
        return None

    names = (task.arms[leader].name, task.arms[follower].name)
    state = (n_steps - 1, ("at", n_ops, int(np.flatnonzero(at[-1, -1])[0])))
    steps = []
    mirror_of = {int(i): (int(a), int(b)) for i, a, b in mirror}  # steps done -> (a, b)
    for at_before, inside_before in reversed(frames[:-1]):
        before = _step_back(state, at_before, inside_before, moves, may_wait, may_start, may_advance, op_cell,
                            mirror_of)
        (led_before, followed_before), (led, (place, n, k)) = before, state
        led_step = tour[led_before] if led_before < led else ("stay", 0, None, grid.cell(int(along[led])))
        if place == "inside":  # phase k of op n
            follow_step = (ops[n][0], k, ops[n][1].name, grid.cell(int(cells[op_cell[n]])))
        elif followed_before[0] == "inside":  # phase 3 of the op before
            follow_step = (ops[n - 1][0], 3, ops[n - 1][1].name, grid.cell(int(cells[k])))
        else:  # a move from that waypoint, or a stay
            follow_step = ("stay" if followed_before[2] == k else "move", 0, None, grid.cell(int(cells[k])))
        steps.append({names[0]: led_step, names[1]: follow_step})
        state = before
    return steps[::-1]


def _vacancies(task: Task, tour: list[tuple], ops: list[tuple], n_steps: int):
    """may_start[leader's steps done, op]: the follower may start that op (a drop onto the
    pick waypoint of the leader's part waits until the leader's pick has ended);
    may_advance[leader's steps done, follower's ops done]: the leader may take its next
    step (its drop onto a follower's part's pick waypoint waits for that pick's end).
    (None, None) if a drop is onto a part its own arm picks only later, or no arm picks."""
    lies_at = {p.pick: p.name for p in task.pending}
    risen = {part: i + 1 for i, (kind, phase, part, _) in enumerate(tour) if kind == "pick" and phase == 3}
    picked = {op[1].name: n + 1 for n, op in enumerate(ops) if op[0] == "pick"}  # ops done once it has risen
    may_start = np.ones((n_steps, len(ops)), bool)
    for n, (kind, piece, _) in enumerate(ops):
        part = lies_at.get(piece.place) if kind == "drop" else None
        if part is None or part == piece.name:
            continue
        if part in risen:
            may_start[:, n] = np.arange(n_steps) >= risen[part]
        elif picked.get(part, len(ops) + 1) > n:
            return None, None
    may_advance = np.ones((n_steps, len(ops) + 1), bool)
    for i, (kind, phase, piece, cell) in enumerate(tour):
        part = lies_at.get(cell) if kind == "drop" and phase == 1 else None
        if part is None or part == piece or risen.get(part, n_steps) <= i:
            continue
        if part not in picked:
            return None, None
        may_advance[i] = np.arange(len(ops) + 1) >= picked[part]
    return may_start, may_advance


def _step_back(state, at, inside, moves, may_wait, may_start, may_advance, op_cell, mirror_of):
    """A state of the frame before (arrays at, inside) from which one step leads to `state`
    ((leader's steps done, ("at", ops done, waypoint) or ("inside", op, phases done))): the
    sweep built the frames forward from the start, so there is one. mirror_of: the leader's
    steps done -> (a, b) where its next step goes from a to b and the follower may not
    mirror it."""
    led, (place, n, k) = state  # (inside op n, the follower has done n ops)
    for before in ([led] if may_wait[led] else []) + ([led - 1] if led > 0 else []):
        waited = before == led
        if place == "at" and n > 0 and k == op_cell[n - 1] and inside[before, n - 1, 1] and (
                waited or may_advance[before, n - 1]):
            return before, ("inside", n - 1, 2)
        if not (waited or may_advance[before, n]):
            continue
        if place == "at":
            came = np.flatnonzero(at[before, n] & (moves[:, k] > 0))
            if not waited and mirror_of.get(before, (None,))[0] == k:
                came = came[came != mirror_of[before][1]]
            if len(came):
                return before, ("at", n, k if k in came else int(came[0]))
        elif k == 1:
            if at[before, n, op_cell[n]] and may_start[before, n]:
                return before, ("at", n, int(op_cell[n]))
        elif inside[before, n, 0]:
            return before, ("inside", n, 1)
    raise AssertionError("the sweep's frames hold no way to this state")
