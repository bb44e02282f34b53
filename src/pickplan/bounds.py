"""A cheap admissible lower bound on the makespan, from the task alone (no search).

Every argument ignores the other arms' obstruction (so it can only underestimate):
- every part p is carried by one arm a that must reach p, pick it (3 steps),
  carry it and drop it (3 steps): at least min_a d_a(start_a, pick) + 3 +
  d_a(pick, place) + 3 steps pass before p is delivered;
- an arm handles its parts one after another. Before picking p it arrives at
  p's pick waypoint from its start or from the place of another part it carried,
  so it spends at least approach_a(p) = min(d_a(start_a, pick_p), min over other
  parts q of d_a(place_q, pick_p)) moving there, then 3 + d_a(pick, place) + 3
  steps on p itself. Each arm is busy for at least the sum of these over the
  parts it carries; the makespan is at least the busiest arm's sum, for the best
  division of the parts between the arms (all divisions tried while there are at
  most 2^12 of them; beyond that, the total divided by the number of arms).
d_a is the number of moves between two waypoints in arm a's reachable grid.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .task import Task, move_distances

PHASE_STEPS = 3
MAX_DIVISIONS = 4096


def makespan_lower_bound(task: Task) -> int:
    pieces, finish, busy = _work(task)
    if not pieces:
        return 0
    bound = finish.min(axis=0).max()
    if (loads := _division_loads(busy)) is not None:
        bound = max(bound, loads[1].max(axis=0).min())
    else:
        bound = max(bound, math.ceil(busy.min(axis=0).sum() / len(task.arms)))
    return int(bound)


def balanced_division(task: Task) -> tuple[dict[str, int], list[float]]:
    """A division of the parts still to deliver between the arms (part name -> arm index)
    and each arm's work in it (as above). While there are at most MAX_DIVISIONS, the one
    the bound rests on: the busiest arm's work the least, ties to the least total work.
    Beyond, greedily: parts fewer arms can carry first, each to the arm whose work stays
    the smaller."""
    pieces, _, busy = _work(task)
    if (loads := _division_loads(busy)) is not None:
        divisions, per_arm = loads
        chosen = divisions[np.lexsort((per_arm.sum(axis=0), per_arm.max(axis=0)))[0]]
    else:
        chosen, work = np.zeros(len(pieces), np.intp), np.zeros(len(task.arms))
        for n in sorted(range(len(pieces)), key=lambda n: np.isfinite(busy[:, n]).sum()):
            chosen[n] = np.argmin(work + busy[:, n])
            work[chosen[n]] += busy[chosen[n], n]
    work = [float(busy[a, chosen == a].sum()) for a in range(len(task.arms))]
    return {p.name: int(a) for p, a in zip(pieces, chosen)}, work


def _work(task: Task):
    """The parts still to deliver and, per arm and part, the steps to finish it alone and the
    steps the arm is busy with it (inf: it cannot carry it)."""
    grid = task.grid
    pieces = [p for p in task.pieces if not p.delivered_at_start]
    picks = np.array([grid.flat(p.pick) for p in pieces], dtype=np.intp)
    places = np.array([grid.flat(p.place) for p in pieces], dtype=np.intp)
    finish = np.full((len(task.arms), len(pieces)), np.inf)
    busy = np.full((len(task.arms), len(pieces)), np.inf)
    every = np.arange(len(pieces))
    for a, arm in enumerate(task.arms):
        carried = np.array([arm.name in p.carriers for p in pieces], dtype=bool)
        # one breadth-first search from the start, every pick and every place
        rows = move_distances(grid, task.moves, arm, np.concatenate([[grid.flat(arm.start)], picks, places]))
        from_start = rows[0, picks]
        carry = 2 * PHASE_STEPS + rows[1 + every, places]
        between = rows[1 + len(pieces) + every][:, picks]  # [q, n]: place of q to pick of n
        np.fill_diagonal(between, np.inf)
        approach = np.minimum(from_start, between.min(axis=0, initial=np.inf))
        finish[a, carried] = (from_start + carry)[carried]
        busy[a, carried] = (approach + carry)[carried]
    return pieces, finish, busy


def _division_loads(busy: np.ndarray):
    """Every division of the parts between the arms ([division, part] -> arm) and each arm's
    work in it ([arm, division]); None beyond MAX_DIVISIONS."""
    n_arms, n_parts = busy.shape
    if n_arms ** n_parts > MAX_DIVISIONS:
        return None
    divisions = np.array(list(itertools.product(range(n_arms), repeat=n_parts)), dtype=np.intp).reshape(
        n_arms ** n_parts, n_parts)
    return divisions, np.stack([np.where(divisions == a, busy[a], 0).sum(axis=1) for a in range(n_arms)])
