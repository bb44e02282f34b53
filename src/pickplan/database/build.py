"""Compute a database from robot models: IK per arm and waypoint, coal distances per waypoint pair.

Per arm, every waypoint of the travel layers and every table point below the
bottom layer gets one joint configuration: the tool at the point, oriented as
the arm or else the cell says (gripper down; with tool_yaw free, only the
tool's z axis is given and the IK keeps the rotation about it from the
neighbour it starts from), joints at least joint_margin_deg inside their
limits, no link against the arm itself, the torso, a base or the table.
Configurations are solved in breadth-first order over the grid from the
waypoint nearest the arm's home posture, each warm-started from an already
solved neighbour (and a few seeds jittered around it), and kept only within
_LARGEST_STEP_RAD_PER_M (60 degrees per 100 mm) of every solved neighbour:
one posture branch per arm, no elbow or wrist flips between neighbours. A
waypoint reachable only on another branch counts as unreachable
(docs/database-agreement.md: random restarts find such islands, 300+ degrees
away from their neighbours). The largest joint jump between neighbouring
waypoints is reported.

For every pair of arms and every pair of travel waypoints the database holds
the minimum distance between the two arms' link shapes (coal), 0 where they
touch or either waypoint is unreachable (the published convention). Bounding
spheres in numpy order the link pairs so that coal only measures the few that
can be the closest, and stand in for coal where they are the cell's apart_mm
or more apart (their gap, a lower bound). Two arms whose spheres stay that far
apart at every pair of their waypoints are recorded apart (Database.apart):
one bound for the pair, no table computed.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from tqdm import tqdm

from pickplan.database.jumps import NEIGHBOURS, largest_jump
from pickplan.database.kinematics import (
    ArmChain,
    least_distance,
    link_shapes,
    load_arms,
    sphere_centres,
    transforms,
)
from pickplan.database.model import ArmData, Database, Grid
from pickplan.errors import InputError
from pickplan.scene.cell import LoadedCell

_WARM_STARTS = 3  # from how many solved neighbours an unreached waypoint is retried


_JITTERED_SEEDS = 4  # extra seeds near the neighbour's posture, for IK stuck at a joint limit


_JITTER_RAD = np.radians(20)


# The largest change of any joint between neighbouring waypoints on one posture branch, per metre of tool
# travel between them: 60 degrees for a 100 mm step, 115 for the 190 mm diagonal through three axes. A
# continuous posture turns joints by tens of degrees per step (median ~30 in the published study),
# whereas an elbow or wrist flip turns one by 180-360.
_LARGEST_STEP_RAD_PER_M = np.radians(600)


@dataclass
class ArmReport:
    reachable: list[int]  # per plane, table plane first
    largest_jump_deg: float  # largest joint change between neighbouring reachable waypoints
    largest_jump_at: tuple[tuple[float, float, float], tuple[float, float, float]] | None


@dataclass
class BuildReport:
    arms: dict[str, ArmReport] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)  # stage -> wall time
    apart: dict[str, float] = field(default_factory=dict)  # "a/b" -> mm: the pairs recorded apart


def build_database(loaded: LoadedCell, progress: bool = False) -> tuple[Database, BuildReport]:
    cell = loaded.cell
    report = BuildReport()
    started = time.perf_counter()
    arms = load_arms(loaded)
    report.seconds["models"] = time.perf_counter() - started

    g = cell.grid
    grid = Grid(np.array(g.x_mm.values()), np.array(g.y_mm.values()), np.array(g.layers_mm), float(g.table_z_mm))
    # Plane 0 is the table plane, planes 1.. the travel layers.
    points = np.stack(np.meshgrid(grid.xs_mm, grid.ys_mm, [grid.table_z_mm, *grid.zs_mm], indexing="ij"), -1) / 1000
    specs = {spec.name: spec for spec in cell.arms}
    margin = np.radians(cell.joint_margin_deg)

    data: dict[str, ArmData] = {}
    started = time.perf_counter()
    with tqdm(
        total=len(arms) * points[..., 0].size, desc="inverse kinematics", unit="point", disable=not progress
    ) as bar:
        for name, arm in arms.items():
            rpy, yaw = cell.tool(specs[name])
            reach, q = _solve_grid(arm, points, pin.rpy.rpyToMatrix(*np.radians(rpy)), yaw == "free", margin, bar)
            data[name] = ArmData(
                name=name,
                joint_names=arm.joint_names,
                reach=reach[:, :, 1:],
                q=q[:, :, 1:],
                table_reach=reach[:, :, 0],
                table_q=q[:, :, 0],
                robot=arm.robot,
                controller=arm.controller,
                lower=arm.lower,
                upper=arm.upper,
                velocity=arm.velocity,
            )
            report.arms[name] = ArmReport([int(n) for n in reach.sum(axis=(0, 1))], *largest_jump(reach, q, points))
    report.seconds["inverse kinematics"] = time.perf_counter() - started
    if not any(a.reach.any() for a in data.values()):
        raise InputError(
            f"{loaded.origin}: no arm reaches any waypoint of the grid: check grid, base_mm and tool_rpy_deg"
        )
    idle = next((name for name, arm in data.items() if not arm.reach.any()), None)
    if idle:
        raise InputError(
            f"{loaded.origin}: arm {idle} reaches no waypoint of the grid: check its robot's base_mm, the grid "
            "and its tool orientation"
        )

    started = time.perf_counter()
    posed = {name: _Posed.of(arms[name], data[name]) for name in arms}
    names = list(arms)
    pairs = [(a, b) for n, a in enumerate(names) for b in names[n + 1 :]]
    distances, apart = {}, {}
    with tqdm(total=len(pairs) * grid.n_cells, desc="arm-arm distances", unit="waypoint", disable=not progress) as bar:
        for pair in pairs:
            distances[pair], bound = _pair_distances(posed[pair[0]], posed[pair[1]], grid.n_cells, cell.apart_mm, bar)
            if bound is not None:
                apart[pair] = bound
    report.seconds["distances"] = time.perf_counter() - started
    report.apart = {f"{a}/{b}": bound for (a, b), bound in apart.items()}
    db = Database(grid=grid, arms=data, distances=distances, source=f"computed:{loaded.origin}", apart=apart)
    return db, report


def _solve_grid(arm: ArmChain, points: np.ndarray, rotation: np.ndarray, free_yaw: bool, margin: float, bar) -> tuple:
    shape = points.shape[:3]
    lower, upper = arm.lower + margin, arm.upper - margin
    reach = np.zeros(shape, bool)
    q = np.zeros((*shape, len(arm.joint_names)))
    warm_starts = np.zeros(shape, int)
    rng = np.random.default_rng(0)

    within = np.zeros(shape, bool)
    for cell in np.ndindex(shape):
        within[cell] = arm.can_reach(points[cell], None if free_yaw else rotation)

    def attempt(cell, seeds) -> bool:
        """Solve at cell from the seeds; only a solution on the branch of every solved neighbour counts."""
        if not within[cell]:
            return False
        target = pin.SE3(rotation, points[cell])
        solved = [c for c in _neighbours(cell, shape) if reach[c]]
        near = np.array([q[c] for c in solved])
        anchor = near.mean(axis=0) if solved else arm.home
        # per solved neighbour, the largest joint change its distance allows
        allowed = _LARGEST_STEP_RAD_PER_M * np.array([np.linalg.norm(points[c] - points[cell]) for c in solved])
        solutions = []
        for seed in seeds:
            s = arm.solve_ik(target, seed, lower, upper, free_yaw)
            if s is None:
                continue
            s = _nearest_turn(s, anchor, lower, upper)
            if solved and np.any(np.abs(near - s).max(axis=1) > allowed):
                continue  # IK slid onto another branch: that is a flip, not a neighbouring posture
            if not arm.collides(s):
                solutions.append(s)
        if not solutions:
            return False
        q[cell] = min(solutions, key=lambda s: np.abs(s - anchor).max())
        reach[cell] = True
        return True

    def spread(queue: deque) -> None:
        # Breadth-first: each waypoint is warm-started from the neighbour that reached it.
        while queue:
            cell = queue.popleft()
            for n in _neighbours(cell, shape):
                if reach[n] or warm_starts[n] >= _WARM_STARTS:
                    continue
                warm_starts[n] += 1
                jitter = rng.uniform(-_JITTER_RAD, _JITTER_RAD, (_JITTERED_SEEDS, len(lower)))
                if attempt(n, [q[cell], *(q[cell] + jitter)]):
                    queue.append(n)

    # One posture family per arm: it grows from the first waypoint (nearest the home posture's tool point)
    # that IK solves from home, and every other waypoint joins only next to a solved one, within
    # _LARGEST_STEP_RAD_PER_M of every solved neighbour. A waypoint reachable only on another branch
    # (another elbow or wrist solution) counts as unreachable: the arm cannot get there by neighbouring
    # moves without a flip.
    home_tool = arm.tool_pose(arm.home).translation
    order = np.argsort(np.linalg.norm(points - home_tool, axis=-1), axis=None)
    for flat in order:
        cell = tuple(int(v) for v in np.unravel_index(flat, shape))
        if attempt(cell, [arm.home]):
            spread(deque([cell]))
            break
    bar.update(int(np.prod(shape)))
    return reach, q


def _nearest_turn(s: np.ndarray, anchor: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """s with each joint shifted by whole turns to lie nearest the anchor, within the limits: joints whose
    range exceeds a turn (YuMi axes 4 and 6) reach the same pose at s and s +- 2 pi."""
    turns = np.round((anchor - s) / (2 * np.pi))
    shifted = s + 2 * np.pi * turns
    return np.where((shifted >= lower) & (shifted <= upper), shifted, s)


def _neighbours(cell, shape):
    for d in NEIGHBOURS:
        n = (cell[0] + d[0], cell[1] + d[1], cell[2] + d[2])
        if all(0 <= n[a] < shape[a] for a in range(3)):
            yield n


@dataclass
class _Posed:
    """An arm's moving link shapes at each travel waypoint it reaches, with their bounding spheres."""

    cells: np.ndarray  # flat cell numbers
    shapes: list  # coal shapes, ArmChain.moving order
    poses: list  # per cell, per shape: coal.Transform3s
    centres: np.ndarray  # [cells, shapes, 3] bounding sphere centres, m
    radii: np.ndarray  # [shapes]

    @staticmethod
    def of(arm: ArmChain, data: ArmData) -> _Posed:
        shapes, local, radii = link_shapes(arm)
        cells = np.flatnonzero(data.reach.ravel())
        frames = [arm.link_frames(q) for q in data.q.reshape(-1, data.q.shape[-1])[cells]]
        centres = np.array([sphere_centres(row, local) for row in frames]).reshape(len(cells), len(shapes), 3)
        return _Posed(cells, shapes, [transforms(row) for row in frames], centres, radii)

    def sphere(self) -> tuple[np.ndarray, float]:
        """One sphere (centre, radius; m) holding every link's bounding sphere at every reached waypoint."""
        centre = self.centres.reshape(-1, 3).mean(axis=0)
        return centre, float((np.linalg.norm(self.centres - centre, axis=-1) + self.radii).max())


def _pair_distances(a: _Posed, b: _Posed, n: int, apart_mm: float, bar) -> tuple[np.ndarray, float | None]:
    """[n, n] distance in mm between the two arms' moving link shapes (0 where either does not reach):
    exact where their bounding spheres come within apart_mm, else the least gap between those spheres (a
    lower bound, at least apart_mm). Where that holds at every pair of their waypoints, the pair is apart:
    the table is Database.apart_table of the least gap, returned as the second value (else None)."""
    if not len(a.cells) or not len(b.cells):
        bar.update(n)
        return np.zeros((n, n)), None
    (ca, ra), (cb, rb) = a.sphere(), b.sphere()
    if (far := (np.linalg.norm(ca - cb) - ra - rb) * 1000) >= apart_mm:
        bar.update(n)
        return Database.apart_table(far, n), far  # (the whole reaches apart: no link pair needs a look)
    # Lower bound per link pair: centre distance minus both bounding radii.
    gap = np.linalg.norm(a.centres[:, None, :, None] - b.centres[None, :, None, :], axis=-1)
    bound = np.maximum(gap - a.radii[:, None] - b.radii[None, :], 0.0)  # [ca, cb, la, lb]
    bound = bound.reshape(len(a.cells), len(b.cells), -1)
    least = bound.min(axis=-1) * 1000  # [ca, cb] mm
    if least.min() >= apart_mm:
        bar.update(n)
        return Database.apart_table(float(least.min()), n), float(least.min())
    dist = np.zeros((n, n))
    dist[np.ix_(a.cells, b.cells)] = np.where(least >= apart_mm, least, 0.0)
    for ia, cell_a in enumerate(a.cells):
        for ib in np.flatnonzero(least[ia] < apart_mm):
            order = np.argsort(bound[ia, ib])
            best, _ = least_distance(a.shapes, a.poses[ia], b.shapes, b.poses[ib], bound[ia, ib], order)
            dist[cell_a, b.cells[ib]] = max(best, 0.0) * 1000
        bar.update(1)
    bar.update(n - len(a.cells))
    return dist, None
