"""More than two arms: the lower bound, prioritized planning of the arms in turn and the three
planners against the exhaustive reference search, on small random cells of three and four arms."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import yaml

import pickplan
from pickplan.database.model import ArmData, Database, Grid
from pickplan.database.npz import save_npz
from pickplan.planners import bounds
from tests.reference.exhaustive import optimal_makespan


def arms_database(rng: np.random.Generator, nx: int, ny: int, n_arms: int, p_reach=0.8, p_free=0.8) -> Database:
    """A one-layer grid (100 mm apart, table at Z=110, the layer at Z=180) with n_arms arms, each
    reaching a random share of the waypoints; each pair's distances random: free (60-99 mm) or
    too close (below 50 mm)."""
    grid = Grid(200.0 + 100 * np.arange(nx), -100.0 + 100 * np.arange(ny), np.array([180.0]), 110.0)
    arms = {}
    for n in range(n_arms):
        reach = rng.random((nx, ny, 1)) < p_reach
        q = np.where(reach[..., None], rng.uniform(-1, 1, (nx, ny, 1, 6)), 0.0)
        arms[f"a{n}"] = ArmData(
            f"a{n}", tuple(f"j{k}" for k in range(6)), reach, q, reach[:, :, 0], q[:, :, 0],
            "synthetic", "none", np.full(6, -3.0), np.full(6, 3.0), np.full(6, 2.0),
        )  # fmt: skip
    cells = nx * ny
    distances = {}
    for a, b in itertools.combinations(arms, 2):
        far = rng.random((cells, cells)) < p_free
        d = np.where(far, 60 + rng.integers(0, 40, (cells, cells)), rng.integers(0, 50, (cells, cells))).astype(float)
        np.fill_diagonal(d, 0)
        distances[(a, b)] = d
    return Database(grid, arms, distances, "synthetic")


def scene_file(folder: Path, db: Database, starts: list, pieces: list, mode: int = 2) -> Path:
    """The database and a scene on it: the arms at their start cells (i, j), pieces as (pick, place) cells."""
    folder.mkdir(parents=True, exist_ok=True)
    save_npz(db, folder / "db.npz", "synthetic")

    def mm(i, j):
        return [float(db.grid.xs_mm[i]), float(db.grid.ys_mm[j])]

    scene = {
        "schema": "pickplan.scene/1",
        "database": {"kind": "file", "path": "db.npz"},
        "min_distance_mm": 50,
        "mode": mode,
        "swaps": "forbid",
        "step_duration_s": 0.5,
        "arms": [{"name": a, "start_mm": [*mm(*c), 180.0]} for a, c in zip(db.arms, starts)],
        "pieces": [{"name": f"p{n}", "pick_mm": mm(*a), "place_mm": mm(*b)} for n, (a, b) in enumerate(pieces)],
    }
    path = folder / "scene.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return path


def random_scene(folder: Path, db: Database, rng: np.random.Generator, parts: int) -> Path | None:
    """A scene with the arms at distinct waypoints they reach and the parts at distinct cells (None
    where the draw has an arm start where it does not reach)."""
    nx, ny, _ = db.grid.shape
    cells = [(i, j) for i in range(nx) for j in range(ny)]
    order = rng.permutation(len(cells))
    starts = [cells[k] for k in order[: len(db.arms)]]
    if not all(db.arms[a].reach[i, j, 0] for a, (i, j) in zip(db.arms, starts)):
        return None
    ends = [cells[k] for k in order[len(db.arms) : len(db.arms) + 2 * parts]]
    return scene_file(folder, db, starts, list(zip(ends[::2], ends[1::2])))


def random_cases(tmp_path: Path, count: int, n_arms: int, parts: int, nx=3, ny=3, reference=True):
    """(prepared task, exhaustive optimum: with `reference`) of `count` valid random scenes."""
    cases = []
    for seed in itertools.count():
        if len(cases) == count:
            return cases
        rng = np.random.default_rng([n_arms, parts, seed])
        path = random_scene(tmp_path / f"s{seed}", arms_database(rng, nx, ny, n_arms), rng, parts)
        if path is None:
            continue
        try:
            prepared = pickplan.prepare(path)
        except pickplan.InputError:  # (arms that start in collision, a part no arm carries)
            continue
        optimum = optimal_makespan(prepared.scene, prepared.database, max_states=400_000) if reference else None
        cases.append((prepared, optimum))


def test_the_partition_bound_is_the_least_longest_tour_over_every_allocation(tmp_path):
    for prepared, _ in random_cases(tmp_path, 6, 3, 3, reference=False):
        task = prepared.task
        parts = list(task.pending)
        tours = [bounds.tour_steps(task, a, parts) for a in range(3)]
        least = min(
            max(tours[a][sum(1 << k for k, b in enumerate(arm_of) if b == a)] for a in range(3))
            for arm_of in itertools.product(range(3), repeat=len(parts))
        )
        found, arm_of = bounds.partition_bound(task)
        assert found == least
        mine = [sum(1 << k for k, b in enumerate(arm_of) if b == a) for a in range(3)]
        assert max(tours[a][mine[a]] for a in range(3)) == found  # (the allocation has it)


@pytest.mark.parametrize(
    "n_arms, parts, count, grid",
    [
        (3, 1, 4, (2, 3)),
        pytest.param(3, 2, 8, (3, 3), marks=pytest.mark.slow),
        pytest.param(4, 1, 6, (3, 3), marks=pytest.mark.slow),
    ],
)
def test_the_planners_against_the_exhaustive_search(tmp_path, n_arms, parts, count, grid):
    """optimal finds the exhaustive search's least makespan (or that none exists), fast and
    anytime a checked plan no shorter; the lower bound never above the optimum."""
    compared = 0
    for prepared, optimum in random_cases(tmp_path, count, n_arms, parts, *grid):
        assert optimum is None or prepared.lower_bound is None or prepared.lower_bound <= optimum
        solution = pickplan.solve(prepared, planner="optimal", time_limit=60)
        if optimum is None:
            assert solution.plan is None
            continue
        assert solution.plan is not None and solution.plan.makespan == optimum, prepared.scene.parts
        assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
        for planner in ("fast", "anytime"):
            plan = pickplan.solve(prepared, planner=planner, time_limit=30).plan
            assert plan is not None and plan.makespan >= optimum
        compared += 1
    assert compared >= count // 2  # guard: solvable cases were compared


def test_arms_that_never_meet_are_proven_by_the_plans_of_the_arms_in_turn(tmp_path):
    """Four arms, every pair apart everywhere, each part reached by one arm only: the arms in
    turn meet the lower bound (no planner process runs)."""
    rng = np.random.default_rng(4)
    db = arms_database(rng, 4, 4, 4, p_reach=1.0, p_free=1.0)
    quarter = {f"a{n}": (slice(2 * (n // 2), 2 * (n // 2) + 2), slice(2 * (n % 2), 2 * (n % 2) + 2)) for n in range(4)}
    for name, (rows, columns) in quarter.items():
        db.arms[name].reach[:] = False
        db.arms[name].reach[rows, columns] = True
        db.arms[name].table_reach[:] = db.arms[name].reach[:, :, 0]
    corners = [(0, 0), (0, 2), (2, 0), (2, 2)]  # each arm's quarter's; its part from the next cell up, then across
    path = scene_file(tmp_path, db, corners, [((i, j + 1), (i + 1, j + 1)) for i, j in corners])
    solution = pickplan.solve(pickplan.prepare(path), planner="optimal", time_limit=30)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert solution.plan.planner.strategy == "optimal-many-arms" and solution.plan.planner.engine == "prioritized"
    assert solution.plan.makespan == solution.plan.lower_bound
