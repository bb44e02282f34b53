"""Every implementation of the step model on every case of the table (cases.py): the PDDL
encodings through Fast Downward's translator, pickplan's own grounding in each collision form,
pickplan's own searches, the task compiler and the exhaustive reference search give the
case's hand-worked optimum (or prove that no plan exists). The validator's side of the
table is test_validator_rules.py."""

from __future__ import annotations

import pytest

from conformance.cases import CASES, RULES
from conformance.implementations import IMPLEMENTATIONS

# (case, implementation) pairs that take more than about 2 s
SLOW = {
    (case, "published-files")
    for case in (
        "mode-3-vertical",
        "mode-4-space-diagonal",
        "table-point-unreachable-tolerated",
        "carrier-reaches-both",
    )
}

PARAMS = [
    pytest.param(case.name, name, id=f"{case.name}[{name}]", marks=[pytest.mark.slow] * ((case.name, name) in SLOW))
    for case in CASES
    for name in IMPLEMENTATIONS
]


@pytest.mark.parametrize("case_name,implementation", PARAMS)
def test_case(bench, case_name, implementation):
    IMPLEMENTATIONS[implementation].run(bench(case_name))


def test_every_rule_has_a_case_with_a_plan_and_a_plan_that_breaks_it():
    """Each rule has a case with a plan of its optimum and a hand-made plan that breaks it."""
    for rule in RULES:
        cases = [c for c in CASES if c.rule == rule]
        assert any(c.optimum is not None for c in cases), rule
        assert any(c.violations for c in cases), rule
