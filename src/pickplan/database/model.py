"""The database: the waypoint grid, and per arm where it reaches, with which joint
configuration, and how far apart two arms' bodies are for every waypoint pair.

Cells are indexed [i, j, k]: i along X, j along Y, k the travel layer from the
bottom. Flat cell numbers (used for the pair-distance matrices) are
numpy.ravel_multi_index((i, j, k), grid.shape).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Grid:
    xs_mm: np.ndarray  # X of each i, ascending
    ys_mm: np.ndarray  # Y of each j, ascending
    zs_mm: np.ndarray  # Z of each travel layer k, ascending (bottom first)
    table_z_mm: float  # the plane where the gripper opens/closes over a part

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.xs_mm), len(self.ys_mm), len(self.zs_mm))

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.shape))

    def flat(self, cell) -> int:
        return int(np.ravel_multi_index(tuple(cell), self.shape))

    def cell(self, flat: int) -> tuple[int, int, int]:
        return tuple(int(v) for v in np.unravel_index(flat, self.shape))

    def cell_mm(self, cell) -> tuple[float, float, float]:
        i, j, k = cell
        return (float(self.xs_mm[i]), float(self.ys_mm[j]), float(self.zs_mm[k]))

    def snap_xy(self, xy) -> tuple[int, int] | None:
        """Bottom-layer (i, j) within half a cell of (x, y), or None when off the grid.
        A point exactly half-way between two waypoints is ambiguous, hence off."""
        idx = []
        for value, axis in zip(xy, (self.xs_mm, self.ys_mm)):
            n = int(np.argmin(np.abs(axis - value)))
            half = _half_spacing(axis)
            if abs(axis[n] - value) >= half:
                return None
            idx.append(n)
        return (idx[0], idx[1])

    def snap_xyz(self, xyz) -> tuple[int, int, int] | None:
        ij = self.snap_xy(xyz[:2])
        k = int(np.argmin(np.abs(self.zs_mm - xyz[2])))
        if ij is None or abs(self.zs_mm[k] - xyz[2]) >= _half_spacing(self.zs_mm):
            return None
        return (ij[0], ij[1], k)


def _half_spacing(axis: np.ndarray) -> float:
    # A single-valued axis has no spacing: only that exact value (to the micron) is on the grid.
    return float(np.min(np.diff(axis))) / 2 if len(axis) > 1 else 1e-3


@dataclass(frozen=True)
class ArmData:
    name: str
    joint_names: tuple[str, ...]  # kinematic chain order; q columns follow it
    reach: np.ndarray  # bool [nx, ny, nz]: the gripper can be at the waypoint
    q: np.ndarray  # float [nx, ny, nz, n_joints], radians (zeros where unreachable)
    table_reach: np.ndarray  # bool [nx, ny]: the table point below the bottom waypoint
    table_q: np.ndarray  # float [nx, ny, n_joints], radians
    robot: str  # robot model name, e.g. abb_yumi
    controller: str  # robot language that runs the arm: abb | ur | none
    lower: np.ndarray  # joint limits (rad or m), joint_names order
    upper: np.ndarray
    velocity: np.ndarray  # joint velocity limits (rad/s or m/s)


@dataclass(frozen=True)
class Database:
    grid: Grid
    arms: dict[str, ArmData]
    # (a, b) -> float [n_cells, n_cells] minimum body distance in mm, arm a's cell
    # on rows, arm b's on columns; stored once per unordered pair.
    distances: dict[tuple[str, str], np.ndarray]
    source: str
    # (a, b) -> mm: pairs of arms whose bodies never come closer than this, in any posture; their distance
    # table reads this bound at every cell pair (a read-only broadcast, not computed cell by cell).
    apart: dict[tuple[str, str], float] = field(default_factory=dict)

    def distance(self, a: str, b: str) -> np.ndarray:
        if (a, b) in self.distances:
            return self.distances[(a, b)]
        return self.distances[(b, a)].T

    @staticmethod
    def apart_table(bound_mm: float, n_cells: int) -> np.ndarray:
        """The distance table of a pair recorded apart: bound_mm at every cell pair, read-only, no memory."""
        return np.broadcast_to(np.float64(bound_mm), (n_cells, n_cells))
