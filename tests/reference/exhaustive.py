"""An exhaustive breadth-first search over joint states, written from the step model
(README.md, "The step model"; pickplan.task.step_model) and nothing else of pickplan: it reads the scene and
the raw database, never the task compiler, the PDDL or the planner. Only for
small synthetic grids.

It searches from the scene's moment: arms where they start, a part in an arm's hand carried
by that arm (arms[].holding), a pick or drop under way (arms[].underway) continued with its
next phases, a part being picked lying below the arm until its pick's phase 3, a part at its
place delivered."""

from __future__ import annotations

import itertools
from collections import deque

import numpy as np

LYING, PICKING, CARRIED, DROPPING, DELIVERED = range(5)


def neighbours(mode: int, cell, shape, layers):
    out = []
    for d in itertools.product((-1, 0, 1), repeat=3):
        if d == (0, 0, 0):
            continue
        planar = d[2] == 0
        ok = {1: planar and abs(d[0]) + abs(d[1]) == 1, 2: planar, 3: planar or d[:2] == (0, 0), 4: True}[mode]
        c = tuple(a + b for a, b in zip(cell, d))
        if ok and all(0 <= v < n for v, n in zip(c, shape)) and c[2] < layers:
            out.append(c)
    return out


def snap(values, axis):
    n = int(np.argmin(np.abs(axis - values)))
    return n


def optimal_makespan(scene, db, max_states=3_000_000):
    """Least number of steps, or None when no plan exists."""
    grid = db.grid
    shape = grid.shape
    layers = scene.layers or (1 if scene.mode <= 2 else shape[2])
    arms = [a.name for a in scene.arms]
    reach = {a: db.arms[a].reach for a in arms}
    grip = {a: db.arms[a].reach[:, :, 0] & (db.arms[a].table_reach | (not scene.strict_table_reach)) for a in arms}

    def cell(xy):
        return None if xy is None else (snap(xy[0], grid.xs_mm), snap(xy[1], grid.ys_mm), 0)

    source = [cell(p.pick_mm) for p in scene.parts]  # None: in an arm's hand at the start
    target = [cell(p.place_mm) for p in scene.parts]

    def free(a, ca, b, cb):
        d = db.distance(a, b)[grid.flat(ca), grid.flat(cb)]
        return ca != cb and d > 0 and d >= scene.min_distance_mm

    def lies_at(cell, status):
        """A part lies on the table below the cell: not yet picked, or at its place already."""
        return any(
            (source[q] == cell and s in (LYING, PICKING)) or (target[q] == cell and s == DELIVERED)
            for q, s in enumerate(status)
        )

    def options(n, pos, busy, hold, status):
        """(new cell, new busy, kind) for arm n."""
        a = arms[n]
        if busy[n] is not None:
            kind, phase, p = busy[n]
            return [(pos[n], (kind, phase + 1, p), kind)]
        opts = [(pos[n], None, "stay")]
        opts += [(c, None, "move") for c in neighbours(scene.mode, pos[n], shape, layers) if reach[a][c]]
        here = pos[n]
        if here[2] == 0 and grip[a][here[:2]]:
            if hold[n] is None:
                opts += [
                    (here, ("pick", 1, p), "pick") for p, s in enumerate(status) if s == LYING and source[p] == here
                ]
            else:
                p = hold[n]
                if target[p] == here and not lies_at(here, status):
                    opts.append((here, ("drop", 1, p), "drop"))
        return opts

    start_pos = tuple(grid.snap_xyz(a.start_mm) for a in scene.arms)
    index = {p.name: n for n, p in enumerate(scene.parts)}
    start_hold = tuple(None if a.in_hand is None else index[a.in_hand] for a in scene.arms)
    start_busy = tuple(
        a.underway and (a.underway.action, a.underway.phase, index[a.underway.piece]) for a in scene.arms
    )
    status = [DELIVERED if s == t else LYING if s is not None else CARRIED for s, t in zip(source, target)]
    for b in start_busy:
        if b is not None:
            status[b[2]] = PICKING if b[0] == "pick" else DROPPING
    start_status = tuple(status)

    def job_fits(n):
        """An arm's pick or drop under way is over its part's cell, at a table point it may use, and a drop's
        place is free."""
        if start_busy[n] is None:
            return True
        kind, _, p = start_busy[n]
        here = start_pos[n]
        at = source[p] if kind == "pick" else target[p]
        return here == at and grip[arms[n]][here[:2]] and not (kind == "drop" and lies_at(here, start_status))

    if (
        not all(reach[a][c] for a, c in zip(arms, start_pos))
        or not all(
            free(arms[i], start_pos[i], arms[j], start_pos[j]) for i, j in itertools.combinations(range(len(arms)), 2)
        )
        or not all(job_fits(n) for n in range(len(arms)))
    ):
        return None  # no valid first state
    start = (start_pos, start_busy, start_hold, start_status)
    seen = {start: 0}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        pos, busy, hold, status = state
        depth = seen[state]
        if all(s == DELIVERED for s in status) and all(h is None for h in hold) and all(b is None for b in busy):
            return depth
        for combo in itertools.product(*(options(n, pos, busy, hold, status) for n in range(len(arms)))):
            new_pos = tuple(c for c, _, _ in combo)
            if all(kind == "stay" for _, _, kind in combo):
                continue
            if not all(
                free(arms[i], new_pos[i], arms[j], new_pos[j]) for i, j in itertools.combinations(range(len(arms)), 2)
            ):
                continue
            if scene.swaps == "forbid" and any(
                new_pos[i] == pos[j] and new_pos[j] == pos[i] and pos[i] != pos[j]
                for i, j in itertools.combinations(range(len(arms)), 2)
            ):
                continue
            new_busy, new_hold, new_status = [], list(hold), list(status)
            claimed = set()
            ok = True
            for n, (_, b, _) in enumerate(combo):
                if b is not None:
                    kind, phase, p = b
                    if kind == "pick" and phase == 1:
                        if p in claimed:
                            ok = False
                        claimed.add(p)
                        new_status[p] = PICKING
                    elif kind == "pick" and phase == 3:
                        new_status[p], new_hold[n] = CARRIED, p
                    elif kind == "drop" and phase == 1:
                        new_status[p] = DROPPING
                    elif kind == "drop" and phase == 3:
                        new_status[p], new_hold[n] = DELIVERED, None
                    b = None if phase == 3 else b
                new_busy.append(b)
            if not ok:
                continue
            nxt = (new_pos, tuple(new_busy), tuple(new_hold), tuple(new_status))
            if nxt not in seen:
                seen[nxt] = depth + 1
                if len(seen) > max_states:
                    raise RuntimeError("reference search too large for a test")
                queue.append(nxt)
    return None
