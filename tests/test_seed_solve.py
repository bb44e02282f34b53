"""End to end on the published YuMi database, with the real Fast Downward and SymK: every
navigation mode with 2 parts; --planner optimal and fast; pickplan's own proof against Fast
Downward's and SymK's, the joint and substep encodings, and every route (sas, files, up)."""

from __future__ import annotations

import pytest
from conftest import write_scene

import pickplan

pytestmark = pytest.mark.slow  # real planners on the published database, translator included

PIECES = [
    {"name": "p1", "pick_mm": [400, -250], "place_mm": [300, -150]},
    {"name": "p2", "pick_mm": [500, 250], "place_mm": [300, 150]},
]
ARMS = [{"name": "right", "start_mm": [300, -350, 180]}, {"name": "left", "start_mm": [300, 350, 180]}]


@pytest.fixture(scope="module")
def optimal_by_mode(seed_db, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("seed")
    solutions = {}
    for mode in (1, 2, 3, 4):
        scene = write_scene(tmp / f"m{mode}.yaml", seed_db, mode=mode, arms=ARMS, pieces=PIECES)
        solutions[mode] = (scene, pickplan.solve(scene, planner="optimal"))
    return solutions


@pytest.mark.parametrize("mode", [1, 2, 3, 4])
def test_optimal_plan_per_mode(optimal_by_mode, mode):
    scene_path, solution = optimal_by_mode[mode]
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    plan = solution.plan
    assert plan.optimal and plan.mode == mode
    assert len(plan.frames) == plan.makespan + 1
    # the plan was checked inside solve(); check again from its JSON form, as a user would
    scene = pickplan.load_scene(scene_path)
    pickplan.check(pickplan.Plan.model_validate_json(plan.to_json()), scene, pickplan.load_database(scene.database))
    # every part picked and dropped, with three phases each
    for piece in ("p1", "p2"):
        phases = [(f.arms[a].action, f.arms[a].phase) for f in plan.frames for a in f.arms if f.arms[a].part == piece]
        assert phases == [("pick", 1), ("pick", 2), ("pick", 3), ("drop", 1), ("drop", 2), ("drop", 3)]


def test_richer_modes_are_never_slower(optimal_by_mode):
    makespans = [optimal_by_mode[m][1].plan.makespan for m in (1, 2, 3, 4)]
    assert makespans == sorted(makespans, reverse=True)
    assert makespans[0] > makespans[1]  # diagonals pay off on this scene


@pytest.mark.parametrize("mode", [1, 2, 4])
def test_own_grounding_matches_the_translator(optimal_by_mode, seed_db, tmp_path, mode):
    """The default (pickplan's own searches in numpy), Fast Downward's A* on pickplan's SAS
    grounding (allocation-fd) and SymK on Fast Downward's translation of the PDDL agree."""
    assert optimal_by_mode[mode][1].plan.planner.engine in ("allocation", "prioritized")  # (no planner process)
    scene = write_scene(tmp_path / f"m{mode}.yaml", seed_db, mode=mode, arms=ARMS, pieces=PIECES)
    for engine, via in (("allocation-fd", "auto"), ("symk:bd,symk:bd-pre", "files")):
        other = pickplan.solve(scene, engine=engine, via=via)
        assert other.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
        assert other.plan.makespan == optimal_by_mode[mode][1].plan.makespan
        assert other.plan.planner.strategy == engine


def test_encodings_agree(optimal_by_mode, seed_db, tmp_path):
    scene = write_scene(tmp_path / "m2.yaml", seed_db, mode=2, arms=ARMS, pieces=PIECES)
    substep = pickplan.solve(scene, planner="optimal", encoding="substep")
    assert substep.pddl.encoding == "substep"
    assert substep.plan.makespan == optimal_by_mode[2][1].plan.makespan


def test_up_route_agrees(optimal_by_mode, seed_db, tmp_path):
    scene = write_scene(tmp_path / "m1.yaml", seed_db, mode=1, arms=ARMS, pieces=PIECES)
    through_up = pickplan.solve(scene, engine="symk:bd", via="up")
    assert through_up.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert through_up.plan.makespan == optimal_by_mode[1][1].plan.makespan
    assert through_up.plan.planner.engine == "symk:bd (up)" and through_up.plan.planner.strategy == "symk:bd"


def test_fast_planner_gives_a_valid_plan(optimal_by_mode, seed_db, tmp_path):
    scene = write_scene(tmp_path / "m2.yaml", seed_db, mode=2, arms=ARMS, pieces=PIECES)
    fast = pickplan.solve(scene, planner="fast")
    assert fast.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
    assert "prioritized" in fast.search.engine + fast.search.config  # two arms: prioritized planning, not LAMA
    loaded = pickplan.load_scene(scene)
    pickplan.check(fast.plan, loaded, pickplan.load_database(loaded.database))
    assert fast.plan.makespan >= optimal_by_mode[2][1].plan.makespan
    # a few parts: proven by the bound, or by the allocation searches within fast's budget
    assert not fast.plan.optimal or fast.plan.makespan == optimal_by_mode[2][1].plan.makespan
    assert fast.plan.optimal or fast.plan.makespan > fast.plan.lower_bound


def test_time_limit(seed_db, tmp_path):
    # mode 4 over three layers grounds ~10^5 actions: far more than 2 s of work
    scene = write_scene(tmp_path / "m4.yaml", seed_db, mode=4, arms=ARMS, pieces=PIECES)
    solution = pickplan.solve(scene, engine="symk:bd,symk:bd-pre", time_limit=2, via="files")
    assert solution.outcome == pickplan.Outcome.TIMEOUT
    assert solution.plan is None
