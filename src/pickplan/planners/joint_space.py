"""The published methods over pickplan's step model: the whole cell as one agent, its joint
states enumerated, solved by breadth first search (bfs) or by value iteration (vi), in numpy.

A joint state is both arms' states at a step end (each arm's waypoint or the phase of its pick
or drop, its load: the part in hand and the parts delivered; pickplan.planners.allocation.
joint_search.ArmStates), within one allocation of the parts to the arms. The successor relation
is that of the allocation searches, built from the same per-arm steps (moves, stays, phases,
drops waiting for a part of the other arm to be picked) and the task's own arrays (task.free for
collisions, task.moves for swaps): this module only lists it explicitly, state by state, where
the allocation search steps whole frames of states at once. The allocations are one choice
made before the first step: the space is the union of the allocations' joint spaces, and a
plan starts at any allocation's start state. "Reachable" is reachable from those starts, the
same for both engines.

- bfs: frame after frame from the starts to the first frame that holds a goal state (both arms
  done): its depth is the least makespan; the states counted are those of the frames searched.
- vi: every reachable state and its successors, then Bellman updates of the steps to a goal,
  V(s) = min(V(s), 1 + min over successors V(s')), from 0 at goal states and infinity elsewhere,
  until no value changes; the least makespan is the least start value, the plan traced from a
  start by successors whose value is one less.
"""

from __future__ import annotations

import time

import numpy as np

from pickplan.errors import InputError
from pickplan.plan.model import PlannerInfo
from pickplan.planners.allocation.joint_search import AllocationSearch, _ClosedBlocks
from pickplan.planners.allocation.prove import ArmModels
from pickplan.planners.base import Prepared, Request, Solution, checked_steps
from pickplan.planners.outcome import Outcome, SearchResult, search_entry

# Beyond this many reachable joint states an engine would not finish in the memory of these
# machines: bfs keeps the states searched and their predecessors (about 100 bytes a state
# measured), vi every state's successors as well (about 750 bytes a state: 1.35 GB at 1.8
# million states, the published instance's first 8 parts in mode 1).
MAX_STATES = {"bfs": 50_000_000, "vi": 10_000_000}
NONE_SEARCHED = dict(ground_actions=0, expanded=0, generated=0)  # no allocation lets each arm deliver its parts


class JointSpace:
    """The joint states of every allocation in which each arm can deliver its parts, as keys
    first arm's state * width + second arm's state (the allocation searches' numbering)."""

    def __init__(self, prepared: Prepared):
        task, allocations = prepared.task, prepared.allocations
        models = ArmModels(task, allocations)
        pairs = [(models(0, d), models(1, d)) for d in np.flatnonzero(np.isfinite(allocations.bounds))]
        self.search = search = AllocationSearch(task, pairs)
        self.n_steps = models.n_steps  # the arms' steps alone: the ground actions paired into joint steps
        self.n_allocations = len(search.allocations)
        if not self.n_allocations:
            return
        self.first, self.second = search.arms
        self.width = search.width
        self.starts = np.unique(search.starts)

    def goal(self, keys: np.ndarray) -> np.ndarray:
        a, b = np.divmod(keys, self.width)
        return self.first.goal[a] & self.second.goal[b]

    def successors(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the index in `keys` of each step's state, the key it leads to), grouped by state."""
        a, b = np.divmod(keys, self.width)
        first, second = self.first, self.second
        # a drop onto the other arm's part waits until the other arm has picked it
        may_first = (first.waits_for[a] >= 0) & (second.picked_bits[b] >> np.maximum(first.waits_for[a], 0) & 1 > 0)
        may_second = (second.waits_for[b] >= 0) & (first.picked_bits[a] >> np.maximum(second.waits_for[b], 0) & 1 > 0)
        own1, to1 = _options(a, first.steps, first.gated, may_first)
        own2, to2 = _options(b, second.steps, second.gated, may_second)
        n1, n2 = np.bincount(own1, minlength=len(keys)), np.bincount(own2, minlength=len(keys))
        start1, start2 = np.cumsum(n1) - n1, np.cumsum(n2) - n2
        ways = n1 * n2
        owner = np.repeat(np.arange(len(keys)), ways)
        r = np.arange(len(owner)) - np.repeat(np.cumsum(ways) - ways, ways)
        na = to1[start1[owner] + r // n2[owner]]
        nb = to2[start2[owner] + r % n2[owner]]
        keep = self.search.free[first.cell[na], second.cell[nb]]
        if self.search.swaps_forbidden:  # the arms trading neighbouring waypoints in one step
            pa, pb = a[owner], b[owner]
            keep &= ~(
                (first.waypoint[pa] >= 0)
                & (second.waypoint[pb] >= 0)
                & (first.waypoint[na] >= 0)
                & (second.waypoint[nb] >= 0)
                & (first.cell[na] == second.cell[pb])
                & (second.cell[nb] == first.cell[pa])
                & (first.cell[na] != first.cell[pa])
            )
        return owner[keep], na[keep].astype(np.int64) * self.width + nb[keep]

    def step(self, frm: int, to: int) -> dict:
        """Both arms' steps from joint state `frm` to `to` (arm name -> (kind, phase, part, cell after))."""
        (a, b), (na, nb) = divmod(frm, self.width), divmod(to, self.width)
        return {self.first.models[0].name: self.first.step(a, na), self.second.models[0].name: self.second.step(b, nb)}


def _options(states: np.ndarray, steps, gated, may_gated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(owner, next state) of one arm's steps from each of `states`, sorted by owner; gated
    steps only where may_gated."""
    own, to = _rows(steps, states)
    g_own, g_to = _rows(gated, states)
    keep = may_gated[g_own]
    own, to = np.concatenate([own, g_own[keep]]), np.concatenate([to, g_to[keep]])
    order = np.argsort(own, kind="stable")
    return own[order], to[order]


def _rows(matrix, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the index in `rows` of each entry, its column) of the sparse matrix's rows."""
    counts = matrix.indptr[rows + 1] - matrix.indptr[rows]
    owner = np.repeat(np.arange(len(rows)), counts)
    at = np.repeat(matrix.indptr[rows], counts) + np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, matrix.indices[at]


def _limit(engine: str, n_states: int) -> None:
    if n_states > MAX_STATES[engine]:
        raise InputError(
            f"--engine {engine}: the task has more than {MAX_STATES[engine]:,} reachable joint states, beyond what "
            "the enumerated state space holds in memory here (--planner optimal plans it)"
        )


def _frames(space: JointSpace, engine: str, stop_at_goal: bool):
    """Breadth first from the starts: (keys of all states in the order reached, the frame bounds,
    each state's predecessor's index (-1: a start), the successors (src index, dst key) of every
    state expanded, or None where stop_at_goal; the states expanded, the successors generated)."""
    keys, bounds, parent = [space.starts], [0, len(space.starts)], [np.full(len(space.starts), -1)]
    seen = _ClosedBlocks(space.first, space.second)
    seen.add(space.starts)
    n_seen = len(space.starts)
    edges = []
    frame = space.starts
    expanded = generated = 0
    while len(frame) and not (stop_at_goal and space.goal(frame).any()):
        owner, nxt = space.successors(frame)
        expanded, generated = expanded + len(frame), generated + len(nxt)
        if not stop_at_goal:
            edges.append((owner + bounds[-2], nxt))
        fresh, first = np.unique(nxt, return_index=True)
        new = ~seen.holds(fresh)
        frame, came_from = fresh[new], owner[first[new]] + bounds[-2]
        seen.add(frame)
        n_seen += len(frame)
        _limit(engine, n_seen)
        keys.append(frame)
        parent.append(came_from)
        bounds.append(bounds[-1] + len(frame))
    edges = edges if not stop_at_goal else None
    return np.concatenate(keys), bounds, np.concatenate(parent), edges, (expanded, generated)


def _finish(
    prepared: Prepared, steps: list[dict] | None, engine: str, config: str, started: float, stats: dict, work: dict
):
    """The proven optimum's checked plan, or the proof that no plan exists (every reachable state
    searched). work: the search's counts (outcome.COUNTS) but its time."""
    elapsed = time.perf_counter() - started
    timings = dict(prepared.timings) | {"planner_s": elapsed}
    stats = stats | {"searches": [search_entry(engine, **work, search_s=round(elapsed, 6))]}
    outcome, plan = Outcome.UNSOLVABLE, None
    if steps is not None:
        info = PlannerInfo(engine=engine, config=config, time_s=round(elapsed, 3), stats=stats)
        outcome, plan = Outcome.SOLVED_OPTIMALLY, checked_steps(prepared, steps, info, timings, optimal=True)
    return Solution(outcome, plan, prepared, SearchResult(outcome, None, engine, config, elapsed, stats), timings)


def breadth_first(prepared: Prepared, request: Request) -> Solution:
    """bfs: the least makespan as the depth of the first frame with a goal state."""
    started = time.perf_counter()
    space = JointSpace(prepared)
    config = "breadth first over the reachable joint states"
    if not space.n_allocations:
        return _finish(prepared, None, "bfs", config, started, {"states": 0}, NONE_SEARCHED)
    keys, bounds, parent, _, (expanded, generated) = _frames(space, "bfs", stop_at_goal=True)
    stats = {"states": len(keys), "iterations": len(bounds) - 2, "allocations": space.n_allocations}
    work = dict(ground_actions=space.n_steps, expanded=expanded, generated=generated)
    last = keys[bounds[-2] :]
    if not len(last) or not space.goal(last).any():
        return _finish(prepared, None, "bfs", config, started, stats, work)
    at = bounds[-2] + int(np.flatnonzero(space.goal(last))[0])
    path = [at]
    while parent[path[-1]] >= 0:
        path.append(int(parent[path[-1]]))
    steps = [space.step(int(keys[i]), int(keys[j])) for i, j in zip(path[:0:-1], path[-2::-1])]
    return _finish(prepared, steps, "bfs", config, started, stats, work)


def value_iteration(prepared: Prepared, request: Request) -> Solution:
    """vi: Bellman updates of the steps to a goal over every reachable joint state."""
    started = time.perf_counter()
    space = JointSpace(prepared)
    config = "value iteration over the reachable joint states"
    if not space.n_allocations:
        return _finish(prepared, None, "vi", config, started, {"states": 0}, NONE_SEARCHED)
    keys, bounds, _, edges, (expanded, generated) = _frames(space, "vi", stop_at_goal=False)
    order = np.argsort(keys)
    src = np.concatenate([e[0] for e in edges])  # (ascending: states are expanded in the order reached)
    dst = order[np.searchsorted(keys, np.concatenate([e[1] for e in edges]), sorter=order)]
    n = len(keys)
    counts = np.bincount(src, minlength=n)
    begin = np.cumsum(counts) - counts
    has = counts > 0
    value = np.where(space.goal(keys), 0.0, np.inf)
    iterations = 0
    while True:
        iterations += 1
        best = np.full(n, np.inf)
        best[has] = np.minimum.reduceat(value[dst], begin[has]) + 1
        updated = np.minimum(value, best)
        if np.array_equal(updated, value):
            break
        value = updated
    stats = {"states": n, "iterations": iterations, "transitions": len(src), "allocations": space.n_allocations}
    work = dict(ground_actions=space.n_steps, expanded=expanded, generated=generated)
    at = int(np.argmin(value[: len(space.starts)]))
    if not np.isfinite(value[at]):
        return _finish(prepared, None, "vi", config, started, stats, work)
    steps = []
    while value[at] > 0:  # greedily: a successor one step nearer the goal
        following = dst[begin[at] : begin[at] + counts[at]]
        nxt = int(following[np.flatnonzero(value[following] == value[at] - 1)[0]])
        steps.append(space.step(int(keys[at]), int(keys[nxt])))
        at = nxt
    return _finish(prepared, steps, "vi", config, started, stats, work)
