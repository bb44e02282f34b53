"""Benchmark instances: random scenes of any cell, and the published instance.

A random instance is a mode-1 scene that pickplan.build_task accepts in every navigation mode
(each part one arm carries alone, no relays), drawn again until it does, so that instance
(parts, n) is the same task in every mode and the modes compare like with like:

- every arm of the database starts at a bottom-layer waypoint it reaches, every pair of starts
  collision-free: the first two arms a pair drawn from all such pairs, each further arm a
  waypoint drawn from those clear of the starts before it;
- each part has its own pick and its own place among the table cells some arm reaches, and some
  arm reaches both. All parts are drawn at once and drawn again until every part is servable
  where that passes often enough (ALL_AT_ONCE); on a cell where it would rarely pass (many arms,
  each reaching a small share of the table), part by part, each place among those an arm serves
  together with the part's pick.

The published instance is the authors' arm starts and ten parts on the published database
(examples/published_10parts.yaml): its first N parts are their N-part instance.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pickplan.database.model import Database
from pickplan.errors import InputError
from pickplan.scene.scene import PublishedDatabase, Scene
from pickplan.task.task import build_task

MIN_DISTANCE_MM = 50.0  # the published collision threshold
# Drawing every part at once (and again until all are servable) is kept while a draw passes with
# at least this chance: the published and computed YuMi databases pass it up to 70-100 parts.
ALL_AT_ONCE = 1e-4
MODES = (1, 2, 3, 4)

# The authors' instance (Mateu-Gomez et al. 2024, its PDDL task files), as examples/published_10parts.yaml.
PUBLISHED_STARTS_MM = {"right": (200.0, -350.0, 180.0), "left": (600.0, -150.0, 180.0)}
PUBLISHED_PARTS_MM = (
    ((300.0, -250.0), (400.0, 450.0)),
    ((300.0, 250.0), (400.0, -450.0)),
    ((600.0, -50.0), (200.0, 350.0)),
    ((600.0, 50.0), (200.0, -350.0)),
    ((200.0, 450.0), (500.0, -250.0)),
    ((200.0, -450.0), (500.0, 250.0)),
    ((600.0, 350.0), (300.0, -150.0)),
    ((600.0, -350.0), (300.0, 150.0)),
    ((400.0, -250.0), (500.0, 450.0)),
    ((400.0, 250.0), (300.0, -350.0)),
)
PUBLISHED_SIZES = (2, 4, 6, 8, 9, 10)  # the part counts of the published results (docs/performance.md)
PUBLISHED_DATABASE = PublishedDatabase(kind="published")


def published_scene(parts: int, mode: int) -> Scene:
    """The published instance's first `parts` parts in a navigation mode, on the published database."""
    if not 1 <= parts <= len(PUBLISHED_PARTS_MM):
        raise InputError(f"--parts: the published instance has 1 to {len(PUBLISHED_PARTS_MM)} parts, not {parts}")
    return Scene.model_validate(
        {
            "schema": "pickplan.scene/1",
            "database": {"kind": "published"},
            "mode": mode,
            "arms": [{"name": a, "start_mm": list(xyz)} for a, xyz in PUBLISHED_STARTS_MM.items()],
            "pieces": [
                {"name": f"p{n}", "pick_mm": list(pick), "place_mm": list(place)}
                for n, (pick, place) in enumerate(PUBLISHED_PARTS_MM[:parts], 1)
            ],
        }
    )


def random_scene(
    db: Database,
    parts: int,
    rng: np.random.Generator,
    spec=PUBLISHED_DATABASE,
    crowded: bool = False,
    arms: Sequence[str] | None = None,
    min_distance_mm: float = MIN_DISTANCE_MM,
) -> Scene:
    """A random instance (the module's docstring) of `parts` parts for the database's arms (or
    `arms`, in that order); `spec` is the scene's database field. crowded: where the arms'
    interference decides the plan: the first two arms start at one of the tenth of their
    collision-free start pairs that lie closest together, each further arm at one of the tenth
    of its clear waypoints closest to an earlier start, and each part's place is, with even
    odds, another part's pick (that part must go first)."""
    names = list(db.arms) if arms is None else list(arms)
    if len(names) < 2 or len(set(names)) < len(names) or not set(names) <= set(db.arms):
        raise InputError(f"arms: two or more distinct arms of the database ({', '.join(db.arms)}), not {names}")
    grid = db.grid
    ii, jj = np.indices(grid.shape[:2]).reshape(2, -1)  # the bottom-layer cells
    flat = np.ravel_multi_index((ii, jj, np.zeros_like(ii)), grid.shape)
    reach = np.array([db.arms[a].reach[ii, jj, 0] for a in names])

    def clear(a: int, b: int) -> np.ndarray:
        """bool [cell of a, cell of b]: both reached, apart by the threshold (0: touching or unknown)."""
        d = db.distance(names[a], names[b])[np.ix_(flat, flat)]
        return (d >= min_distance_mm) & (d > 0) & np.outer(reach[a], reach[b])

    pairs = np.argwhere(clear(0, 1))  # (first arm's cell, second arm's cell) start pairs
    if crowded:
        pairs = pairs[np.argsort(_apart(ii, jj, pairs[:, 0], pairs[:, 1]), kind="stable")[: max(1, len(pairs) // 10)]]
    further = [[clear(b, a) for b in range(a)] for a in range(2, len(names))]
    table = np.flatnonzero(reach.any(axis=0))
    serves = (reach[:, :, None] & reach[:, None, :]).any(axis=0)  # [pick, place]: one arm reaches both
    if len(table) < parts or not serves[np.ix_(table, table)].any():
        raise InputError(f"parts: the arms reach {len(table)} table cells, too few for {parts} parts")
    pairs_pass = (serves[np.ix_(table, table)].sum() - serves[table, table].sum()) / (len(table) * (len(table) - 1))
    at_once = pairs_pass**parts >= ALL_AT_ONCE

    def xy(c) -> list[float]:
        return [float(grid.xs_mm[ii[c]]), float(grid.ys_mm[jj[c]])]

    for _ in range(100_000):
        if at_once:
            picks, places = rng.choice(table, parts, replace=False), rng.choice(table, parts, replace=False)
        elif (drawn := _part_by_part(rng, table, serves, parts)) is None:
            continue
        else:
            picks, places = drawn
        if crowded:
            chained = rng.random(parts) < 0.5
            if not at_once:  # (part by part every place stays servable)
                chained &= serves[picks, np.roll(picks, -1)]
            places = np.where(chained, np.roll(picks, -1), places)
            if len(set(places)) < parts:
                continue
        if np.any(picks == places):
            continue
        starts = _starts(rng, pairs, further, crowded, ii, jj)
        if starts is None or not serves[picks, places].all():
            continue
        data = {
            "schema": "pickplan.scene/1",
            "database": spec.model_dump(),
            "min_distance_mm": min_distance_mm,
            "mode": 1,
            "arms": [
                {"name": a, "start_mm": xy(c) + [float(grid.zs_mm[0])]} for a, c in zip(names, starts, strict=True)
            ],
            "pieces": [
                {"name": f"p{n}", "pick_mm": xy(p), "place_mm": xy(q)}
                for n, (p, q) in enumerate(zip(picks, places, strict=True))
            ],
        }
        try:
            for mode in MODES:  # (every part one arm carries alone: no relays)
                build_task(Scene.model_validate(data | {"mode": mode, "relays": "none"}), db)
        except InputError:
            continue
        return Scene.model_validate(data)
    raise InputError(f"parts: no instance of {parts} parts found on this cell (arms {', '.join(names)})")


def _apart(ii: np.ndarray, jj: np.ndarray, a, b) -> np.ndarray:
    """Grid distance between bottom-layer cells a and b."""
    return np.hypot(ii[a] - ii[b], jj[a] - jj[b])


def _starts(rng, pairs: np.ndarray, further: list, crowded: bool, ii, jj) -> list[int] | None:
    """Every arm's start cell: a drawn pair, then each further arm drawn among the cells clear of
    the starts before it (crowded: the tenth closest to one of them); None where one has none left."""
    starts = [int(c) for c in pairs[rng.integers(len(pairs))]]
    for clear_of in further:
        options = np.flatnonzero(np.all([m[s] for m, s in zip(clear_of, starts)], axis=0))
        if not len(options):
            return None
        if crowded:
            near = np.min([_apart(ii, jj, options, s) for s in starts], axis=0)
            options = options[np.argsort(near, kind="stable")[: max(1, len(options) // 10)]]
        starts.append(int(options[rng.integers(len(options))]))
    return starts


def _part_by_part(rng, table: np.ndarray, serves: np.ndarray, parts: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Picks and places drawn one part at a time: a pick among the free table cells that some
    arm serves with a free place, then its place among those; None where no part is left to draw."""
    picks, places = [], []
    free_pick, free_place = np.isin(np.arange(len(serves)), table), np.isin(np.arange(len(serves)), table)
    for _ in range(parts):
        open_ = serves & free_place[None, :]
        np.fill_diagonal(open_, False)
        candidates = np.flatnonzero(free_pick & open_.any(axis=1))
        if not len(candidates):
            return None
        pick = int(candidates[rng.integers(len(candidates))])
        options = np.flatnonzero(open_[pick])
        place = int(options[rng.integers(len(options))])
        picks.append(pick)
        places.append(place)
        free_pick[pick], free_place[place] = False, False
    return np.array(picks), np.array(places)
