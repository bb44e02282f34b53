"""plan.json's planner.stats on every route: ground actions, expansions and search time, each
search that ran, and plausible numbers (Fast Downward's own on its routes, the translator's or
pickplan's grounding's operators; the own searches' states expanded and generated)."""

from __future__ import annotations

import json
import re

import pytest
from conftest import translator_sas

import pickplan
from pickplan.cli import main
from pickplan.encodings.sas import joint_sas
from pickplan.plan.model import Plan, PlannerInfo
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.outcome import COUNTS

EXAMPLE = "examples/yumi_2parts_published_db.yaml"
OWN = ("allocation", "best-allocations", "bfs", "vi", "allocation-fd")


def solved(tmp_path, *options: str) -> Plan:
    """plan.json of `pickplan solve EXAMPLE OPTIONS`, read back as a Plan."""
    out = tmp_path / "out"
    assert main(["solve", EXAMPLE, "-o", str(out), *options]) == 0
    return Plan.model_validate_json((out / "plan.json").read_text())


def assert_counted(plan: Plan, last: str) -> None:
    """Every search counted, the plan's own (`last`) its ground actions too, and the totals those
    of the searches (a strategy may run others before: prioritized planning's plan to beat)."""
    stats = plan.planner.stats
    assert stats.searches and stats.searches[-1].search == last and stats.searches[-1].ground_actions > 0
    for s in stats.searches:
        assert s.expanded > 0 and s.generated >= s.expanded and s.search_s > 0, s
    assert stats.ground_actions == max(s.ground_actions or 0 for s in stats.searches)
    assert stats.expanded == sum(s.expanded for s in stats.searches)
    assert stats.search_s <= plan.planner.time_s + 1e-3  # (time_s: in ms)


@pytest.mark.slow  # (the translator: seconds; UP's parse: more)
def test_fast_downward_through_the_rendered_files(tmp_path):
    """--via files: the ground actions are the translator's operators (its SAS file's, made here again)."""
    plan = solved(tmp_path, "--engine", "fd:lama-first", "--via", "files")
    assert_counted(plan, "fd:lama-first (files)")
    prepared = pickplan.prepare(EXAMPLE)
    assert plan.planner.stats.ground_actions == translator_sas(prepared, tmp_path).count("begin_operator")


def test_fast_downward_on_pickplans_grounding(tmp_path):
    """--via sas: the ground actions are pickplan's own grounding's, in the form the search read."""
    plan = solved(tmp_path, "--engine", "fd:lama-first", "--via", "sas")
    assert_counted(plan, "fd:lama-first (sas)")
    prepared = pickplan.prepare(EXAMPLE)
    form = CONFIGS["fd:lama-first"].sas_collisions
    assert plan.planner.stats.ground_actions == joint_sas(prepared.task, form).n_operators


@pytest.mark.slow  # (the translator: seconds; UP's parse: more)
def test_fast_downward_through_unified_planning(tmp_path):
    """--via up: the translator's operators of the PDDL UP writes, the same task's as the rendered files'."""
    plan = solved(tmp_path, "--engine", "fd:lama-first", "--via", "up")
    assert_counted(plan, "fd:lama-first (up)")
    prepared = pickplan.prepare(EXAMPLE)
    assert plan.planner.stats.ground_actions == translator_sas(prepared, tmp_path).count("begin_operator")


@pytest.mark.slow  # (the translator: seconds; UP's parse: more)
def test_symbolic_search_counts_no_states(tmp_path):
    """SymK expands sets of states: its search time and the translator's operators, no state count."""
    plan = solved(tmp_path, "--engine", "symk:bd", "--via", "files")
    (search,) = plan.planner.stats.searches
    assert search.search == "symk:bd (files)" and search.ground_actions > 0 and search.search_s > 0
    assert search.expanded is None and plan.planner.stats.expanded is None


@pytest.mark.parametrize("engine", OWN)
def test_own_searches(tmp_path, engine):
    plan = solved(tmp_path, "--engine", engine)
    assert_counted(plan, engine)
    stats = plan.planner.stats
    own = stats.searches[-1]
    if engine == "vi":  # every reachable state expanded, each of its transitions generated
        assert own.expanded == stats.model_extra["states"] and own.generated == stats.model_extra["transitions"]
    elif engine != "allocation-fd":  # the last frame's states are not expanded
        assert own.expanded < stats.model_extra["states"]


def test_the_default_route_counts_its_search(tmp_path):
    """optimal on two arms: the allocation proof's search, the same arms' steps as bfs pairs."""
    plan = solved(tmp_path)
    assert plan.planner.engine == "allocation"
    assert_counted(plan, "allocation")
    assert plan.planner.stats.ground_actions == solved(tmp_path / "bfs", "--engine", "bfs").planner.stats.ground_actions


def test_a_route_that_counts_nothing_writes_a_valid_plan(tmp_path):
    """A plan whose planner reported no counts, or only counts of its own (the mapping takes any
    others), validates; its totals are null."""
    plan = solved(tmp_path)
    for stats in ({}, {"tours": [3, 4], "allocations tried": 2}):
        bare = plan.model_copy(update={"planner": PlannerInfo(engine="e", config="c", time_s=0.1, stats=stats)})
        path = tmp_path / "bare.json"
        path.write_text(bare.to_json())
        assert main(["validate", str(path), "--scene", EXAMPLE]) == 0
        read = json.loads(path.read_text())["planner"]["stats"]
        assert read == {key: None for key in COUNTS} | {"searches": []} | stats


def test_the_schema_shows_the_counts(capsys):
    assert main(["schema", "plan"]) == 0
    defs = json.loads(capsys.readouterr().out)["$defs"]
    assert set(COUNTS) <= set(defs["PlannerStats"]["properties"]) and "searches" in defs["PlannerStats"]["properties"]
    assert set(COUNTS) | {"search"} == set(defs["SearchStatistics"]["properties"])
    assert re.search(r"translator", defs["SearchStatistics"]["properties"]["ground_actions"]["description"])


def test_fast_counts_each_stage(tmp_path):
    """fast on few parts: prioritized planning's plan to beat, then the allocation proof: both counted."""
    plan = solved(tmp_path, "--planner", "fast")
    assert [s.search for s in plan.planner.stats.searches] == ["prioritized", "allocation"]
    assert_counted(plan, "allocation")


def test_prioritized_counts_its_searches(tmp_path):
    plan = solved(tmp_path, "--engine", "prioritized")
    (search,) = plan.planner.stats.searches
    assert search.search == "prioritized" and search.expanded > 0 and search.search_s > 0
