"""An exhaustive breadth-first search over joint states, written from the step model
(README.md, "The step model"; pickplan.task.step_model) and nothing else of pickplan: it reads the scene and
the raw database, never the task compiler, the PDDL or the planner. Only for
small synthetic grids.

It searches from the scene's moment: arms where they start, a part in an arm's hand carried
by that arm (arms[].holding), a pick or drop under way (arms[].underway) continued with its
next phases, a part being picked lying below the arm until its pick's phase 3, a part at its
place delivered.

Parts may be handed over as the scene's relays allow (handovers): an arm leaves the part it holds
at a relay cell for the next arm of one of the part's routes, and that arm alone picks it there.
An arm with a park (arms[].park_mm) ends there; a stopped arm (arms[].stopped) never picks or
drops, and without a park never moves."""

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


def handovers(scene, grid, layers, may_be, grips, source, target, holder):
    """(between, routes): between[(giver, taker)] the relay cells where the giver may leave a part for
    the taker; routes[part] the chains of arms (indices) that may carry it in turn.

    An arm grips a bottom cell it may be at (may_be: arm -> whether it may be at a waypoint),
    reaches from its start by the mode's moves, and may pick or drop at (grips). A relay cell is
    one at least two arms grip (among scene.relay_cells if the scene lists them), not in
    scene.no_relay_cells, and no part lies there at the start or must end there. A route starts
    with an arm that grips the part where it lies (or the arm that has it), ends with one that
    grips its place, and each arm hands it to the next at a relay cell both grip; no arm twice.
    relays: none: one arm only; needed: more only if no arm carries it alone; any."""
    arms = range(len(scene.arms))
    gripped = []
    for n in arms:
        start = grid.snap_xyz(scene.arms[n].start_mm)
        seen, todo = {start}, [start]
        while todo:
            for c in neighbours(scene.mode, todo.pop(), grid.shape, layers):
                if c not in seen and may_be(n, c):
                    seen.add(c)
                    todo.append(c)
        gripped.append({c for c in seen if c[2] == 0 and grips(n, c)})

    def cells(points):
        return {(snap(x, grid.xs_mm), snap(y, grid.ys_mm), 0) for x, y in points}

    relay = {c for c in set().union(*gripped) if sum(c in g for g in gripped) >= 2}
    if scene.relay_cells is not None:
        relay &= cells(scene.relay_cells)
    relay -= cells(scene.no_relay_cells) | {c for c in source if c is not None} | set(target)
    between = {(a, b): relay & gripped[a] & gripped[b] for a in arms for b in arms if a != b}

    routes = []
    for p, (s, t) in enumerate(zip(source, target)):
        first = [holder[p]] if p in holder else [n for n in arms if s in gripped[n]]
        chains = [(n,) for n in first]
        for chain in chains:  # (the list grows as it is read: longer chains after shorter)
            chains += [(*chain, b) for b in arms if b not in chain and between.get((chain[-1], b))]
        ends = [c for c in chains if t in gripped[c[-1]]]
        alone = [c for c in ends if len(c) == 1]
        if scene.relays == "none" or (scene.relays == "needed" and alone):
            ends = alone
        routes.append(ends)
    return between, routes


def optimal_makespan(scene, db, max_states=3_000_000):
    """Least number of steps, or None when no plan exists."""
    grid = db.grid
    shape = grid.shape
    layers = scene.layers or (1 if scene.mode <= 2 else shape[2])
    arms = [a.name for a in scene.arms]
    reach = {a: db.arms[a].reach for a in arms}
    grip = {a: db.arms[a].reach[:, :, 0] & (db.arms[a].table_reach | (not scene.strict_table_reach)) for a in arms}
    start_pos = tuple(grid.snap_xyz(a.start_mm) for a in scene.arms)
    park = tuple(None if a.park_mm is None else grid.snap_xyz(a.park_mm) for a in scene.arms)
    stopped = tuple(a.stopped for a in scene.arms)

    def may_be(n, c):
        """A stopped arm without a park stays where it starts."""
        return reach[arms[n]][c] and (not stopped[n] or park[n] is not None or c == start_pos[n])

    def grips(n, c):
        return not stopped[n] and c[2] == 0 and grip[arms[n]][c[:2]]

    def cell(xy):
        return None if xy is None else (snap(xy[0], grid.xs_mm), snap(xy[1], grid.ys_mm), 0)

    source = [cell(p.pick_mm) for p in scene.parts]  # None: in an arm's hand at the start
    target = [cell(p.place_mm) for p in scene.parts]
    index = {p.name: n for n, p in enumerate(scene.parts)}
    start_hold = tuple(None if a.in_hand is None else index[a.in_hand] for a in scene.arms)
    start_busy = tuple(
        a.underway and (a.underway.action, a.underway.phase, index[a.underway.piece]) for a in scene.arms
    )
    holder = {p: n for n, p in enumerate(start_hold) if p is not None}
    holder |= {b[2]: n for n, b in enumerate(start_busy) if b is not None}  # a part being picked: that arm's
    between, routes = handovers(scene, grid, layers, may_be, grips, source, target, holder)

    def free(a, ca, b, cb):
        d = db.distance(a, b)[grid.flat(ca), grid.flat(cb)]
        return ca != cb and d > 0 and d >= scene.min_distance_mm

    def lies_at(cell, parts):
        """A part lies on the table below the cell: where it waits for a pick, or at its place already."""
        return any(at == cell for _, at, _ in parts)

    def next_arms(p, carried, here):
        """The arms that may take part p at `here` from the last of the arms that carried it."""
        k = len(carried)
        return {r[k] for r in routes[p] if r[:k] == carried and len(r) > k and here in between[(r[k - 1], r[k])]}

    def options(n, pos, busy, hold, parts):
        """(new cell, new busy, kind) for arm n."""
        if busy[n] is not None:
            kind, phase, p = busy[n]
            return [(pos[n], (kind, phase + 1, p), kind)]
        here = pos[n]
        opts = [(here, None, "stay")]
        opts += [(c, None, "move") for c in neighbours(scene.mode, here, shape, layers) if may_be(n, c)]
        if not grips(n, here):
            return opts
        if hold[n] is None:
            for p, (stage, at, carried) in enumerate(parts):
                if stage == LYING and at == here and (here == source[p] or n in next_arms(p, carried, here)):
                    opts.append((here, ("pick", 1, p), "pick"))
        else:
            p = hold[n]
            carried = parts[p][2]
            if (here == target[p] or next_arms(p, carried, here)) and not lies_at(here, parts):
                opts.append((here, ("drop", 1, p), "drop"))
        return opts

    parts = []
    for p, (s, t) in enumerate(zip(source, target)):
        held = () if p not in holder or start_hold[holder[p]] != p else (holder[p],)
        parts.append([DELIVERED if s == t else LYING if s is not None else CARRIED, s, held])
    for b in start_busy:
        if b is not None:
            parts[b[2]][0] = PICKING if b[0] == "pick" else DROPPING
    start_parts = tuple((stage, at if stage in (LYING, PICKING, DELIVERED) else None, c) for stage, at, c in parts)

    def job_fits(n):
        """An arm's pick or drop under way is over its part's cell, at a table point it may use, and a drop's
        place is free."""
        if start_busy[n] is None:
            return True
        kind, _, p = start_busy[n]
        here = start_pos[n]
        at = source[p] if kind == "pick" else target[p]
        return here == at and grip[arms[n]][here[:2]] and not (kind == "drop" and lies_at(here, start_parts))

    if (
        not all(reach[a][c] for a, c in zip(arms, start_pos))
        or not all(
            free(arms[i], start_pos[i], arms[j], start_pos[j]) for i, j in itertools.combinations(range(len(arms)), 2)
        )
        or not all(job_fits(n) for n in range(len(arms)))
    ):
        return None  # no valid first state
    start = (start_pos, start_busy, start_hold, start_parts)
    seen = {start: 0}
    queue = deque([start])
    while queue:
        state = queue.popleft()
        pos, busy, hold, parts = state
        depth = seen[state]
        if (
            all(stage == DELIVERED for stage, _, _ in parts)
            and all(h is None for h in hold)
            and all(b is None for b in busy)
            and all(c is None or p == c for p, c in zip(pos, park))
        ):
            return depth
        for combo in itertools.product(*(options(n, pos, busy, hold, parts) for n in range(len(arms)))):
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
            new_busy, new_hold, new_parts = [], list(hold), list(parts)
            claimed = set()
            ok = True
            for n, (here, b, _) in enumerate(combo):
                if b is not None:
                    kind, phase, p = b
                    stage, at, carried = new_parts[p]
                    if kind == "pick" and phase == 1:
                        if p in claimed:
                            ok = False
                        claimed.add(p)
                        new_parts[p] = (PICKING, at, carried)
                    elif kind == "pick" and phase == 3:
                        new_parts[p], new_hold[n] = (CARRIED, None, (*carried, n)), p
                    elif kind == "drop" and phase == 1:
                        new_parts[p] = (DROPPING, None, carried)
                    elif kind == "drop" and phase == 3:  # at its place, or left at a relay cell
                        new_parts[p] = (DELIVERED if here == target[p] else LYING, here, carried)
                        new_hold[n] = None
                    b = None if phase == 3 else b
                new_busy.append(b)
            if not ok:
                continue
            nxt = (new_pos, tuple(new_busy), tuple(new_hold), tuple(new_parts))
            if nxt not in seen:
                seen[nxt] = depth + 1
                if len(seen) > max_states:
                    raise RuntimeError("reference search too large for a test")
                queue.append(nxt)
    return None
