"""Relays (a part handed over between the arms through the table), parks and stopped arms in the
rendered PDDL of every encoding and in pickplan's own SAS grounding. Real Fast Downward and SymK
through pickplan on benches small enough to count their optima by hand; every plan passes the
validator, and its frames show the relay as a drop away from the part's place, then the other
arm's pick there."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SyntheticDb, open_db, translator_sas, write_scene
from test_start_state_encodings import sas_operators

import pickplan
from pickplan.encodings.pddl import PddlFiles
from pickplan.encodings.sas import joint_sas
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.portfolio import run_planner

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


def pocket_db() -> SyntheticDb:
    """A 2 x 8 bottom layer: left reaches every cell, right only (0, 0) and (0, 1)."""
    dist = np.full((16, 16), 100)
    np.fill_diagonal(dist, 0)
    reach = {"right": np.zeros((2, 8, 1), bool), "left": np.ones((2, 8, 1), bool)}
    reach["right"][0, :2] = True
    return SyntheticDb(2, 8, 1, reach, dist)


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


@pytest.mark.parametrize("giver", HAND_OVERS)  # the joint encoding's first and second arm
@pytest.mark.parametrize("encoding,via,engine", ROUTES, ids=lambda v: v)
def test_a_part_no_arm_carries_alone_is_handed_over(tmp_path, giver, encoding, via, engine):
    plan = solved(corridor_scene(tmp_path, giver), encoding, via, engine)
    assert plan.makespan == 17
    pick, place, taker = HAND_OVERS[giver]
    relay = (0, 2, 0)
    assert phases(plan) == [
        *((giver, "pick", n, (0, pick, 0)) for n in (1, 2, 3)),
        *((giver, "drop", n, relay) for n in (1, 2, 3)),  # a drop away from its place: the relay
        *((taker, "pick", n, relay) for n in (1, 2, 3)),
        *((taker, "drop", n, (0, place, 0)) for n in (1, 2, 3)),
    ]


def pocket_scene(folder: Path, relays: str) -> Path:
    """a lies at (0, 0) below right's start, its place (1, 7) is left's start. Alone (relays: needed),
    left moves 8 to it once right has made way, picks it (3), moves 8 back, drops it (3): 22. Handed
    over (any), right picks it (3), moves to (0, 1) (1), drops it (3): 7, while left moves 6 to (1, 1);
    left moves onto (0, 1) as right leaves (step 8), picks it (3), moves 7, drops it (3): 21."""
    db = pocket_db()
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        relays=relays,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 7, 0)}],
        pieces=[{"name": "a", "pick_mm": db.xy(0, 0), "place_mm": db.xy(1, 7)}],
    )


@pytest.mark.parametrize("encoding,via,engine", ROUTES, ids=lambda v: v)
def test_a_relay_where_it_is_faster_than_carrying_alone(tmp_path, encoding, via, engine):
    alone = solved(pocket_scene(tmp_path / "needed", "needed"), encoding, via, engine)
    assert alone.makespan == 22 and {arm for arm, *_ in phases(alone)} == {"left"}
    relayed = solved(pocket_scene(tmp_path / "any", "any"), encoding, via, engine)
    assert relayed.makespan == 21
    assert [(arm, action, cell) for arm, action, n, cell in phases(relayed) if n == 1] == [
        ("right", "pick", (0, 0, 0)),
        ("right", "drop", (0, 1, 0)),
        ("left", "pick", (0, 1, 0)),
        ("left", "drop", (1, 7, 0)),
    ]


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


def open_any_scene(folder: Path, pieces) -> Path:
    """An open 2 x 4 cell where every part may be handed over (relays: any): both arms pick and place
    every part, so each may leave it for the other."""
    db = open_db(nx=2, ny=4)
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        swaps="allow",  # (a swap guard's operators split per value in the own grounding)
        relays="any",
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[{"name": n, "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)} for n, pick, place in pieces],
    )


def test_own_grounding_has_the_translators_actions_with_relays(tmp_path):
    """With relays too, pickplan's SAS task has exactly the ground actions of Fast Downward's translation
    of the rendered joint PDDL: relays one way (the corridor, with a part the left arm carries alone),
    both ways (every part handed over either way), and from a start with the part in the giver's hand."""
    corridor = corridor_scene(tmp_path / "corridor", "right")
    db = corridor_db()
    holding = write_scene(
        tmp_path / "holding.yaml",
        tmp_path / "corridor" / "db",
        mode=1,
        arms=[
            {"name": "right", "start_mm": db.xyz(0, 1, 0), "holding": "a"},
            {"name": "left", "start_mm": db.xyz(0, 4, 0)},
        ],
        pieces=[
            {"name": "a", "pick_mm": None, "place_mm": db.xy(0, 4)},
            {"name": "b", "pick_mm": db.xy(0, 4), "place_mm": db.xy(0, 3)},
        ],
    )
    both_ways = open_any_scene(tmp_path / "open", [("a", (0, 1), (1, 2)), ("b", (1, 1), (0, 2))])
    for path in (corridor, holding, both_ways):
        prepared = pickplan.prepare(path, encoding="joint")
        assert prepared.task.relays
        translated = translator_sas(prepared, tmp_path)
        ours = sas_operators(joint_sas(prepared.task, collisions="waypoints").text)
        assert any(op.startswith("second-relay-pick-rise ") for op in ours), path
        assert ours == sas_operators(translated), path


@pytest.mark.parametrize("encoding", ["joint", "substep"])
def test_a_part_is_never_left_for_an_arm_that_has_had_it(tmp_path, encoding):
    """The rendered task with another goal: a left at (0, 2) for left once right has had it is reached;
    a left there for right once both have had it is not (the planner proves it unsolvable)."""
    pddl = pickplan.prepare(open_any_scene(tmp_path, [("a", (0, 1), (1, 2))]), encoding=encoding).pddl

    def outcome(goal: str) -> pickplan.Outcome:
        problem = pddl.problem[: pddl.problem.index("(:goal")] + f"(:goal (and {goal})))\n"
        files = PddlFiles(encoding, lambda: pddl.domain, lambda: problem)
        return run_planner(files, [CONFIGS["fd:blind"]], 120, 2000, "files").outcome

    assert outcome("(not (may-receive right a)) (may-pick left a wp-0-2-0)") == pickplan.Outcome.SOLVED_OPTIMALLY
    for taker in ("right", "left"):
        goal = f"(not (may-receive right a)) (not (may-receive left a)) (may-pick {taker} a wp-0-2-0)"
        assert outcome(goal) == pickplan.Outcome.UNSOLVABLE, taker


def test_the_problems_state_relays_and_parks_in_facts_and_words(tmp_path):
    db = open_db()
    parks = parks_scene(
        tmp_path / "parks",
        [("a", (0, 1), (0, 3))],
        {"park_mm": db.xyz(0, 0, 0)},
        {"stopped": True, "park_mm": db.xyz(1, 0, 0)},
    )
    for encoding in ("joint", "substep"):
        problem = pickplan.prepare(corridor_scene(tmp_path, "right"), encoding=encoding).pddl.problem
        init, goal = problem[: problem.index("(:goal")], problem[problem.index("(:goal") :]
        assert "(target a wp-0-4-0)   ; pick (200, -100), place (200, 300); carried by right then left\n" in init
        assert "\n    (hands-over a right left)\n" in init and "\n    (relay right left wp-0-2-0)\n" in init
        assert "\n    (vacant wp-0-2-0)\n" in init and "may-pick" not in init and "(delivered a)" in goal
        parked = pickplan.prepare(parks, encoding=encoding).pddl.problem
        assert "(empty left)   ; (300, 200, 180); out of service; ends at its park (300, -100, 180)\n" in parked
        assert "\n    (at right wp-0-0-0)   ; ends at its park\n    (at left wp-1-0-0)   ; ends at its park\n" in parked
        assert "(can-grip left " not in parked  # a stopped arm picks and drops nothing
    published = pickplan.prepare(parks, encoding="published").pddl.problem
    assert "\n    (at left x1 y0 z0)   ; ends at its park\n" in published[published.index("(:goal") :]


def test_the_published_encoding_has_no_relays(tmp_path):
    with pytest.raises(pickplan.InputError, match=r"^--encoding published: the published design has no relays; a "):
        pickplan.prepare(corridor_scene(tmp_path, "right"), encoding="published")


def test_tours_and_allocations_of_the_own_grounding_take_no_relays(tmp_path):
    task = pickplan.prepare(corridor_scene(tmp_path, "right")).task
    with pytest.raises(ValueError, match="no part handed over"):
        joint_sas(task, "flags", pickers={"a": 0})
    with pytest.raises(ValueError, match="no part handed over"):
        joint_sas(task, "areas", follow=[("stay", None, 4)])
