"""The validator against the table: each case's hand-made plan of the stated optimum is
accepted, and each hand-made plan that breaks the case's rule is rejected with that rule's
name (pickplan.ValidationError.rule) at the step where it breaks it; by pickplan.check
("validator") and by `pickplan validate --json` ("validate-cli").

Test ids: CASE/PLAN[VALIDATOR], PLAN "witness" for the plan of the optimum, else the name of
the violation in cases.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import pickplan
from conformance.bench import Loaded, plan_json, steps
from conformance.cases import CASES, Violation
from pickplan.cli import main


def _check(loaded: Loaded, plan: dict, folder: Path, capsys) -> tuple[str, int, str | None] | None:
    """pickplan.check: None for a valid plan, else the (rule, step, arm) it names."""
    try:
        pickplan.check(pickplan.Plan.model_validate(plan), loaded.scene, loaded.db)
    except pickplan.ValidationError as err:
        return err.rule, err.step, err.arm
    return None


def _cli(loaded: Loaded, plan: dict, folder: Path, capsys) -> tuple[str, int, str | None] | None:
    """`pickplan validate PLAN --scene SCENE --json`: the same from its report and exit code."""
    path = folder / "plan.json"
    path.write_text(json.dumps(plan))
    capsys.readouterr()
    code = main(["validate", str(path), "--scene", str(loaded.path), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == (0 if report["ok"] else 2), (code, report)
    if report["ok"]:
        assert report["makespan"] == plan["makespan"]
        return None
    return report["rule"], report["step"], report["arm"]


VALIDATORS = {"validator": _check, "validate-cli": _cli}

WITNESSES = [
    pytest.param(c.name, v, id=f"{c.name}/witness[{v}]") for c in CASES if c.witness is not None for v in VALIDATORS
]
VIOLATIONS = [
    pytest.param(c.name, violation, v, id=f"{c.name}/{violation.name}[{v}]")
    for c in CASES
    for violation in c.violations
    for v in VALIDATORS
]


def test_every_case_gives_the_validator_a_plan():
    """A case with no plan of the optimum (none exists) has a plan that breaks its rule."""
    assert all(c.witness is not None or c.violations for c in CASES)


@pytest.mark.parametrize("name,validator", WITNESSES)
def test_plan_of_the_optimum_is_valid(bench, name, validator, tmp_path, capsys):
    loaded = bench(name)
    plan = plan_json(loaded, steps(loaded.case, loaded.case.witness))
    assert plan["makespan"] == loaded.case.optimum, "the hand-made plan is as long as the stated optimum"
    assert VALIDATORS[validator](loaded, plan, tmp_path, capsys) is None


@pytest.mark.parametrize("name,violation,validator", VIOLATIONS)
def test_broken_plan_is_rejected_with_its_rule(bench, name, violation: Violation, validator, tmp_path, capsys):
    loaded = bench(name)
    written = bench(violation.made_for) if violation.made_for else loaded  # the start it is written from
    plan = plan_json(written, steps(written.case, violation.program))
    found = VALIDATORS[validator](loaded, plan, tmp_path, capsys)
    assert found is not None, "accepted"
    rule, step, arm = found
    assert (rule, step) == (violation.rule, violation.step), found
    if violation.arm is not None:
        assert arm == violation.arm, found
