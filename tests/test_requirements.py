"""Every domain declares exactly the PDDL requirements it uses, and where no swap must be kept from a
pair of waypoints the joint and substep domains are plain STRIPS with types: pyperplan, a planner
without negative preconditions, solves their tasks through unified-planning."""

from __future__ import annotations

from pathlib import Path

import pytest
from conformance.bench import load_case
from conformance.cases import BY_NAME

import pickplan
from pickplan.api import import_plan
from pickplan.encodings.pddl import reference_domains
from pickplan.encodings.replay import plan_text
from pickplan.encodings.up_build import _sexp


def words(tree) -> set[str]:
    return set().union(*(words(t) for t in tree)) if isinstance(tree, list) else {tree}


def used(domain: str) -> set[str]:
    """The requirements a domain's preconditions need."""
    actions = [s for s in _sexp(domain)[2:] if s[0] == ":action"]
    conditions = words([dict(zip(a[2::2], a[3::2]))[":precondition"] for a in actions])
    needs = {"not": ":negative-preconditions", "=": ":equality", "exists": ":existential-preconditions"}
    return {":strips", ":typing"} | {need for word, need in needs.items() if word in conditions}


@pytest.mark.parametrize("relative,text", sorted(reference_domains().items()), ids=lambda v: v[:40])
def test_domain_declares_what_it_uses(relative, text):
    (requirements,) = (s[1:] for s in _sexp(text)[2:] if s[0] == ":requirements")
    assert set(requirements) == used(text)
    if relative.endswith("no_swaps.pddl") and not relative.startswith("factored"):
        assert set(requirements) == {":strips", ":typing"}


@pytest.mark.parametrize("encoding", ["joint", "substep"])
@pytest.mark.parametrize(
    "case",
    ["place-where-a-part-lay", "handed-over-through-the-one-relay-cell"],  # (relays: may-receive)
)
def test_pyperplan_solves_the_task(tmp_path, case, encoding):
    """pyperplan (through UP's OneshotPlanner) plans the task; its plan, imported, is a valid plan at
    least as long as the case's optimum."""
    from unified_planning.shortcuts import OneshotPlanner

    loaded = load_case(BY_NAME[case], tmp_path)
    prepared = pickplan.prepare(loaded.scene, loaded.db, encoding)
    assert ":negative-preconditions" not in prepared.pddl.domain
    with OneshotPlanner(name="pyperplan") as planner:
        result = planner.solve(prepared.pddl.up_problem)
    assert result.plan is not None, result.status
    actions = [f"({' '.join([a.action.name, *map(str, a.actual_parameters)])})" for a in result.plan.actions]
    Path(tmp_path / "pyperplan.plan").write_text(plan_text(actions))
    plan = import_plan(tmp_path / "pyperplan.plan", prepared)
    assert plan.makespan >= loaded.case.optimum
