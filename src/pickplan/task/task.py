"""The planning task: a scene resolved against its database.

This is the planner-independent model every encoding renders: which cells each
arm may occupy, which moves the navigation mode allows, which waypoint pairs
are collision-free, where each part starts and ends. Everything that makes a
task unsolvable on its face (a part no single arm can carry, an arm starting in
collision) is rejected here, naming the field, before any planner runs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache

import numpy as np

from pickplan.database.model import Database, Grid
from pickplan.errors import InputError
from pickplan.scene.scene import Scene
from pickplan.task.step_model import MOVES_BY_MODE, PHASE_STEPS

CellIndex = tuple[int, int, int]  # (i, j, k) of a waypoint: i along X, j along Y, k the layer


@dataclass(frozen=True)
class Underway:
    """A pick or drop an arm is in the middle of at the start: `phase` of its PHASE_STEPS done."""

    kind: str  # "pick" (the part lies below the arm) or "drop" (the arm holds it)
    phase: int  # 1 or 2
    part: str


@dataclass(frozen=True)
class TaskArm:
    name: str
    start: CellIndex
    usable: np.ndarray  # bool [n_cells] flat: reachable and inside the travel layers used
    grip: np.ndarray  # bool [n_cells] flat: may pick/drop at the table below (bottom layer only)
    holding: str | None = None  # the part in its hand at the start (also while it drops it)
    underway: Underway | None = None  # the pick or drop it finishes first
    park: CellIndex | None = None  # where it ends the plan (None: anywhere)
    stopped: bool = False  # out of service: it carries no part (and without a park, never moves)

    @property
    def underway_drop(self) -> bool:
        """In the middle of a drop at the start (of the part it holds)."""
        return self.underway is not None and self.underway.kind == "drop"


@dataclass(frozen=True)
class TaskPart:
    name: str
    pick: CellIndex | None  # bottom-layer waypoint above the part where it lies; None: in an arm's hand
    place: CellIndex
    carriers: tuple[str, ...]  # arms that can deliver it alone: pick it where it lies (or hold it) and drop it
    held_by: str | None = None  # the arm whose hand it is in at the start
    # the arms that may carry it in turn: (a,) alone, (a, b) a hands it over to b through a relay cell, ...
    routes: tuple[tuple[str, ...], ...] = ()

    @property
    def relayed(self) -> bool:
        """Whether some route hands it over between arms."""
        return any(len(route) > 1 for route in self.routes)

    @property
    def delivered_at_start(self) -> bool:
        return self.pick == self.place

    # as a leg (Leg): the whole route of one arm, from where it lies to its place, nothing after it
    pick_relays = place_relays = ()
    tail = 0
    handed = False


@dataclass(frozen=True)
class Leg:
    """One arm's share of a part's route of several arms: from where the part lies (or the arm's
    hand), or from the relay cell where the arm before it leaves it, to its place, or to a relay
    cell for the arm after it. It reads like the part (name, pick, place) where those are fixed;
    pick_relays / place_relays are the flat relay cells where it may be picked / dropped instead."""

    name: str  # the part's
    pick: CellIndex | None  # None: in the arm's hand at the start, or at a relay cell (pick_relays)
    place: CellIndex | None  # None: at a relay cell (place_relays)
    carriers: tuple[str, ...]  # the arm
    pick_relays: tuple[int, ...] = ()
    place_relays: tuple[int, ...] = ()
    held_by: str | None = None
    tail: float = 0  # the least steps the route takes after this leg's drop (the next arms' picks, carries, drops)
    handed: bool = False  # picked at `pick`, the relay cell where the arm before it leaves it: not before then
    delivered_at_start = False


def route_legs(task: Task, part: TaskPart, route: tuple[str, ...]) -> list[TaskPart | Leg]:
    """The legs of a part's route, one per arm in turn (the part itself for a route of one arm)."""
    if len(route) == 1:
        return [part]
    index = {a.name: n for n, a in enumerate(task.arms)}
    legs = []
    for n, arm in enumerate(route):
        into = tuple(task.relays_between(index[route[n - 1]], index[arm]).tolist()) if n else ()
        out = tuple(task.relays_between(index[arm], index[route[n + 1]]).tolist()) if n < len(route) - 1 else ()
        pick = part.pick if n == 0 else None
        place = part.place if n == len(route) - 1 else None
        held = part.held_by if n == 0 else None
        legs.append(Leg(part.name, pick, place, (arm,), into, out, held))
    # what each hand-over leaves to the arms after it: one step for the giver to leave the cell, then
    # each next arm's pick, carry and drop, the carries at least the moves between the nearest cells
    tail = 0.0
    for n in range(len(route) - 1, 0, -1):
        leg = legs[n]
        ends = [task.grid.flat(leg.place)] if leg.place is not None else list(leg.place_relays)
        moves = task.arm_distances(index[route[n]])[np.ix_(list(leg.pick_relays), ends)].min()
        tail += 1 + 2 * PHASE_STEPS + moves
        legs[n - 1] = replace(legs[n - 1], tail=tail)
    return legs


@dataclass(frozen=True)
class Task:
    scene: Scene
    database: Database
    layers: int
    arms: tuple[TaskArm, ...]
    parts: tuple[TaskPart, ...]
    moves: np.ndarray  # int [n_moves, 2]: directed (from, to) flat cells the mode allows
    # (index a, index b) for a < b -> bool [n_cells, n_cells], arm a on rows:
    clear: dict[tuple[int, int], np.ndarray]  # collision-free, and no swap through it possible
    clear_unless_swap: dict[tuple[int, int], np.ndarray]  # collision-free, but a swap could end here
    warnings: tuple[str, ...] = field(default=())
    relay_cells: np.ndarray = field(default=None)  # bool [n_cells]: where a part may wait between two arms

    @property
    def relays(self) -> bool:
        """Whether any part may be handed over between arms."""
        return any(p.relayed for p in self.parts)

    def relays_between(self, giver: int, taker: int) -> np.ndarray:
        """The flat relay cells where arm `giver` may leave a part for arm `taker`."""
        both = self.relay_cells & self.arms[giver].grip & self.arms[taker].grip
        return np.flatnonzero(both & self._connected[giver] & self._connected[taker])

    def arm_distances(self, arm: int) -> np.ndarray:
        """float [from, to] over flat cells: the moves between them in the arm's reachable grid
        (inf: none), made once per arm."""
        if arm not in self._distances:
            everywhere = np.arange(self.grid.n_cells)
            self._distances[arm] = move_distances(self.grid, self.moves, self.arms[arm], everywhere)
        return self._distances[arm]

    @cached_property
    def _distances(self) -> dict[int, np.ndarray]:
        return {}

    @cached_property
    def _connected(self) -> list[np.ndarray]:
        """bool [n_cells] per arm: the cells its moves join to its start."""
        return [move_distances(self.grid, self.moves, arm, self.grid.flat(arm.start)) < np.inf for arm in self.arms]

    @property
    def grid(self) -> Grid:
        return self.database.grid

    @property
    def mode(self) -> int:
        return self.scene.mode

    @property
    def pending(self) -> tuple[TaskPart, ...]:
        """The parts still to deliver (those not already at their place)."""
        return tuple(p for p in self.parts if not p.delivered_at_start)

    def arm_pairs(self):
        return itertools.combinations(range(len(self.arms)), 2)

    def free(self, a: int, b: int) -> np.ndarray:
        """bool [n_cells, n_cells]: arm a at row, arm b at column do not collide."""
        if a > b:
            return self.free(b, a).T
        return self.clear[(a, b)] | self.clear_unless_swap[(a, b)]

    def swap_guards(self) -> list[tuple[int, int, np.ndarray]]:
        """Two arms: the first arm's moves (from, to) that could be half of a swap, each with where the second
        arm may go when it stands at `to` (it must leave, but not toward `from`): the joint encoding's guard."""
        first, second = self.arms
        free = self.free(0, 1)
        second_moves = arm_moves(self.moves, second)
        guards = []
        for to, frm in zip(*np.nonzero(self.clear_unless_swap[(0, 1)])):
            away = second_moves[second_moves[:, 0] == to, 1]
            away = away[(away != frm) & free[to, away]]
            guards.append((int(frm), int(to), away))
        return guards

    def initially_vacant_targets(self) -> list[CellIndex]:
        """Target waypoints where nothing lies at the start (a drop needs its target vacant;
        a target where another part lies becomes vacant when that part's pick ends; a drop
        under way has its target taken)."""
        taken = {p.pick for p in self.pending} | {self.part(a.holding).place for a in self.arms if a.underway_drop}
        return sorted({p.place for p in self.pending if p.place not in taken})

    def part(self, name: str) -> TaskPart:
        return next(p for p in self.parts if p.name == name)

    def used_cells(self) -> np.ndarray:
        """Flat cells at least one arm may occupy, ascending."""
        return np.flatnonzero(np.any([a.usable for a in self.arms], axis=0))


def build_task(scene: Scene, db: Database) -> Task:
    grid = db.grid
    layers = scene.layers or (1 if scene.mode <= 2 else grid.shape[2])
    if layers > grid.shape[2]:
        raise InputError(f"layers: {layers} travel layers asked for, the database has {grid.shape[2]}")
    in_layers = np.zeros(grid.shape, bool)
    in_layers[:, :, :layers] = True
    warnings: list[str] = []

    arms = []
    for n, spec in enumerate(scene.arms):
        if spec.name not in db.arms:
            raise InputError(f"arms[{n}].name: '{spec.name}' is not in the database (it has {', '.join(db.arms)})")
        data = db.arms[spec.name]
        start = grid.snap_xyz(spec.start_mm)
        where = f"arms[{n}].start_mm"
        if start is None:
            raise InputError(f"{where}: {list(spec.start_mm)} is not within half a cell of a travel waypoint")
        if start[2] >= layers:
            raise InputError(f"{where}: {list(spec.start_mm)} is in travel layer {start[2] + 1}; layers: {layers}")
        if not data.reach[start]:
            raise InputError(f"{where}: arm {spec.name} cannot reach its start {list(grid.cell_mm(start))}")
        usable = (data.reach & in_layers).ravel()
        table_ok = data.table_reach | (not scene.strict_table_reach)
        grip = np.zeros(grid.shape, bool)
        grip[:, :, 0] = data.reach[:, :, 0] & table_ok
        job = spec.underway and Underway(spec.underway.action, spec.underway.phase, spec.underway.piece)
        if job is not None and not grip[start]:
            raise InputError(
                f"arms[{n}].underway: {spec.name} cannot {job.kind} at {list(grid.cell_mm(start))} "
                "(a pick or drop happens at a bottom-layer waypoint whose table point the arm reaches)"
            )
        park = None
        if spec.park_mm is not None:
            park = grid.snap_xyz(spec.park_mm)
            where = f"arms[{n}].park_mm"
            if park is None:
                raise InputError(f"{where}: {list(spec.park_mm)} is not within half a cell of a travel waypoint")
            if park[2] >= layers or not data.reach[park]:
                raise InputError(f"{where}: arm {spec.name} cannot reach {list(grid.cell_mm(park))} (layers: {layers})")
        if spec.stopped:  # (it may only go to its park, if it has one; else it stays put)
            grip = np.zeros_like(grip)
            if park is None:
                usable = np.zeros_like(usable)
                usable[grid.flat(start)] = True
        arms.append(TaskArm(spec.name, start, usable, grip.ravel(), spec.in_hand, job, park, spec.stopped))

    clear, risky = {}, {}
    moves = _moves(grid, scene.mode, np.any([a.usable for a in arms], axis=0))
    adjacent = np.zeros((grid.n_cells, grid.n_cells), bool)
    adjacent[moves[:, 0], moves[:, 1]] = True
    for a, b in itertools.combinations(range(len(arms)), 2):
        dist = db.distance(arms[a].name, arms[b].name)
        # 0 means "touching or unknown" in the published database: never free.
        free = (dist >= scene.min_distance_mm) & (dist > 0)
        free &= np.outer(arms[a].usable, arms[b].usable)
        np.fill_diagonal(free, False)  # two grippers never share a waypoint
        # A swap (a: wb -> wa while b: wa -> wb) ends in a free pair that was also
        # free at the start of the step, across one allowed move.
        swap = free & free.T & adjacent if scene.swaps == "forbid" else np.zeros_like(free)
        clear[(a, b)] = free & ~swap
        risky[(a, b)] = swap
        sa, sb = grid.flat(arms[a].start), grid.flat(arms[b].start)
        if not free[sa, sb]:
            raise InputError(
                f"arms: {arms[a].name} and {arms[b].name} start in collision "
                f"(distance {dist[sa, sb]:g} mm, min_distance_mm {scene.min_distance_mm:g})"
            )

    components = [move_distances(grid, moves, arm, grid.flat(arm.start)) < np.inf for arm in arms]
    for n, (arm, comp) in enumerate(zip(arms, components)):
        if arm.park is not None and not comp[grid.flat(arm.park)]:
            raise InputError(
                f"arms[{n}].park_mm: {list(grid.cell_mm(arm.park))} is not connected to {arm.name}'s start in mode "
                f"{scene.mode}"
            )
    relay_cells = _relay_cells(scene, grid, arms, components)
    hand_overs = {  # arm -> the arms it may leave a part for at some relay cell
        a.name: [
            b.name
            for b, comp_b in zip(arms, components)
            if b is not a and (relay_cells & a.grip & b.grip & comp_a & comp_b).any()
        ]
        for a, comp_a in zip(arms, components)
    }
    holder = {a.holding: a for a in arms if a.holding is not None}
    picking = {a.underway.part: a for a in arms if a.underway is not None and a.underway.kind == "pick"}
    parts = []
    lies: dict[CellIndex, str] = {}
    places: dict[CellIndex, str] = {}
    for n, spec in enumerate(scene.parts):
        place = _table_cell(grid, spec.place_mm, f"pieces[{n}].place_mm")
        pick = None if spec.pick_mm is None else _table_cell(grid, spec.pick_mm, f"pieces[{n}].pick_mm")
        for cell, seen, what in ((pick, lies, "pick"), (place, places, "place")):
            if cell in seen:
                raise InputError(
                    f"pieces[{n}].{what}_mm: {spec.name} has the same {what} waypoint as {seen[cell]} "
                    f"{list(grid.cell_mm(cell)[:2])}"
                )
            if cell is not None:
                seen[cell] = spec.name
        if pick == place and spec.name in picking:
            raise InputError(
                f"arms[{scene_arm(scene, picking[spec.name].name)}].underway: {picking[spec.name].name} is "
                f"picking {spec.name}, which lies at its place already (pickplan plans no pick of a delivered part)"
            )
        if pick == place:
            warnings.append(f"part {spec.name} already lies at its target; nothing to do for it")
            parts.append(TaskPart(spec.name, pick, place, ()))
            continue
        fq = grid.flat(place)
        can_place = [a.name for a, comp in zip(arms, components) if a.grip[fq] and comp[fq]]
        if spec.name in holder or spec.name in picking:  # its first carrier is the arm that has it
            arm = holder.get(spec.name) or picking[spec.name]
            if spec.name in picking and pick != arm.start:
                raise InputError(
                    f"arms[{scene_arm(scene, arm.name)}].underway: {arm.name} picks {spec.name} at "
                    f"{list(grid.cell_mm(arm.start)[:2])}, but it lies at {list(spec.pick_mm)}"
                )
            can_pick = [arm.name]
        else:
            fp = grid.flat(pick)
            can_pick = [a.name for a, comp in zip(arms, components) if a.grip[fp] and comp[fp]]
        if not can_pick or not can_place:
            what, xy = ("pick", spec.pick_mm) if not can_pick else ("place", spec.place_mm)
            raise InputError(
                f"pieces[{n}].{what}_mm: no arm can {what} {spec.name} at {list(xy)} (the waypoint above or the "
                f"table point below is unreachable, or not connected to the arm's start in mode {scene.mode})"
            )
        routes = _routes(can_pick, can_place, hand_overs, scene.relays)
        if any(a.underway_drop and a.underway.part == spec.name for a in arms):
            routes = tuple(r for r in routes if len(r) == 1)  # (its drop under way lands it at its place)
        carriers = tuple(route[0] for route in routes if len(route) == 1)
        if not routes:
            have = "has" if spec.name in holder or spec.name in picking else "picks"
            raise InputError(
                f"pieces[{n}]: no chain of arms reaches {spec.name}'s target {list(spec.place_mm)} ("
                f"{' or '.join(can_pick)} {have} it, {' or '.join(can_place)} places it; "
                + ("relays: none)" if scene.relays == "none" else "no relay cell lets them hand it over)")
            )
        if spec.name in holder or spec.name in picking:
            held = arm.name if spec.name in holder else None
            parts.append(TaskPart(spec.name, pick, place, carriers, held, routes))
            continue
        for cell in (pick, place):
            for arm_spec in scene.arms:
                data = db.arms[arm_spec.name]
                if arm_spec.name in carriers and not data.table_reach[cell[:2]]:
                    warnings.append(
                        f"part {spec.name}: the table point below {list(grid.cell_mm(cell)[:2])} is unreachable "
                        f"for arm {arm_spec.name} in the database; allowed (strict_table_reach: false)"
                    )
        parts.append(TaskPart(spec.name, pick, place, carriers, None, routes))
    for arm in arms:  # a drop under way is at its part's place, where nothing else lies
        if arm.underway_drop:
            part = next(p for p in parts if p.name == arm.holding)
            where = f"arms[{scene_arm(scene, arm.name)}].underway"
            if arm.start != part.place:
                raise InputError(
                    f"{where}: {arm.name} drops {part.name} at {list(grid.cell_mm(arm.start)[:2])}, "
                    f"not at its place {list(grid.cell_mm(part.place)[:2])}"
                )
            if part.place in lies:
                raise InputError(f"{where}: {arm.name} drops {part.name} where {lies[part.place]} lies")

    return Task(scene, db, layers, tuple(arms), tuple(parts), moves, clear, risky, tuple(warnings), relay_cells)


def _relay_cells(scene: Scene, grid: Grid, arms: list[TaskArm], components: list[np.ndarray]) -> np.ndarray:
    """bool [n_cells]: the bottom-layer cells where a part may wait between two arms: those the
    scene lists (relay_cells), or every one at least two arms reach; never one the scene rules
    out (no_relay_cells), nor a cell where a part lies at the start or must end (a relay there
    would hold up that part)."""
    reached = np.sum([arm.grip & comp for arm, comp in zip(arms, components)], axis=0)
    taken = {grid.snap_xy(xy) for p in scene.parts for xy in (p.pick_mm, p.place_mm) if xy is not None}
    taken = {(*ij, 0) for ij in taken if ij is not None}  # (parts off the grid are refused with their fields)
    cells = np.zeros(grid.n_cells, bool)
    if scene.relay_cells is None:
        cells[:] = reached >= 2
    else:
        for n, xy in enumerate(scene.relay_cells):
            cell = _table_cell(grid, xy, f"relay_cells[{n}]")
            if reached[grid.flat(cell)] < 2:
                raise InputError(f"relay_cells[{n}]: {list(xy)} is a table point fewer than two arms reach")
            if cell in taken:
                raise InputError(f"relay_cells[{n}]: {list(xy)} is where a part lies or must go")
            cells[grid.flat(cell)] = True
    for n, xy in enumerate(scene.no_relay_cells):
        cells[grid.flat(_table_cell(grid, xy, f"no_relay_cells[{n}]"))] = False
    for cell in taken:
        cells[grid.flat(cell)] = False
    return cells


def _routes(can_pick: list[str], can_place: list[str], hand_overs: dict, policy: str) -> tuple[tuple[str, ...], ...]:
    """The chains of arms that may carry a part in turn (scene.relays): alone, an arm that picks
    it and places it; handed over, from an arm that picks it, on through arms that may hand it to
    each other (hand_overs: arm -> the arms it may leave a part for), each arm once, to one that
    places it. needed: handed over only where no arm carries it alone."""
    alone = tuple((a,) for a in can_pick if a in can_place)
    if policy == "none" or (policy == "needed" and alone):
        return alone
    chains, paths = [], [(a,) for a in can_pick]
    while paths:
        path = paths.pop(0)
        for taker in hand_overs[path[-1]]:
            if taker not in path:
                paths.append(path + (taker,))
                if taker in can_place:
                    chains.append(path + (taker,))
    return alone + tuple(chains)


def _table_cell(grid: Grid, xy, where: str) -> CellIndex:
    """The bottom-layer waypoint above a table point (X, Y)."""
    ij = grid.snap_xy(xy)
    if ij is None:
        raise InputError(f"{where}: {list(xy)} is off the grid (more than half a cell from any waypoint)")
    return (ij[0], ij[1], 0)


def scene_arm(scene: Scene, name: str) -> int:
    """The index of the arm in the scene's list (for messages naming its fields)."""
    return next(n for n, arm in enumerate(scene.arms) if arm.name == name)


def _moves(grid: Grid, mode: int, usable: np.ndarray) -> np.ndarray:
    """All directed one-step moves of the mode between usable cells, sorted."""
    usable = usable.reshape(grid.shape)
    cells = np.argwhere(usable)  # [n, 3]
    shape = np.array(grid.shape)
    pairs = []
    for delta in MOVES_BY_MODE[mode]:
        dest = cells + np.array(delta)
        inside = np.all((dest >= 0) & (dest < shape), axis=1)
        src, dest = cells[inside], dest[inside]
        ok = usable[tuple(dest.T)]
        pairs.append(
            np.stack(
                [
                    np.ravel_multi_index(tuple(src[ok].T), grid.shape),
                    np.ravel_multi_index(tuple(dest[ok].T), grid.shape),
                ],
                axis=1,
            )
        )
    moves = np.concatenate(pairs) if pairs else np.zeros((0, 2), int)
    return moves[np.lexsort((moves[:, 1], moves[:, 0]))]


def without_blocked_waypoints(task: Task) -> Task:
    """The task without the waypoints where an arm's body meets another arm's wherever that arm
    may be (the other arm is always somewhere, so no plan has the arm there): they leave the arm's
    usable waypoints and its grip, and the pair tables, until no arm has one left (each may leave
    another arm's waypoint with no partner). Its plans are the task's; the arms' starts stay (they
    are apart pairwise). Prioritized planning plans on it: an arm planned first does not pass
    where no arm planned after it could be."""
    arms = [replace(a, usable=a.usable.copy(), grip=a.grip.copy()) for a in task.arms]
    free = {pair: task.free(*pair) for pair in task.clear}
    blocked = True
    while blocked:
        blocked = False
        for (a, b), both in free.items():
            for arm, other, rows in ((arms[a], arms[b], both), (arms[b], arms[a], both.T)):
                lost = arm.usable & ~rows[:, other.usable].any(axis=1)
                if lost.any():
                    arm.usable[lost] = arm.grip[lost] = False
                    blocked = True
    usable = {pair: np.outer(arms[pair[0]].usable, arms[pair[1]].usable) for pair in task.clear}
    return replace(
        task,
        arms=tuple(arms),
        clear={pair: m & usable[pair] for pair, m in task.clear.items()},
        clear_unless_swap={pair: m & usable[pair] for pair, m in task.clear_unless_swap.items()},
    )


def arms_reversed(task: Task) -> Task:
    """The same task with the two arms in the other order (the joint encoding's first arm
    acts first in each step, and the SAS task can tie only the second to a tour)."""
    assert len(task.arms) == 2, "two arms"
    return replace(
        task,
        arms=task.arms[::-1],
        clear={(0, 1): task.clear[(0, 1)].T},
        clear_unless_swap={(0, 1): task.clear_unless_swap[(0, 1)].T},
    )


def arm_moves(moves: np.ndarray, arm: TaskArm) -> np.ndarray:
    """The mode's moves that start and end at waypoints this arm may occupy."""
    return moves[arm.usable[moves[:, 0]] & arm.usable[moves[:, 1]]]


def move_distances(grid: Grid, moves: np.ndarray, arm: TaskArm, sources) -> np.ndarray:
    """Moves from each source cell to every cell within the arm's reachable grid, ignoring
    the other arms (inf where it cannot get): a row per source, or one array for a single
    source. Each row is searched once per process for the same moves (_MoveTable), so the
    tasks of one cell (a line controller's replans) share them."""
    rows = np.atleast_1d(np.asarray(sources, dtype=np.intp))
    dist = _move_table(grid.n_cells, arm_moves(moves, arm).astype(np.intp).tobytes()).rows(rows)
    return dist[0] if np.ndim(sources) == 0 else dist


class _MoveTable:
    """The moves between cells over one set of allowed moves, row by row as asked for (a full
    table of a fine grid would not fit in memory; a plan needs the rows of a few cells)."""

    def __init__(self, n_cells: int, steps: np.ndarray):
        self.n_cells, self.steps = n_cells, steps
        self.known: dict[int, np.ndarray] = {}  # (filled from several threads: a row is at worst searched twice)

    def rows(self, sources: np.ndarray) -> np.ndarray:
        missing = np.unique([s for s in sources.tolist() if s not in self.known]).astype(np.intp)
        if len(missing):
            self.known.update(zip(missing.tolist(), self._breadth_first(missing)))
        if not len(sources):
            return np.zeros((0, self.n_cells))
        return np.stack([self.known[s] for s in sources.tolist()])

    def _breadth_first(self, sources: np.ndarray) -> np.ndarray:
        """From all sources at once, one matrix product per move."""
        step = np.zeros((self.n_cells, self.n_cells), np.float32)
        step[self.steps[:, 0], self.steps[:, 1]] = 1
        dist = np.full((len(sources), self.n_cells), np.inf)
        frontier = np.zeros(dist.shape, bool)
        frontier[np.arange(len(sources)), sources] = True
        reached = frontier.copy()
        moved = 0
        while frontier.any():
            dist[frontier] = moved
            frontier = (frontier.astype(np.float32) @ step > 0) & ~reached
            reached |= frontier
            moved += 1
        return dist


@lru_cache(maxsize=16)  # (each arm's moves of a mode, forwards and backwards, for a few cells)
def _move_table(n_cells: int, steps: bytes) -> _MoveTable:
    return _MoveTable(n_cells, np.frombuffer(steps, np.intp).reshape(-1, 2))


def move_path(grid: Grid, moves: np.ndarray, arm: TaskArm, source: int, target: int) -> list[int]:
    """The flat cells one least-moves way from source to target visits after the source
    (move_distances' grid; [] if they are the same), traced back from the target: each
    cell's predecessor the lowest-numbered cell one move nearer the source from which a
    move leads to it. Raises ValueError if the arm cannot get there."""
    from_source = move_distances(grid, moves, arm, source)
    if not np.isfinite(from_source[target]):
        raise ValueError(f"arm {arm.name} cannot move from cell {source} to cell {target}")
    steps = arm_moves(moves, arm)
    path, here = [], target
    while here != source:
        path.append(here)
        before = steps[steps[:, 1] == here, 0]
        here = int(before[from_source[before] == from_source[here] - 1].min())
    return path[::-1]
