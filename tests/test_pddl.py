"""Generated PDDL: deterministic, readable, parsed by UP's reader and by the
bundled Fast Downward translator; the checked-in reference domains are fresh."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest
from conftest import REPO, translator_sas, write_scene

import pickplan
from pickplan.encodings import ENCODINGS
from pickplan.encodings.pddl import reference_domains


@pytest.fixture(
    scope="module",
    params=[(1, "substep"), (2, "substep"), (3, "substep"), (2, "joint"), (4, "joint")],
    ids=lambda p: f"mode{p[0]}-{p[1]}",
)
def rendered(request, seed_db, tmp_path_factory):
    mode, encoding = request.param
    tmp = tmp_path_factory.mktemp(f"mode{mode}")
    scene = write_scene(
        tmp / "s.yaml",
        seed_db,
        mode=mode,
        pieces=[
            {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
            {"name": "p2", "pick_mm": [500, 50], "place_mm": [300, -350]},
        ],
    )
    return mode, scene, pickplan.prepare(scene, encoding=encoding).pddl


def test_rendering_is_byte_identical(rendered):
    _, scene, pddl = rendered
    again = pickplan.prepare(scene, encoding=pddl.encoding).pddl
    assert (again.domain, again.problem) == (pddl.domain, pddl.problem)


def test_texts_are_rendered_when_first_read(rendered):
    """render() checks the encoding and the names at once; each text is rendered on its first read, once."""
    _, scene, pddl = rendered
    task = pickplan.prepare(scene, encoding=pddl.encoding).task
    fresh = pickplan.render(task, pddl.encoding)
    assert "domain" not in vars(fresh) and "problem" not in vars(fresh)
    assert fresh.problem == pddl.problem and "domain" not in vars(fresh)
    assert fresh.problem is fresh.problem and fresh.domain == pddl.domain
    with pytest.raises(pickplan.InputError, match="'joint' needs exactly two arms"):
        pickplan.render(dataclasses.replace(task, arms=task.arms[:1]), "joint")


def test_blocks_are_named(rendered):
    mode, _, pddl = rendered
    for heading in (
        f";; --- navigation mode {mode}:",
        ";; --- arm right:",
        "reachable waypoints",
        "collision-free waypoint pairs",
        ";; --- parts at the start ---",
        ";; --- waypoint coordinates",
    ):
        assert heading in pddl.problem
    first_block = {"substep": ";; ===== 1. choose", "joint": ";; ===== 1. the first arm"}[pddl.encoding]
    assert first_block in pddl.domain
    assert pddl.problem.count("\n") > 100  # one fact group per line, not one huge line


@pytest.mark.slow
def test_up_reader_parses(rendered):
    mode, _, pddl = rendered
    problem = pddl.up_problem
    names = {a.name for a in problem.actions}
    expected = {
        "substep": {"move", "stay", "pick-descend", "drop-rise", "check", "commit-move"},
        "joint": {"first-move", "second-stay", "first-pick-descend", "second-drop-rise"},
    }[pddl.encoding]
    assert expected <= names
    assert len(problem.goals) == 1
    assert {o.name for o in problem.all_objects} >= {"right", "left", "p1", "p2", "wp-0-1-0"}


@pytest.mark.slow
def test_translator_parses(rendered, tmp_path):
    _, _, pddl = rendered
    (tmp_path / "d.pddl").write_text(pddl.domain)
    (tmp_path / "p.pddl").write_text(pddl.problem)
    proc = subprocess.run(
        [sys.executable, "-m", "fast_downward.translate", "d.pddl", "p.pddl", "--sas-file", "out.sas"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Translator operators:" in proc.stdout
    assert (tmp_path / "out.sas").stat().st_size > 0


@pytest.mark.parametrize("encoding", ["substep", "joint"])  # "published" has a domain per mode by design
def test_mode_changes_only_neighbour_facts(seed_db, tmp_path, encoding):
    texts = {}
    for mode in (1, 2):
        scene = write_scene(tmp_path / f"s{mode}.yaml", seed_db, mode=mode)
        texts[mode] = pickplan.prepare(scene, encoding=encoding).pddl
    assert texts[1].domain == texts[2].domain
    n1 = texts[1].problem.count("(neighbour ")
    n2 = texts[2].problem.count("(neighbour ")
    assert 0 < n1 < n2


@pytest.mark.parametrize("relative,text", sorted(reference_domains().items()), ids=lambda v: v[:40])
def test_reference_domains_are_fresh(relative, text):
    checked_in = (REPO / "domains" / relative).read_text()
    assert checked_in == text, "run: pickplan domains -o domains"


@pytest.mark.slow
@pytest.mark.parametrize("mode", [1, 2])
def test_own_grounding_has_the_translators_actions(seed_db, tmp_path, mode):
    """pickplan's SAS task (route sas) has exactly the ground actions Fast Downward's
    translator finds for the rendered joint PDDL."""
    from pickplan.encodings.sas import joint_sas

    scene = write_scene(
        tmp_path / "s.yaml",
        seed_db,
        mode=mode,
        pieces=[
            {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
            {"name": "p2", "pick_mm": [500, 50], "place_mm": [300, -350]},
        ],
    )
    prepared = pickplan.prepare(scene, encoding="joint")
    translated = translator_sas(prepared, tmp_path)

    def operators(sas_text):
        return sorted(block.split("\n", 1)[0] for block in sas_text.split("begin_operator\n")[1:])

    grounded = joint_sas(prepared.task, collisions="waypoints")
    ours = operators(grounded.text)
    assert grounded.n_operators == len(ours)
    assert len(ours) > 1000
    assert ours == operators(translated)


def test_every_template_folder_ships_in_the_wheel():
    """pyproject.toml lists each template folder as a package; a new encoding must be added there."""
    import tomllib

    packages = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    folders = {p.name for p in (REPO / "templates").iterdir() if p.is_dir() and p.name != "__pycache__"}
    assert {f"pickplan.templates.{f}" for f in folders} <= set(packages)
    assert set(ENCODINGS) <= folders
