"""The UP Problem built with UP's API (pickplan.encodings.up_build) is the one UP's reader makes of
the rendered PDDL: the same objects, initial state, goal and actions, on cases with swap guards,
parts handed over, a pick under way and parks; and a planner reached through UP solves it."""

from __future__ import annotations

import re

import pytest
from conformance.bench import load_case
from conformance.cases import BY_NAME

import pickplan
from pickplan.encodings.up_build import UP_BUILT

CASES = (
    "swap-forbidden",
    "handed-over-through-the-one-relay-cell",
    "pick-under-way-finishes-first",
    "arms-end-at-their-parks",
)


def conjuncts(node) -> set[str]:
    if node.is_and():
        return set().union(*(conjuncts(a) for a in node.args))
    return {str(node)}


def summary(problem) -> dict:
    """Everything that makes the task, order-free."""
    return {
        "objects": {(o.name, o.type.name) for o in problem.all_objects},
        "init": {str(k) for k, v in problem.explicit_initial_values.items() if v.is_true()},
        "goal": set().union(*(conjuncts(g) for g in problem.goals)),
        "actions": {
            a.name: (
                [(p.name, p.type.name) for p in a.parameters],
                set().union(*(conjuncts(c) for c in a.preconditions)),
                {str(e) for e in a.effects},
            )
            for a in problem.actions
        },
    }


@pytest.mark.parametrize("encoding", UP_BUILT)
@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=[pytest.mark.slow] * (c != CASES[0])) for c in CASES],  # UP's reader: 3-5 s a case
)
def test_built_problem_is_the_parsed_one(tmp_path, case, encoding):
    from unified_planning.io import PDDLReader

    loaded = load_case(BY_NAME[case], tmp_path)
    pddl = pickplan.prepare(loaded.scene, loaded.db, encoding).pddl
    built, parsed = summary(pddl.up_problem), summary(PDDLReader().parse_problem_string(pddl.domain, pddl.problem))
    assert built["actions"] == parsed["actions"]
    assert {k: built[k] for k in ("objects", "init", "goal")} == {k: parsed[k] for k in ("objects", "init", "goal")}
    assert len(built["init"]) > 20


def test_up_route_solves_the_built_problem(tmp_path):
    """Fast Downward through UP on the built Problem proves the case's optimum."""
    loaded = load_case(BY_NAME["swap-forbidden"], tmp_path)
    prepared = pickplan.prepare(loaded.scene, loaded.db, "factored")
    solution = pickplan.solve(prepared, engine="fd:blind", via="up")
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    assert solution.plan.makespan == loaded.case.optimum


@pytest.mark.parametrize("encoding", UP_BUILT)
def test_every_fact_names_declared_objects(tmp_path, encoding):
    """On the computed YuMi cell in mode 4 (waypoints no arm reaches, between others): the problem's
    facts name only the objects it declares, so the built Problem has every fact of the text."""
    import yaml
    from conftest import REPO

    fields = yaml.safe_load((REPO / "examples" / "yumi_2parts.yaml").read_text()) | {"mode": 4}
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(fields))
    pddl = pickplan.prepare(tmp_path / "scene.yaml", encoding=encoding).pddl
    text = re.sub(r";[^\n]*", "", pddl.problem)
    objects = set(text[text.index("(:objects") : text.index("(:init")].split()) - {"-", "(:objects", ")"}
    named = {w for fact in re.findall(r"\(([^()]*)\)", text[text.index("(:init") :]) for w in fact.split()[1:]}
    assert named <= objects, sorted(named - objects)[:5]
    assert len(pddl.up_problem.explicit_initial_values) == len(
        re.findall(r"\([^()]*\)", text[text.index("(:init") : text.index("(:goal")])
    )
