"""The factored encoding: Fast Downward's translator grounds it into pickplan's own SAS task (collisions
as axioms), its optimal plans are as long as the joint encoding's, and its plans come back through
pickplan import. The step model's rules on every case: tests/conformance (factored-files, factored-symk)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from conftest import REPO, translator_sas

import pickplan
from pickplan.cli import main
from pickplan.encodings.sas import joint_sas
from pickplan.plan.validate import load_plan

PUBLISHED = yaml.safe_load((REPO / "examples" / "published_10parts.yaml").read_text())
YUMI = yaml.safe_load((REPO / "examples" / "yumi_2parts.yaml").read_text())


def scene_file(folder: Path, base: dict, mode: int, parts: int) -> Path:
    path = folder / f"mode{mode}-{parts}.yaml"
    path.write_text(yaml.safe_dump(base | {"mode": mode, "pieces": base["pieces"][:parts]}))
    return path


def operators(sas_text: str) -> list[str]:
    return sorted(block.split("\n", 1)[0] for block in sas_text.split("begin_operator\n")[1:])


@pytest.mark.parametrize("base,mode", [(YUMI, 4), (PUBLISHED, 2)], ids=["yumi-mode4", "published-mode2"])
def test_translator_grounds_the_own_grounding(tmp_path, base, mode):
    """The translator's operators are those of pickplan's own grounding with collisions as axioms
    (whose second-arm operators name "clear" and the first arm), swap guards included, and its
    derived variables those rules' (blocked t)."""
    prepared = pickplan.prepare(scene_file(tmp_path, base, mode, 2), encoding="factored")
    first, second = (a.name for a in prepared.task.arms)
    translated = translator_sas(prepared, tmp_path)
    own = joint_sas(prepared.task, collisions="axioms")
    renamed = [re.sub(rf"^(second-\S+) {first} clear ", r"\1 ", op) for op in operators(own.text)]
    assert sorted(renamed) == operators(translated)
    assert len(renamed) == own.n_operators > 400
    guarded = bool(prepared.task.swap_guards())
    assert guarded == (mode == 4)  # the computed YuMi cell has pairs where a swap could end in mode 4
    assert any(op.startswith("second-escape") for op in renamed) == guarded
    # the translator derives each (blocked t) and, for the preconditions that need it false, its negation
    derived = len(re.findall(r"^begin_variable\n\S+\n0\n", translated, re.M))
    assert derived == 2 * own.text.count("\n0\n2\nAtom blocked(")


@pytest.mark.slow
@pytest.mark.parametrize(
    "base,mode", [(PUBLISHED, 1), (PUBLISHED, 2), (YUMI, 2)], ids=["published-mode1", "published-mode2", "yumi-mode2"]
)
def test_optimum_is_the_joint_encodings(tmp_path, base, mode):
    """SymK through the rendered files of each encoding proves the same makespan (2 parts)."""
    scene = scene_file(tmp_path, base, mode, 2)
    makespans = {encoding: optimum(scene, encoding, "files") for encoding in ("joint", "factored")}
    assert makespans["factored"] == makespans["joint"]


@pytest.mark.slow
@pytest.mark.parametrize("base", [PUBLISHED, YUMI], ids=["published", "yumi"])
def test_optimum_in_mode_4_is_the_joint_encodings(tmp_path, base):
    """Mode 4 (on the computed YuMi cell swaps must be guarded): the factored files against the joint
    encoding's own grounding, its translator's task (the joint files take minutes to translate here)."""
    scene = scene_file(tmp_path, base, 4, 2)
    assert optimum(scene, "factored", "files") == optimum(scene, "joint", "sas")


def optimum(scene: Path, encoding: str, via: str) -> int:
    solution = pickplan.solve(pickplan.prepare(scene, encoding=encoding), engine="symk:bd", via=via)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-2000:]
    pickplan.check(solution.plan, pickplan.load_scene(scene), solution.task.database)
    return solution.plan.makespan


def test_plan_comes_back_through_import(tmp_path):
    """Fast Downward's plan of the factored files, imported, is the plan pickplan made of it."""
    scene = scene_file(tmp_path, PUBLISHED, 2, 2)
    out = tmp_path / "solved"
    assert main(["solve", str(scene), "--engine", "fd:lama-first", "--encoding", "factored", "-o", str(out)]) == 0
    plan_file = out / "plan.pddl.txt"
    assert "second-" in plan_file.read_text() and " clear " not in plan_file.read_text()
    args = ["import", str(plan_file), "--scene", str(scene), "--encoding", "factored", "-o", str(tmp_path / "back")]
    assert main(args) == 0
    back, ours = load_plan(tmp_path / "back" / "plan.json"), load_plan(out / "plan.json")
    assert back.frames == ours.frames and back.makespan == ours.makespan
