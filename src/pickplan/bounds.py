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
    grid = task.grid
    pieces = [p for p in task.pieces if not p.delivered_at_start]
    if not pieces:
        return 0
    arms = [arm.name for arm in task.arms]
    picks = np.array([grid.flat(p.pick) for p in pieces])
    places = np.array([grid.flat(p.place) for p in pieces])
    # per arm and part: steps to finish it alone, and steps the arm is busy with it (inf: cannot carry it)
    finish = np.full((len(arms), len(pieces)), np.inf)
    busy = np.full((len(arms), len(pieces)), np.inf)
    every = np.arange(len(pieces))
    for a, arm in enumerate(task.arms):
        carried = np.array([arm.name in p.carriers for p in pieces])
        from_start = move_distances(grid, task.moves, arm, grid.flat(arm.start))[picks]
        carry = 2 * PHASE_STEPS + move_distances(grid, task.moves, arm, picks)[every, places]
        between = move_distances(grid, task.moves, arm, places)[:, picks]  # [q, n]: place of q to pick of n
        np.fill_diagonal(between, np.inf)
        approach = np.minimum(from_start, between.min(axis=0))
        finish[a, carried] = (from_start + carry)[carried]
        busy[a, carried] = (approach + carry)[carried]
    bound = finish.min(axis=0).max()
    if len(arms) ** len(pieces) <= MAX_DIVISIONS:
        divisions = np.array(list(itertools.product(range(len(arms)), repeat=len(pieces))))  # [division, part] -> arm
        loads = np.stack([np.where(divisions == a, busy[a], 0).sum(axis=1) for a in range(len(arms))])
        bound = max(bound, loads.max(axis=0).min())
    else:
        bound = max(bound, math.ceil(busy.min(axis=0).sum() / len(arms)))
    return int(bound)
