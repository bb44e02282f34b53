"""The published methods (--engine bfs, --engine vi: pickplan.planners.joint_space) prove the
same least makespans as --planner optimal and the exhaustive reference search, on the published
instance in modes 1-2 and on every conformance case they take, with plans that validate; bfs
counts at most the states vi enumerates, and all of them where no plan exists."""

from __future__ import annotations

import pytest
import yaml
from conformance.bench import load_case
from conformance.cases import CASES
from reference.exhaustive import optimal_makespan
from test_published import PARTS

import pickplan
from pickplan.planners import joint_space
from pickplan.planners.registry import STRATEGIES
from pickplan.scene.scene import load_scene

EXAMPLE = "examples/yumi_2parts_published_db.yaml"


def published(tmp_path, mode: int, n: int):
    scene = yaml.safe_load(open(EXAMPLE))
    scene["mode"] = mode
    scene["pieces"] = [
        {"name": f"p{i + 1}", "pick_mm": list(a), "place_mm": list(b)} for i, (a, b) in enumerate(PARTS[:n])
    ]
    path = tmp_path / f"m{mode}-{n}.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def solve_both(prepared, scene, db) -> tuple:
    """bfs's and vi's solutions, each plan checked against the scene."""
    solutions = tuple(pickplan.solve(prepared, engine=engine) for engine in ("bfs", "vi"))
    for solution in solutions:
        if solution.plan is not None:
            pickplan.check(solution.plan, scene, db)
            assert solution.plan.planner.stats.model_extra["states"] == solution.search.stats["states"] > 0
    bfs, vi = solutions
    assert bfs.search.stats["states"] <= vi.search.stats["states"]
    return bfs, vi


@pytest.mark.parametrize("mode", [1, 2])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_published_instance(tmp_path, mode, n):
    path = published(tmp_path, mode, n)
    prepared = pickplan.prepare(path)
    bfs, vi = solve_both(prepared, prepared.scene, prepared.database)
    optimal = pickplan.solve(prepared, planner="optimal")
    assert optimal.outcome == bfs.outcome == vi.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert bfs.plan.makespan == vi.plan.makespan == optimal.plan.makespan
    assert bfs.search.stats["iterations"] == bfs.plan.makespan  # one frame per step
    assert vi.search.stats["iterations"] > vi.plan.makespan  # (the last sweep changes nothing)


@pytest.mark.parametrize("mode", [1, 2])
@pytest.mark.parametrize("n", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_published_instance_exhaustive(tmp_path, mode, n):
    """The exhaustive reference search's optimum (2 parts: about 10 s)."""
    path = published(tmp_path, mode, n)
    prepared = pickplan.prepare(path)
    bfs, vi = solve_both(prepared, prepared.scene, prepared.database)
    assert optimal_makespan(load_scene(path), prepared.database) == bfs.plan.makespan == vi.plan.makespan


@pytest.mark.parametrize("case", [c for c in CASES if c.rejects is None], ids=lambda c: c.name)
def test_conformance_cases(tmp_path, case):
    loaded = load_case(case, tmp_path)
    prepared = pickplan.prepare(loaded.scene, loaded.db)
    if prepared.lower_bound is None:
        pytest.skip("the lower bound proves that no plan exists before any engine runs")
    if not STRATEGIES["bfs"].needs(prepared):
        pytest.skip(f"bfs and vi plan {STRATEGIES['bfs'].needs.__doc__} only")
    bfs, vi = solve_both(prepared, loaded.scene, loaded.db)
    if case.optimum is None:
        assert bfs.outcome == vi.outcome == pickplan.Outcome.UNSOLVABLE
        assert bfs.search.stats["states"] == vi.search.stats["states"]  # both searched every reachable state
    else:
        assert bfs.outcome == vi.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
        assert bfs.plan.makespan == vi.plan.makespan == case.optimum


def test_refusals(tmp_path, monkeypatch):
    """More joint states than MAX_STATES, or parts handed over: one line each, naming the engine."""
    prepared = pickplan.prepare(published(tmp_path, 2, 2))
    for engine in ("bfs", "vi"):
        monkeypatch.setitem(joint_space.MAX_STATES, engine, 100)
        with pytest.raises(pickplan.InputError, match=rf"^--engine {engine}: the task has more than 100 reachable"):
            pickplan.solve(prepared, engine=engine)
    relayed = next(c for c in CASES if c.name == "handed-over-through-the-one-relay-cell")
    loaded = load_case(relayed, tmp_path / "relayed")
    for engine in ("bfs", "vi"):
        with pytest.raises(pickplan.InputError, match=rf"^--engine {engine}: plans two arms .*none handed over only$"):
            pickplan.solve(pickplan.prepare(loaded.scene, loaded.db), engine=engine)
