"""Independent plan checker: re-simulates plan.json against the scene, the database
and the step model. It never looks at the PDDL, the task compiler or the
planner, so an encoding bug cannot hide behind its own checker.

Frame 0 is the scene's moment, exactly: each arm at its start, holding the part in its hand,
with its pick or drop under way and the phases done; each part where the scene says it lies,
or in the hand the scene puts it in (pick_cell null, held_by that arm). A part being picked at
the start lies below the arm until the pick's phase 3; a drop under way holds its place.

A drop anywhere but at the part's place is a relay: the validator works out the relay cells and
each part's routes from the scene and the database itself (_Handovers), and the part then lies
at the relay cell until the next arm of its route picks it there. An arm with a park ends the
plan at it; a stopped arm picks and drops nothing and, without a park, never moves.

check(plan, scene, db) raises ValidationError with the first violation
(step, arm, rule); it returns None for a valid plan.
"""

from __future__ import annotations

import itertools
from functools import cached_property
from pathlib import Path

import numpy as np

from pickplan.database.model import Database
from pickplan.errors import ValidationError
from pickplan.files import MAX_PLAN_BYTES, load_model
from pickplan.plan.model import GRIPPER, Plan, plan_arm, relays_of
from pickplan.scene.scene import Scene

Q_TOLERANCE = 1e-6  # radians
MM_TOLERANCE = 1e-6


def load_plan(path: str | Path) -> Plan:
    return load_model(Path(path), Plan, "plan file", MAX_PLAN_BYTES)


def _is_move(mode: int, a, b) -> bool:
    """One step of navigation mode 1..4 between distinct cells a and b (the brief's definitions)."""
    di, dj, dk = (abs(x - y) for x, y in zip(a, b))
    if max(di, dj, dk) != 1:
        return False
    if mode == 1:
        return dk == 0 and di + dj == 1
    if mode == 2:
        return dk == 0
    if mode == 3:
        return dk == 0 or (di == 0 and dj == 0)
    return True


def check(plan: Plan, scene: Scene, db: Database, joints: bool = True) -> None:
    """Raise ValidationError at the first rule the plan breaks. joints=False checks the step model only
    (moves, reach, collisions, parts), for a plan made on another database of the same cell."""
    grid = db.grid
    names = [a.name for a in scene.arms]
    layers = scene.layers or (1 if scene.mode <= 2 else grid.shape[2])

    def fail(step, arm, rule, detail):
        raise ValidationError(step, arm, rule, detail)

    # --- header ---
    for name in names:
        if name not in db.arms:
            fail(0, name, "arms", f"arm '{name}' is not in the database (it has {', '.join(db.arms)})")
    if plan.mode != scene.mode:
        fail(0, None, "mode", f"plan is for mode {plan.mode}, scene says {scene.mode}")
    if [a.name for a in plan.arms] != names:
        fail(0, None, "arms", f"plan arms {[a.name for a in plan.arms]} differ from scene arms {names}")
    for a in plan.arms if joints else []:
        if tuple(a.joint_names) != db.arms[a.name].joint_names:
            fail(0, a.name, "joints", "joint_names differ from the database")
        expected = plan_arm(db.arms[a.name])  # the export programs and times the motion by these
        for field in ("robot", "controller", "limits"):
            if getattr(a, field) != getattr(expected, field):
                fail(0, a.name, "header", f"{field} differs from the database's")
    if plan.lower_bound is not None and plan.lower_bound > plan.makespan:
        fail(0, None, "lower-bound", f"lower_bound {plan.lower_bound} exceeds the makespan {plan.makespan}")
    if len(plan.frames) != plan.makespan + 1:
        fail(0, None, "frames", f"{len(plan.frames)} frames for makespan {plan.makespan} (need makespan + 1)")
    if plan.step_duration_s != scene.step_duration_s:
        fail(0, None, "duration", f"step_duration_s {plan.step_duration_s}, scene says {scene.step_duration_s}")
    if abs(plan.duration_s - plan.makespan * scene.step_duration_s) > 1e-6:
        fail(0, None, "duration", f"duration_s {plan.duration_s} != makespan x {scene.step_duration_s} s")

    # --- parts: recompute where each one starts and ends from the scene ---
    if [p.name for p in plan.parts] != [p.name for p in scene.parts]:
        fail(0, None, "pieces", "plan pieces differ from scene pieces")
    holders = scene.holders
    source, target = {}, {}  # source: the cell where the part lies at the start, None in a hand
    for spec, part in zip(scene.parts, plan.parts):
        pick = None if spec.pick_mm is None else grid.snap_xy(spec.pick_mm)
        place = grid.snap_xy(spec.place_mm)
        if place is None or (spec.pick_mm is not None and pick is None):
            fail(0, None, "pieces", f"{spec.name} is off the grid")
        holder = holders.get(spec.name)
        in_hand = (part.held_by, part.pick_cell is None, part.pick_mm is None)
        if in_hand != (holder, holder is not None, holder is not None):
            now = f"is in {holder}'s hand" if holder else f"lies at {list(spec.pick_mm)}"
            fail(
                0,
                None,
                "start",
                f"{spec.name} {now} at the start (scene); the plan has held_by {part.held_by}, "
                f"pick_cell {part.pick_cell and list(part.pick_cell)}",
            )
        source[spec.name] = None if pick is None else (*pick, 0)
        target[spec.name] = (*place, 0)
        plan_pick = None if part.pick_cell is None else tuple(part.pick_cell)
        if (plan_pick, tuple(part.place_cell)) != (source[spec.name], target[spec.name]):
            fail(0, None, "pieces", f"{spec.name}: cells differ from the scene's positions")
        cells = [c for c in (part.pick_cell, part.place_cell) if c is not None]
        at = [(*grid.cell_mm(cell)[:2], grid.table_z_mm) for cell in cells]
        if not np.allclose([mm for mm in (part.pick_mm, part.place_mm) if mm is not None], at):
            fail(0, None, "pieces", f"{spec.name}: pick_mm or place_mm differ from its cells' table points")
    lies = [c for c in source.values() if c is not None]
    for cells, what in ((lies, "pick"), (list(target.values()), "place")):
        if len(set(cells)) != len(cells):
            fail(0, None, "pieces", f"two parts share a {what} waypoint")
    parts = _Parts(scene, db, layers, source, target)

    prev = None
    for t, frame in enumerate(plan.frames):
        if frame.t != t:
            fail(t, None, "frames", f"frame {t} is labelled t={frame.t}")
        if sorted(frame.arms) != sorted(names):
            fail(t, None, "frames", f"frame arms {sorted(frame.arms)} differ from {sorted(names)}")
        for name in names:
            f = frame.arms[name]
            data = db.arms[name]
            cell = tuple(f.cell)
            if not all(0 <= c < n for c, n in zip(cell, grid.shape)) or cell[2] >= layers:
                fail(t, name, "grid", f"cell {list(cell)} outside the grid or the {layers} travel layer(s) used")
            if not data.reach[cell]:
                fail(t, name, "reach", f"waypoint {list(grid.cell_mm(cell))} unreachable for this arm")
            if np.max(np.abs(np.subtract(f.cell_mm, grid.cell_mm(cell)))) > MM_TOLERANCE:
                fail(t, name, "cell_mm", f"cell_mm {list(f.cell_mm)} is not the waypoint of cell {list(cell)}")
            at_table = f.action in ("pick", "drop") and f.phase in (1, 2)
            tcp = (*grid.cell_mm(cell)[:2], grid.table_z_mm) if at_table else grid.cell_mm(cell)
            if np.max(np.abs(np.subtract(f.tcp_mm, tcp))) > MM_TOLERANCE:
                fail(t, name, "tcp_mm", f"tcp_mm {list(f.tcp_mm)}, expected {list(tcp)}")
            q_expected = data.table_q[cell[:2]] if at_table and data.table_reach[cell[:2]] else data.q[cell]
            if joints and (len(f.q) != len(q_expected) or np.max(np.abs(np.subtract(f.q, q_expected))) > Q_TOLERANCE):
                fail(t, name, "q", "joint values differ from the database configuration of this waypoint")

        if t == 0:
            for spec in scene.arms:
                _check_start(spec, frame.arms[spec.name], scene, db, parts)
        else:
            if all(frame.arms[n].action == "stay" for n in names):
                fail(t, None, "idle-step", "no arm does anything in this step")
            for spec in scene.arms:
                _check_transition(t, spec, prev.arms[spec.name], frame.arms[spec.name], scene, db, parts)
            if scene.swaps == "forbid":
                for i, a in enumerate(names):
                    for b in names[i + 1 :]:
                        pa, pb = tuple(prev.arms[a].cell), tuple(prev.arms[b].cell)
                        na, nb = tuple(frame.arms[a].cell), tuple(frame.arms[b].cell)
                        if pa != na and na == pb and nb == pa:
                            fail(t, f"{a}/{b}", "swap", f"arms exchange waypoints {list(pa)} and {list(pb)}")

        # --- collisions at the end of the step (a pick/drop counts at its waypoint above) ---
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                ca, cb = tuple(frame.arms[a].cell), tuple(frame.arms[b].cell)
                if ca == cb:
                    fail(t, f"{a}/{b}", "collision", f"both arms at waypoint {list(ca)}")
                d = db.distance(a, b)[grid.flat(ca), grid.flat(cb)]
                if d <= 0 or d < scene.min_distance_mm:
                    fail(
                        t,
                        f"{a}/{b}",
                        "collision",
                        f"distance {d:g} mm < {scene.min_distance_mm:g} mm at {list(ca)} / {list(cb)}",
                    )
        prev = frame

    last = plan.frames[-1]
    for spec in scene.arms:
        f = last.arms[spec.name]
        if f.holding is not None or (f.action in ("pick", "drop") and f.phase != 3):
            fail(plan.makespan, spec.name, "goal", "arm is not empty and idle at the end")
        if spec.park_mm is not None and tuple(f.cell) != grid.snap_xyz(spec.park_mm):
            fail(plan.makespan, spec.name, "park", f"ends at {list(f.cell_mm)}, not at its park {list(spec.park_mm)}")
    missing = sorted(set(source) - parts.delivered)
    if missing:
        fail(plan.makespan, None, "goal", f"not delivered: {', '.join(missing)}")
    if plan.relays != relays_of(plan.frames, target):  # (the list says what the frames do)
        fail(0, None, "relays", "the relays listed differ from the hand-overs the frames show")


def _check_start(spec, f, scene, db, parts):
    """Frame 0 of one arm against the scene: its start, the part in its hand, its pick or drop under way."""

    def fail(detail):
        raise ValidationError(0, spec.name, "start", detail)

    grid = db.grid
    cell, job = tuple(f.cell), spec.underway
    if cell != grid.snap_xyz(spec.start_mm):
        fail(f"starts at {list(f.cell_mm)}, scene says {list(spec.start_mm)}")
    if job is None:
        expected = ("start", 0, None, "closed" if spec.in_hand else "open", spec.in_hand)
    else:
        expected = (job.action, job.phase, job.piece, GRIPPER[(job.action, job.phase)], spec.in_hand)
    found = (f.action, f.phase, f.part, f.gripper, f.holding)
    if found != expected:
        fields = "action, phase, piece, gripper, holding"
        fail(f"frame 0 is ({fields}) = {found}, the scene's start is {expected}")
    if job is not None:
        at = (parts.source if job.action == "pick" else parts.target)[job.piece]
        if cell != at:
            where = "does not lie there" if job.action == "pick" else f"goes to {at and list(grid.cell_mm(at)[:2])}"
            fail(f"{job.action} of {job.piece} under way at {list(grid.cell_mm(cell)[:2])}, but {job.piece} {where}")
        if job.action == "drop" and cell in parts.lying.values():
            fail(f"drop of {job.piece} under way where another part lies")
        if scene.strict_table_reach and not db.arms[spec.name].table_reach[cell[:2]]:
            fail(f"{job.action} under way at a table point the arm does not reach (strict_table_reach)")


def _check_transition(t, spec, before, after, scene, db, parts):
    name = spec.name

    def fail(rule, detail):
        raise ValidationError(t, name, rule, detail)

    grid = db.grid
    c0, c1 = tuple(before.cell), tuple(after.cell)
    if spec.stopped and after.action in ("pick", "drop"):
        fail("stopped", f"{name} is out of service: it picks and drops nothing")
    if spec.stopped and spec.park_mm is None and c1 != c0:
        fail("stopped", f"{name} is out of service and has no park: it stays at {list(grid.cell_mm(c0))}")
    busy_before = before.action in ("pick", "drop") and before.phase in (1, 2)
    if busy_before and (after.action != before.action or after.phase != before.phase + 1 or after.part != before.part):
        fail("phase-order", f"{before.action} phase {before.phase} must be followed by phase {before.phase + 1}")
    if after.action == "move":
        if c0 == c1 or not _is_move(scene.mode, c0, c1):
            fail("move", f"{list(c0)} -> {list(c1)} is not a mode-{scene.mode} move")
    elif c0 != c1:
        fail("move", f"{after.action} must stay at {list(c0)}, went to {list(c1)}")
    if after.action in ("move", "stay"):
        if after.phase != 0 or after.part is not None:
            fail("phase-order", f"{after.action} has phase {after.phase} / part {after.part}")
        if (after.gripper, after.holding) != (before.gripper, before.holding):
            fail("gripper", "gripper or holding changed without a pick or drop")
        return

    part = after.part
    lying, target = parts.lying, parts.target
    if part not in target:
        fail(after.action, f"unknown part {part!r}")
    if after.phase > 1 and (before.action, before.phase, before.part) != (after.action, after.phase - 1, part):
        fail("phase-order", f"{after.action} phase {after.phase} of {part} without phase {after.phase - 1} before it")
    if after.phase == 1:
        if after.action == "pick":
            if before.holding is not None:
                fail("pick", f"already holding {before.holding}")
            if lying.get(part) != c1:
                fail("pick", f"{part} does not lie below {list(grid.cell_mm(c1))}")
            carried = parts.carried[part]
            if c1 != parts.source[part]:  # at a relay cell: by the next arm of one of its routes only
                if name in carried:
                    fail("relay", f"{name} has carried {part} already (an arm carries a part once)")
                takers = parts.handovers.takers(part, carried, c1)
                if name not in takers:
                    fail("relay", f"{part} waits at {list(c1)} for {' or '.join(takers) or 'no arm'}, not for {name}")
        else:
            if before.holding != part:
                fail("drop", f"drops {part} but holds {before.holding}")
            if target[part] != c1 and not parts.handovers.takers(part, parts.carried[part], c1):
                routes = ", ".join(" > ".join(route) for route in parts.handovers.routes[part]) or "none"
                fail(
                    "relay",
                    f"{list(c1)} is neither {part}'s place {list(target[part])} nor a relay cell where {name} may "
                    f"leave it for the next arm of one of its routes ({routes}; relays: {scene.relays})",
                )
            if parts.taken(c1):
                fail("drop", f"another part lies at {list(c1)}")
        if scene.strict_table_reach and not db.arms[name].table_reach[c1[:2]]:
            fail(after.action, "table point below is unreachable (strict_table_reach)")
    reach_here = db.arms[name].reach[c1] and c1[2] == 0
    if not reach_here:
        fail(after.action, "pick/drop only from a reachable bottom-layer waypoint")

    expected_gripper = GRIPPER[(after.action, after.phase)]
    if after.gripper != expected_gripper:
        fail("gripper", f"gripper {after.gripper} in {after.action} phase {after.phase}, expected {expected_gripper}")
    if after.action == "pick":
        if after.phase == 3:  # the part leaves the table with the rising gripper
            del lying[part]
            parts.carried[part] += (name,)
        expected_holding = part if after.phase == 3 else None
    else:
        if after.phase == 3 and c1 == target[part]:
            parts.delivered.add(part)
        elif after.phase == 3:  # left at a relay cell for the next arm
            lying[part] = c1
        expected_holding = None if after.phase == 3 else part
    if after.holding != expected_holding:
        fail("holding", f"holding {after.holding} in {after.action} phase {after.phase}, expected {expected_holding}")


class _Parts:
    """Where the parts are as the plan goes on: lying (part -> the cell where it waits for a pick:
    where it lies at the start, or a relay cell), delivered, and carried (the arms that have carried
    it, in turn)."""

    def __init__(self, scene: Scene, db: Database, layers: int, source: dict, target: dict):
        self.scene, self.db, self.layers, self.source, self.target = scene, db, layers, source, target
        self.lying = {p: c for p, c in source.items() if c not in (None, target[p])}
        self.delivered = {p for p in source if source[p] == target[p]}
        holders = scene.holders
        self.carried = {p: (holders[p],) if p in holders else () for p in source}

    def taken(self, cell) -> bool:
        """A part lies at the cell (a drop there must wait)."""
        return cell in self.lying.values() or any(self.target[q] == cell for q in self.delivered)

    @cached_property
    def handovers(self) -> _Handovers:
        return _Handovers(self.scene, self.db, self.layers, self.source, self.target)


class _Handovers:
    """The relays the scene allows, from the scene and the database alone. An arm grips a table
    cell where it reaches the bottom waypoint above it (and its table point, under
    strict_table_reach), joined to its start by the mode's moves within the travel layers; a
    stopped arm grips none. The relay cells are the table cells at least two arms grip (those of
    scene.relay_cells, if it lists them), none of scene.no_relay_cells, never a cell where a part
    lies at the start or must end. A part's routes are the chains of arms that may carry it in
    turn, each arm once: the first grips it where it lies (or has it), the last grips its place,
    and each leaves it for the next at a relay cell both grip; scene.relays: needed (chains of two
    or more arms only where no arm carries it alone), any, none."""

    def __init__(self, scene: Scene, db: Database, layers: int, source: dict, target: dict):
        grid = db.grid
        self.grips = {}
        for spec in scene.arms:
            data = db.arms[spec.name]
            usable = data.reach.copy()
            usable[:, :, layers:] = False
            joined = _connected(scene.mode, usable, grid.snap_xyz(spec.start_mm))[:, :, 0]
            grip = data.reach[:, :, 0] & (data.table_reach | (not scene.strict_table_reach)) & (not spec.stopped)
            self.grips[spec.name] = grip & joined
        self.relay = np.sum(list(self.grips.values()), axis=0) >= 2
        if scene.relay_cells is not None:
            self.relay &= _table_cells(grid, scene.relay_cells)
        lies_or_ends = [cell[:2] for cell in (*source.values(), *target.values()) if cell is not None]
        self.relay &= ~_table_cells(grid, scene.no_relay_cells, lies_or_ends)
        names = list(self.grips)
        gives_to = {a: [b for b in names if b != a and self.between(a, b).any()] for a in names}
        picking = {a.underway.piece: a.name for a in scene.arms if a.underway and a.underway.action == "pick"}
        has = scene.holders | picking  # a part in a hand or being picked: that arm's first
        self.routes = {}
        for p in source:
            first = [has[p]] if p in has else [a for a in names if self.grips[a][source[p][:2]]]
            last = {a for a in names if self.grips[a][target[p][:2]]}
            self.routes[p] = _routes(first, last, gives_to, scene.relays)

    def between(self, giver: str, taker: str) -> np.ndarray:
        """bool [nx, ny]: the relay cells where the giver may leave a part for the taker."""
        return self.relay & self.grips[giver] & self.grips[taker]

    def takers(self, part: str, carried: tuple, cell) -> list[str]:
        """The arms that may pick the part at `cell` after the arms `carried` carried it in turn:
        the next arm of each of its routes that begins so, where the cell is a relay cell between them."""
        n = len(carried)
        routes = [r for r in self.routes[part] if len(r) > n and r[:n] == carried]
        return sorted({r[n] for r in routes if self.between(carried[-1], r[n])[cell[:2]]})


def _routes(first: list, last: set, gives_to: dict, policy: str) -> list[tuple[str, ...]]:
    """The chains of arms from one of `first` to one of `last`, each arm once, each handing over to
    an arm it gives to (arm -> the arms it may leave a part for), as the policy allows."""
    alone = [(a,) for a in first if a in last]
    if policy == "none" or (policy == "needed" and alone):
        return alone
    routes, chains = list(alone), [(a,) for a in first]
    while chains:
        chain = chains.pop()
        for b in gives_to[chain[-1]]:
            if b not in chain:
                chains.append((*chain, b))
                if b in last:
                    routes.append((*chain, b))
    return routes


def _table_cells(grid, points_mm, cells=()) -> np.ndarray:
    """bool [nx, ny]: the table cells of these points (X, Y, mm; those off the grid left out) and cells (i, j)."""
    out = np.zeros(grid.shape[:2], bool)
    for ij in [grid.snap_xy(xy) for xy in points_mm] + list(cells):
        if ij is not None:
            out[tuple(ij)] = True
    return out


def _connected(mode: int, usable: np.ndarray, start) -> np.ndarray:
    """bool [nx, ny, nz]: the usable waypoints the mode's moves join to the start (through usable ones)."""
    steps = [d for d in itertools.product((-1, 0, 1), repeat=3) if _is_move(mode, (0, 0, 0), d)]
    reached = np.zeros_like(usable)
    if start is None or not usable[start]:
        return reached
    reached[start] = True
    while True:
        grown = reached.copy()
        for d in steps:  # the waypoints one move d from a reached one
            to = tuple(slice(max(x, 0), n + min(x, 0)) for x, n in zip(d, usable.shape))
            frm = tuple(slice(max(-x, 0), n + min(-x, 0)) for x, n in zip(d, usable.shape))
            grown[to] |= reached[frm]
        grown &= usable
        if (grown == reached).all():
            return reached
        reached = grown
