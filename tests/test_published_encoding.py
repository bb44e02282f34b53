"""The published encoding (one action schema per pair of arm action kinds, x/y/z position
objects, negated static facts): the same optimal makespans as the joint encoding and the
exhaustive search, decoded into plans the validator accepts, parsed by UP's reader and by
Fast Downward's translator. Small synthetic cells only: it grounds slowly by design."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import open_db, random_db, write_scene
from test_optimality import compare, random_scene

import pickplan
from pickplan.encodings.pddl import choose_encoding, render_domain

pytestmark = pytest.mark.slow  # real planners on the published database, translator included


@pytest.mark.parametrize("mode,kinds", [(1, 7), (2, 11), (3, 13), (4, 29)])
def test_one_schema_per_pair_of_kinds(mode, kinds):
    """moves of the mode + stay + pick + drop for each arm; every pair but stay + stay."""
    domain = render_domain("published", mode)
    assert domain.count("(:action ") == kinds * kinds - 1
    assert "(not (collision ?a1 ?a2" in domain and "(not (unreachable ?a1" in domain


# (seed, mode, layers, pieces): swaps allowed, so no pair is swap-capable and the
# published encoding (which has no swap check) applies. Mode 4 is left out: its 840
# schemas cost the translator about 15 s of CPU even on a 2 x 2 x 2 grid (docs/performance.md).
CASES = [(2, 1, 1, 2), (1, 2, 1, 2), (3, 3, 2, 1)]


@pytest.mark.parametrize("seed,mode,layers,pieces", CASES)
def test_same_optimum_as_joint_and_exhaustive_search(tmp_path, seed, mode, layers, pieces):
    rng = np.random.default_rng(seed)
    db = random_db(rng, nx=2, ny=3 if layers > 1 else 4, nz=layers)
    scene = random_scene(tmp_path, rng, db, mode, pieces, swaps="allow")
    published = compare(scene, "published", "files")  # asserts: proven optimal = exhaustive, plan validated
    assert published is not None
    assert compare(scene, "joint") == published


def test_swaps_forbidden_where_none_can_happen(tmp_path):
    """swaps: forbid on a cell where collisions are one-sided, so no swap can end anywhere."""
    rng = np.random.default_rng(11)
    db = random_db(rng, nx=2, ny=4, nz=1)
    free = db.dist >= 50
    db.dist[free & free.T & (np.arange(8)[:, None] < np.arange(8)[None, :])] = 10
    scene = random_scene(tmp_path, rng, db, 2, 2)
    # blind A*: Fast Downward's own search, which also reports its expansions
    solution = pickplan.solve(scene, encoding="published", via="files", engine="fd:blind", time_limit=300)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert solution.plan.makespan == compare(scene, "joint")  # joint == exhaustive search
    stats = solution.search.stats  # what benchmarks/compare.py reports
    assert stats["ground_actions"] > 1000 and stats["expanded"] > 0
    assert 0 < stats["translate_cpu_s"] and 0 < stats["translate_s"] < solution.search.time_s
    assert stats["translator_peak_mb"] > 0 and stats["search_peak_mb"] > 0


def two_part_open_scene(tmp_path):
    db = open_db(nx=2, ny=4)
    folder = db.write(tmp_path / "db")
    return write_scene(
        tmp_path / "s.yaml",
        folder,
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 1)},
            {"name": "b", "pick_mm": db.xy(1, 2), "place_mm": db.xy(0, 3)},
        ],
        swaps="allow",
    )


def test_through_up_and_plan_decoded(tmp_path):
    """Route up: UP's reader parses the files and its engine solves them; the plan's frames
    show all three phases of each pick and drop."""
    scene = two_part_open_scene(tmp_path)
    solution = pickplan.solve(scene, encoding="published", via="up", time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    names = {a.name for a in solution.pddl.up_problem.actions}
    assert {"front_pick", "pick_drop", "stay_left", "drop_stay"} <= names
    assert "stay_stay" not in names
    plan = solution.plan
    phases = [
        (f.arms[arm].action, f.arms[arm].phase, f.arms[arm].part) for f in plan.frames for arm in ("right", "left")
    ]
    for piece in ("a", "b"):
        for action in ("pick", "drop"):
            assert [p for act, p, pc in phases if act == action and pc == piece] == [1, 2, 3]
    assert plan.makespan == compare(scene, "joint")


def test_refused_where_it_does_not_apply(tmp_path):
    rng = np.random.default_rng(4)
    db = random_db(rng, nx=2, ny=4, nz=1)
    task = pickplan.prepare(random_scene(tmp_path, rng, db, 2, 1, swaps="forbid"), encoding="substep").task
    assert any(m.any() for m in task.clear_unless_swap.values())
    with pytest.raises(pickplan.InputError, match="'published' has no swap check"):
        choose_encoding(task, "published")
    three = dataclasses.replace(task, arms=(*task.arms, task.arms[0]))
    with pytest.raises(pickplan.InputError, match="needs exactly two arms \\(the scene has 3\\)"):
        choose_encoding(three, "published")
    with pytest.raises(pickplan.InputError, match="grounds only the joint"):
        pickplan.solve(two_part_open_scene(tmp_path), encoding="published", via="sas")
