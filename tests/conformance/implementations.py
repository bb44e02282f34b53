"""Every implementation of the step model, run on one case and held to its stated optimum.

Each implementation is a function (loaded case) -> None that asserts, or skips (pytest.skip,
with the reason) where the case does not apply to it. Where a case states an optimum, an
optimal implementation gives a plan of exactly that many steps and proves it; one that is not
optimal (prioritized planning, --planner fast) gives a plan of at least that many (on cases
this small it finds one); every plan passes the validator. Where a case states that no plan
exists, an optimal implementation proves it and no implementation gives a plan. An engine
or encoding that refuses a task whose parts may be handed over between the arms (pickplan's
InputError: it plans no relays) is skipped on that case, the refusal its reason.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass

import pytest
from reference.exhaustive import optimal_makespan

import pickplan
from conformance.bench import Loaded, plan_of
from pickplan.planners.bounds import allocation_bounds
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
from pickplan.planners.registry import STRATEGIES
from pickplan.task.task import build_task

TIME_LIMIT_S = 60  # a bound on a broken implementation's run, far above any case's


@dataclass(frozen=True)
class Implementation:
    name: str
    run: Callable[[Loaded], None]
    description: str


def _prepared(loaded: Loaded, encoding: str = "auto"):
    """pickplan.prepare's task, or a skip where the case says pickplan rejects the scene on its face
    (the "task" implementation holds pickplan to that)."""
    case = loaded.case
    if case.rejects is not None:
        pytest.skip(f"pickplan rejects the scene before any planner runs ({case.rejects!r}; see [task])")
    try:
        with _relays_refused(loaded):
            return pickplan.prepare(loaded.scene, loaded.db, encoding)
    except pickplan.InputError as exc:
        if encoding == "published" and "no swap check" in str(exc):
            pytest.skip(f"the published encoding does not apply: {exc}")
        raise


# pickplan's refusals of a task with parts handed over: an engine or encoding that plans none, a
# strategy that needs every part carried by one arm
RELAYS_REFUSED = re.compile(r"(plans|has) no relays|none handed over|no part handed over")


@contextmanager
def _relays_refused(loaded: Loaded):
    """A skip where pickplan refuses an engine or encoding on a task whose parts may be handed over
    (so that the pair runs as soon as it plans relays)."""
    try:
        yield
    except pickplan.InputError as exc:
        if RELAYS_REFUSED.search(str(exc)) and build_task(loaded.scene, loaded.db).relays:
            pytest.skip(f"refuses parts handed over between the arms: {exc}")
        raise


def _judge(loaded: Loaded, solution, optimal: bool) -> None:
    """The solution against the case: see the module text."""
    case = loaded.case
    log = (solution.search.log or "")[-2000:]
    if case.optimum is None:
        assert solution.plan is None, f"a plan of {solution.plan.makespan} steps where none exists"
        if optimal:
            assert solution.outcome == pickplan.Outcome.UNSOLVABLE, (solution.outcome, log)
        return
    assert solution.plan is not None, (solution.outcome, log)
    pickplan.check(solution.plan, loaded.scene, loaded.db)
    if optimal:
        assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, (solution.outcome, log)
        assert solution.plan.makespan == case.optimum
    else:
        assert solution.plan.makespan >= case.optimum


def _fast_downward(encoding: str, via: str, engine: str) -> Callable[[Loaded], None]:
    """Fast Downward / SymK on the task by one route. Where the lower bound already proves that
    no plan exists (pickplan.solve then runs no planner), the planner is run all the same."""

    def run(loaded: Loaded) -> None:
        prepared = _prepared(loaded, encoding)
        if prepared.lower_bound is None:
            assert loaded.case.optimum is None, "the lower bound says no plan exists"
            members = [CONFIGS[engine]]
            sas = ground_forms(prepared.task, members) if via == "sas" else None
            result = run_planner(prepared.pddl, members, TIME_LIMIT_S, None, via, sas)
            assert result.actions is None and result.outcome == pickplan.Outcome.UNSOLVABLE, result.log[-2000:]
            return
        with _relays_refused(loaded):
            solution = pickplan.solve(prepared, engine=engine, via=via, time_limit=TIME_LIMIT_S)
        _judge(loaded, solution, optimal=True)

    return run


def _strategy(optimal: bool, **options) -> Callable[[Loaded], None]:
    """One of pickplan's own strategies through pickplan.solve."""

    def run(loaded: Loaded) -> None:
        prepared = _prepared(loaded)
        if prepared.lower_bound is None:
            pytest.skip("the lower bound proves that no plan exists before any strategy runs (see [task])")
        seen = []
        with _relays_refused(loaded):
            solution = pickplan.solve(prepared, time_limit=TIME_LIMIT_S, on_plan=seen.append, **options)
        _judge(loaded, solution, optimal)
        for plan in seen:  # every plan reported on the way
            assert loaded.case.optimum is not None, f"a plan of {plan.makespan} steps where none exists"
            pickplan.check(plan, loaded.scene, loaded.db)
            assert plan.makespan >= loaded.case.optimum

    return run


def _allocation_proof(module: str, engine: str) -> Callable[[Loaded], None]:
    """The proof over the divisions of the parts between the arms, run alone (the allocation
    strategies skip it where prioritized planning meets the lower bound), on the tasks its engine
    takes where parts may be handed over."""

    def run(loaded: Loaded) -> None:
        prove = importlib.import_module(module).prove
        prepared = _prepared(loaded)
        needs = STRATEGIES[engine].needs
        if prepared.task.relays and not needs(prepared):
            pytest.skip(f"refuses parts handed over between the arms: --engine {engine} plans {needs.__doc__} only")
        task = prepared.task
        proof = prove(task, allocation_bounds(task), None, TIME_LIMIT_S)
        assert proof.proven, proof.stats
        assert proof.makespan == loaded.case.optimum
        if proof.makespan is None:
            assert proof.steps is None
        else:
            plan = plan_of(loaded, proof.steps)
            assert plan.makespan == loaded.case.optimum
            pickplan.check(plan, loaded.scene, loaded.db)

    return run


def task(loaded: Loaded) -> None:
    """pickplan.prepare: rejects on its face exactly the scenes the case says it rejects (naming
    the part), and its lower bound never exceeds the optimum."""
    case = loaded.case
    if case.rejects is not None:
        with pytest.raises(pickplan.InputError) as info:
            pickplan.prepare(loaded.scene, loaded.db)
        assert re.search(case.rejects, str(info.value)), str(info.value)
        return
    prepared = pickplan.prepare(loaded.scene, loaded.db)
    if case.optimum is not None:
        assert prepared.lower_bound is not None and prepared.lower_bound <= case.optimum, prepared.lower_bound


def reference(loaded: Loaded) -> None:
    """The exhaustive breadth-first search over joint states (tests/reference/exhaustive.py)."""
    assert optimal_makespan(loaded.scene, loaded.db) == loaded.case.optimum


IMPLEMENTATIONS = {
    impl.name: impl
    for impl in (
        Implementation(
            "joint-files", _fast_downward("joint", "files", "fd:blind"), "joint PDDL, FD translator, blind A*"
        ),
        Implementation(
            "substep-files", _fast_downward("substep", "files", "fd:blind"), "substep PDDL, FD translator, blind A*"
        ),
        Implementation(
            "factored-files",
            _fast_downward("factored", "files", "fd:blind"),
            "factored PDDL (collisions as the translator's axioms), FD translator, blind A*",
        ),
        Implementation(
            "factored-symk", _fast_downward("factored", "files", "symk:bd"), "factored PDDL, FD translator, SymK"
        ),
        Implementation(
            "published-files",
            _fast_downward("published", "files", "fd:blind"),
            "published PDDL, FD translator, blind A*",
        ),
        Implementation(
            "sas-axioms", _fast_downward("joint", "sas", "symk:bd"), "own grounding, collisions as axioms, SymK"
        ),
        Implementation(
            "sas-areas", _fast_downward("joint", "sas", "fd:blind"), "own grounding, collision areas, blind A*"
        ),
        Implementation(
            "sas-flags",
            _fast_downward("joint", "sas", "fd:arm-pdbs"),
            "own grounding, collision flags, A* on per-arm PDBs",
        ),
        Implementation("allocation", _strategy(True, engine="allocation"), "--engine allocation"),
        Implementation("allocation-fd", _strategy(True, engine="allocation-fd"), "--engine allocation-fd"),
        Implementation(
            "allocation-proof",
            _allocation_proof("pickplan.planners.allocation.prove", "allocation"),
            "the division searches in numpy, alone",
        ),
        Implementation(
            "allocation-fd-proof",
            _allocation_proof("pickplan.planners.allocation.fast_downward", "allocation-fd"),
            "Fast Downward's A* per division, alone",
        ),
        Implementation(
            "best-allocations",
            _strategy(False, engine="best-allocations"),
            "--engine best-allocations: the joint search over the two best allocations (not optimal)",
        ),
        Implementation("prioritized", _strategy(False, engine="prioritized"), "--engine prioritized (not optimal)"),
        Implementation("fast", _strategy(False, planner="fast"), "--planner fast (not optimal)"),
        Implementation("anytime", _strategy(True, planner="anytime"), "--planner anytime, to its proof"),
        Implementation("task", task, "pickplan.prepare: rejections on its face, the lower bound"),
        Implementation("reference", reference, "tests/reference/exhaustive.py"),
    )
}
