"""The published optimal makespans (Mateu-Gomez et al., Technologies 2024) on the
published YuMi database and the published instance: arm starts and the parts'
pick/place positions from the authors' PDDL task files (first N parts of ten)."""

from __future__ import annotations

import pytest
from conftest import write_scene

import pickplan

ARMS = [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [600, -150, 180]}]
PARTS = [
    ((300, -250), (400, 450)),
    ((300, 250), (400, -450)),
    ((600, -50), (200, 350)),
    ((600, 50), (200, -350)),
    ((200, 450), (500, -250)),
    ((200, -450), (500, 250)),
    ((600, 350), (300, -150)),
    ((600, -350), (300, 150)),
    ((400, -250), (500, 450)),
    ((400, 250), (300, -350)),
]

# (mode, parts) -> published optimal makespan (steps). Modes 2-3 are not published;
# their values come from an exhaustive search over the same model written outside the
# repository (docs/performance.md, "The published instance"), and pickplan proves the same optima.
PUBLISHED = {(1, 2): 28, (4, 2): 24, (1, 4): 46, (4, 4): 35}
EXHAUSTIVE = {(2, 2): 25, (3, 2): 25, (2, 4): 37}


def published_scene(tmp_path, seed_db, mode, n):
    pieces = [{"name": f"p{i + 1}", "pick_mm": list(a), "place_mm": list(b)} for i, (a, b) in enumerate(PARTS[:n])]
    return write_scene(tmp_path / f"m{mode}-{n}.yaml", seed_db, mode=mode, arms=ARMS, pieces=pieces)


@pytest.mark.parametrize("mode,parts", sorted({**PUBLISHED, **EXHAUSTIVE}))
def test_published_makespans(tmp_path, seed_db, mode, parts):
    solution = pickplan.solve(published_scene(tmp_path, seed_db, mode, parts), planner="optimal")
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert solution.plan.makespan == {**PUBLISHED, **EXHAUSTIVE}[(mode, parts)]
    assert 0 < solution.plan.lower_bound <= solution.plan.makespan


def test_published_table_point_warning(tmp_path, seed_db):
    """Part 3 goes to X=200, Y=350, whose table point the left arm cannot reach:
    allowed with a warning (the published makespans ignore it), refused when strict."""
    scene = published_scene(tmp_path, seed_db, 1, 4)
    assert any("[200.0, 350.0]" in w for w in pickplan.prepare(scene).task.warnings)
    strict = pickplan.load_scene(scene).model_copy(update={"strict_table_reach": True})
    with pytest.raises(pickplan.InputError, match=r"pieces\[2\].place_mm"):
        pickplan.prepare(strict)
