"""Parks and stopped arms in the rendered PDDL of every encoding and in pickplan's own SAS
grounding, and the published encoding's refusal of relays (a part handed over between the arms
through the table). Real Fast Downward and SymK through pickplan on benches small enough to count
their optima by hand; every plan passes the validator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SyntheticDb, open_db, write_scene

import pickplan

# (encoding, route, engine): each collision form of the own grounding (fd:blind reads areas,
# symk:bd axioms, fd:arm-pdbs flags) and the translator's task of the joint and substep encodings
ROUTES = [
    ("joint", "sas", "fd:blind"),
    ("joint", "sas", "symk:bd"),
    ("joint", "sas", "fd:arm-pdbs"),
    ("joint", "files", "fd:blind"),
    ("substep", "files", "fd:blind"),
]
WITH_PUBLISHED = [*ROUTES, ("published", "files", "fd:blind")]


def corridor_db() -> SyntheticDb:
    """A 1 x 5 corridor (mode 1: one cell along it per move): right reaches j = 0-2, left j = 2-4, so
    a part from one end to the other is handed over at j = 2, the one cell both grip."""
    dist = np.full((5, 5), 100)
    np.fill_diagonal(dist, 0)
    reach = {arm: np.zeros((1, 5, 1), bool) for arm in ("right", "left")}
    reach["right"][0, :3], reach["left"][0, 2:] = True, True
    return SyntheticDb(1, 5, 1, reach, dist)


def check(plan, scene_path: Path) -> None:
    scene = pickplan.load_scene(scene_path)
    pickplan.check(plan, scene, pickplan.load_database(scene.database))


def solved(path: Path, encoding: str, via: str, engine: str):
    solution = pickplan.solve(path, encoding=encoding, via=via, engine=engine, time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-2000:]
    assert solution.search.actions  # the planner's own plan, not a shortcut
    check(solution.plan, path)
    return solution.plan


def phases(plan) -> list[tuple[str, str, int, tuple]]:
    """(arm, action, phase, cell) of every pick and drop phase, in plan order."""
    return [
        (arm, f.action, f.phase, tuple(f.cell))
        for frame in plan.frames[1:]
        for arm, f in frame.arms.items()
        if f.action in ("pick", "drop")
    ]


# giver -> (where the part lies, its place, the taker): the giver picks it at its end of the corridor
# (3), moves 2 to j = 2, drops it there (3): 8 steps; the taker, waiting at j = 1 or 3, moves onto
# j = 2 as the giver leaves (step 9), picks it (3), moves 2, drops it at its place (3): 17
HAND_OVERS = {"right": (0, 4, "left"), "left": (4, 0, "right")}


def corridor_scene(folder: Path, giver: str) -> Path:
    db = corridor_db()
    pick, place, _ = HAND_OVERS[giver]
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(0, 4, 0)}],
        pieces=[{"name": "a", "pick_mm": db.xy(0, pick), "place_mm": db.xy(0, place)}],
    )


def parks_scene(folder: Path, pieces, right: dict, left: dict) -> Path:
    """An open 2 x 4 cell in mode 1, right starting at (0, 0), left at (1, 3), each with the fields
    given; pieces as (name, pick (i, j), place (i, j))."""
    db = open_db(nx=2, ny=4)
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        swaps="allow",  # the published encoding has no swap check
        arms=[
            {"name": "right", "start_mm": db.xyz(0, 0, 0), **right},
            {"name": "left", "start_mm": db.xyz(1, 3, 0), **left},
        ],
        pieces=[{"name": n, "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)} for n, pick, place in pieces],
    )


@pytest.mark.parametrize("encoding,via,engine", WITH_PUBLISHED, ids=lambda v: v)
def test_arms_end_at_their_parks(tmp_path, encoding, via, engine):
    """right, parked at its start, moves 1 to a, picks it (3), moves 2, drops it (3) and moves 3 back: 12;
    left, stopped, goes to its park (1, 0), 3 moves away, meanwhile."""
    db = open_db()
    path = parks_scene(
        tmp_path, [("a", (0, 1), (0, 3))], {"park_mm": db.xyz(0, 0, 0)}, {"stopped": True, "park_mm": db.xyz(1, 0, 0)}
    )
    plan = solved(path, encoding, via, engine)
    assert plan.makespan == 12
    assert {arm: tuple(f.cell) for arm, f in plan.frames[-1].arms.items()} == {"right": (0, 0, 0), "left": (1, 0, 0)}
    assert {arm for arm, *_ in phases(plan)} == {"right"}


@pytest.mark.parametrize("encoding,via,engine", WITH_PUBLISHED, ids=lambda v: v)
def test_a_stopped_arm_never_moves(tmp_path, encoding, via, engine):
    """b lies next to left, a next to right: each arm moves 1, picks (3), moves 1 and drops (3) its
    own: 8. Left stopped, right does both: a first (8), then moves 1 to b (1), picks it (3), moves 1,
    drops it (3): 16 (b first: 18)."""
    pieces = [("a", (0, 1), (0, 2)), ("b", (1, 2), (1, 1))]
    working = solved(parks_scene(tmp_path / "working", pieces, {}, {}), encoding, via, engine)
    assert working.makespan == 8
    plan = solved(parks_scene(tmp_path / "stopped", pieces, {}, {"stopped": True}), encoding, via, engine)
    assert plan.makespan == 16
    assert {tuple(frame.arms["left"].cell) for frame in plan.frames} == {(1, 3, 0)}
    assert {frame.arms["left"].action for frame in plan.frames[1:]} == {"stay"}


def test_the_problems_state_parks_and_stopped_arms_in_facts_and_words(tmp_path):
    db = open_db()
    parks = parks_scene(
        tmp_path / "parks",
        [("a", (0, 1), (0, 3))],
        {"park_mm": db.xyz(0, 0, 0)},
        {"stopped": True, "park_mm": db.xyz(1, 0, 0)},
    )
    for encoding in ("joint", "substep"):
        parked = pickplan.prepare(parks, encoding=encoding).pddl.problem
        assert "(empty left)   ; (300, 200, 180); out of service; ends at its park (300, -100, 180)\n" in parked
        assert "\n    (at right wp-0-0-0)   ; ends at its park\n    (at left wp-1-0-0)   ; ends at its park\n" in parked
        assert "(can-grip left " not in parked  # a stopped arm picks and drops nothing
    published = pickplan.prepare(parks, encoding="published").pddl.problem
    assert "\n    (at left x1 y0 z0)   ; ends at its park\n" in published[published.index("(:goal") :]


def test_the_published_encoding_has_no_relays(tmp_path):
    with pytest.raises(pickplan.InputError, match=r"^--encoding published: the published design has no relays; a "):
        pickplan.prepare(corridor_scene(tmp_path, "right"), encoding="published")
