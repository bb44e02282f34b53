"""How far two databases of the same grid agree on reach and collisions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pickplan.database.model import ArmData, Database
from pickplan.errors import InputError


@dataclass(frozen=True)
class Agreement:
    """How far two databases on the same grid agree, at one collision threshold."""

    reach: dict[str, list[tuple[int, int, int, int]]]  # arm -> per plane (table first): both, a only, b only, neither
    collision: tuple[int, int, int, int]  # waypoint pairs: collide in both, in a only, in b only, in neither
    threshold_mm: float

    @staticmethod
    def rate(counts) -> float:
        return (counts[0] + counts[3]) / sum(counts)


def compare(a: Database, b: Database, threshold_mm: float = 50.0) -> Agreement:
    if not (
        np.array_equal(a.grid.xs_mm, b.grid.xs_mm)
        and np.array_equal(a.grid.ys_mm, b.grid.ys_mm)
        and np.array_equal(a.grid.zs_mm, b.grid.zs_mm)
    ):
        raise InputError("compare: the two databases have different grids")
    if list(a.arms) != list(b.arms):
        raise InputError(f"compare: different arms ({', '.join(a.arms)} vs {', '.join(b.arms)})")
    reach = {}
    for name in a.arms:
        planes = []
        for ra, rb in zip(_planes(a.arms[name]), _planes(b.arms[name])):
            planes.append(_confusion(ra, rb))
        reach[name] = planes
    pair = next(iter(a.distances))
    collision = _confusion(_colliding(a, pair, threshold_mm), _colliding(b, pair, threshold_mm))
    return Agreement(reach=reach, collision=collision, threshold_mm=threshold_mm)


def _planes(arm: ArmData) -> list[np.ndarray]:
    return [arm.table_reach, *np.moveaxis(arm.reach, 2, 0)]


def _colliding(db: Database, pair, threshold_mm: float) -> np.ndarray:
    """A pair collides when too close or when either waypoint is unreachable (the published convention)."""
    a, b = pair
    reach = np.outer(db.arms[a].reach.ravel(), db.arms[b].reach.ravel())
    return ~reach | (db.distance(a, b) < threshold_mm)


def _confusion(x: np.ndarray, y: np.ndarray) -> tuple[int, int, int, int]:
    return (int((x & y).sum()), int((x & ~y).sum()), int((~x & y).sum()), int((~x & ~y).sum()))
