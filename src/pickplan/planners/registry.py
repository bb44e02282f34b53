"""Which strategy runs: the user says what they want (optimal, fast, anytime), the task's shape
picks how. CHOICES is the whole decision, read top to bottom: the first row of the wanted
planner whose condition the task meets. docs/planners.md gives each row's measurements.

An expert names a strategy instead with --engine: one of STRATEGIES, or Fast Downward / SymK
configurations side by side ("fd:lama-first", "symk:bd,symk:bd-pre"; pickplan.planners.
fast_downward.configs.CONFIGS). --via picks only the route by which Fast Downward and SymK
read the task (sas, files, up); it never changes the strategy.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from pickplan.errors import InputError
from pickplan.planners import PLANNERS, RENAMED_PLANNERS, ROUTES, joint_space, strategies
from pickplan.planners.base import Prepared, Request, Solution
from pickplan.planners.fast_downward.configs import CONFIGS, SearchConfig, portfolio_configs
from pickplan.planners.outcome import Outcome, SearchResult


def joint(p: Prepared) -> bool:
    """two arms in the joint encoding"""
    return len(p.task.arms) == 2 and p.pddl.encoding == "joint"


def two_arms(p: Prepared) -> bool:
    """two arms in the joint encoding, no part handed over between them"""
    return joint(p) and not p.task.relays


def allocatable(p: Prepared) -> bool:
    """two arms in the joint encoding, and few enough parts to bound every allocation (bounds.MAX_ALLOCATIONS)"""
    return joint(p) and p.allocations is not None


def allocatable_alone(p: Prepared) -> bool:
    """two arms in the joint encoding, few enough parts to bound every allocation, none handed over"""
    return allocatable(p) and not p.task.relays


def many_arms(p: Prepared) -> bool:
    """more than two arms, no part handed over between them"""
    return len(p.task.arms) > 2 and not p.task.relays


def planned_in_turn(p: Prepared) -> bool:
    """two arms in the joint encoding, or more arms with no part handed over"""
    return joint(p) or many_arms(p)


def any_task(p: Prepared) -> bool:
    return True


@dataclass(frozen=True)
class Strategy:
    name: str
    run: Callable[[Prepared, Request], Solution]
    description: str
    routes: tuple[str, ...] = ()  # the --via routes it reads the task by; () = pickplan's own searches only
    needs: Callable[[Prepared], bool] = any_task
    relays: bool = False  # plans parts handed over between arms (every Fast Downward / SymK configuration does)


STRATEGIES = {
    s.name: s
    for s in (
        Strategy(
            "allocation",
            strategies.allocation,
            "proves the least makespan of two arms over the allocations of the parts to the arms "
            "(breadth first over both arms' states, numpy)",
            needs=allocatable,
            relays=True,
        ),
        Strategy(
            "allocation-fd",
            strategies.allocation_fd,
            "the same proof with Fast Downward's A* per allocation (the reference for allocation)",
            routes=("sas",),
            needs=allocatable_alone,
        ),
        Strategy(
            "anytime-allocation",
            strategies.anytime_allocation,
            "fast's plans first, then allocation's better ones up to its proof",
            needs=allocatable,
            relays=True,
        ),
        Strategy(
            "best-allocations",
            strategies.best_allocations,
            "the least plan over the 2 allocations of the least tour bounds (allocation's joint search on those alone)",
            needs=allocatable,
            relays=True,
        ),
        Strategy(
            "prioritized",
            strategies.prioritized,
            "prioritized planning: one arm's least tour alone, the other arms' least plans around it in turn",
            needs=planned_in_turn,
            relays=True,
        ),
        Strategy(
            "batches",
            strategies.batches,
            "--batch-size parts at a time (default 8), each batch by prioritized planning, the plans chained",
            needs=two_arms,
        ),
        Strategy(
            "fast-two-arms",
            strategies.fast_two_arms,
            "prioritized planning (batches of 8 beyond 10 parts), best-allocations where that has no plan or one "
            "above 1.1x the lower bound; up to 8 parts at most 1 s of allocation's proof; LAMA's first plan where "
            "none finds one",
            routes=ROUTES,
            needs=joint,
            relays=True,
        ),
        Strategy(
            "optimal-many-arms",
            strategies.optimal_many_arms,
            "prioritized planning's plan, proven where it meets the lower bound, else SymK's proof (prioritized "
            "planning's plan the answer where SymK finds none in time)",
            routes=ROUTES,
            needs=many_arms,
        ),
        Strategy(
            "fast-many-arms",
            strategies.fast_many_arms,
            "prioritized planning of the arms in turn, each around those before it; LAMA's first plan where that has "
            "none",
            routes=ROUTES,
            needs=many_arms,
        ),
        Strategy(
            "anytime-many-arms",
            strategies.anytime_many_arms,
            "fast's plan first, then LAMA's ever better plans while SymK proves the optimum",
            routes=ROUTES,
            needs=many_arms,
        ),
        Strategy(
            "bfs",
            joint_space.breadth_first,
            "the published method: breadth first over the reachable joint states of both arms (numpy), "
            f"up to {joint_space.MAX_STATES['bfs']:,} states",
            needs=allocatable_alone,
        ),
        Strategy(
            "vi",
            joint_space.value_iteration,
            "the published method: value iteration over every reachable joint state of both arms (numpy), "
            f"up to {joint_space.MAX_STATES['vi']:,} states",
            needs=allocatable_alone,
        ),
        Strategy(
            "anytime-two-arms",
            strategies.anytime_two_arms,
            "fast's plans first, then LAMA's ever better plans while SymK proves the optimum",
            routes=ROUTES,
            needs=two_arms,
        ),
    )
}


@dataclass(frozen=True)
class Choice:
    planner: str
    when: Callable[[Prepared], bool]
    engine: str  # a STRATEGIES name or a Fast Downward / SymK portfolio
    why: str


CHOICES = (
    Choice("optimal", allocatable, "allocation", "exact, and fastest by far: no planner process, numpy searches"),
    Choice("optimal", many_arms, "optimal-many-arms", "a plan at the lower bound needs no proof; else SymK's"),
    Choice("optimal", any_task, "symk:bd,symk:bd-pre", "proves the most; two variable orders, as either can be slow"),
    Choice("fast", joint, "fast-two-arms", "prioritized plans are near-optimal within a second; LAMA's are not"),
    Choice("fast", many_arms, "fast-many-arms", "the arms planned in turn: seconds where LAMA takes minutes"),
    Choice("fast", any_task, "fd:lama-first", "a satisficing search that takes any task"),
    Choice("anytime", allocatable, "anytime-allocation", "fast's plans at once, then the proof's optimum"),
    Choice("anytime", two_arms, "anytime-two-arms", "fast's plans at once, then LAMA's better ones and SymK's proof"),
    Choice("anytime", many_arms, "anytime-many-arms", "fast's plan at once, then LAMA's better ones and SymK's proof"),
    Choice("anytime", any_task, "fd:lama,symk:bd", "LAMA's ever better plans beside SymK's proof"),
)


def choose(prepared: Prepared, planner: str) -> str:
    """The engine CHOICES gives this planner on this task."""
    if planner in RENAMED_PLANNERS:
        raise InputError(f"--planner: '{planner}' is now --engine {RENAMED_PLANNERS[planner]}")
    if planner not in PLANNERS:
        raise InputError(f"--planner: unknown planner '{planner}' (known: {', '.join(PLANNERS)}; see --engine)")
    return next(c.engine for c in CHOICES if c.planner == planner and c.when(prepared))


def solve_prepared(
    prepared: Prepared, planner: str = "optimal", engine: str | None = None, request: Request | None = None
) -> Solution:
    """Run the engine named (or the one CHOICES gives the planner) on the prepared task."""
    request = request or Request()
    _check(request)
    if request.deadline is None and request.time_limit is not None:
        request = replace(request, deadline=time.perf_counter() + request.time_limit)
    name = engine or choose(prepared, planner)
    if request.batch_size is not None and name != "batches":
        raise InputError(f"--batch-size: only --engine batches plans in batches ({name} runs here)")
    strategy = STRATEGIES.get(name)
    members = None if strategy else _portfolio(name)
    if strategy is not None:
        if not strategy.needs(prepared):
            raise InputError(f"--engine {name}: plans {strategy.needs.__doc__} only")
        if request.via != "auto" and request.via not in strategy.routes:
            chosen = f"--engine {name}" if engine else f"--planner {planner} on this task runs {name}, which"
            if strategy.routes:
                raise InputError(f"--via {request.via}: {chosen} takes --via {' or '.join(strategy.routes)} only")
            raise InputError(
                f"--via {request.via}: {chosen} reads no planner input by that route; choose a Fast Downward / "
                "SymK engine to run by it (e.g. --engine symk:bd,symk:bd-pre)"
            )
    relayed = [p.name for p in prepared.task.parts if p.relayed]
    if relayed and strategy is not None and not strategy.relays:
        relaying = ", ".join(s.name for s in STRATEGIES.values() if s.relays)
        raise InputError(
            f"pieces: {', '.join(relayed)} may be handed over between arms (relays: {prepared.scene.relays}); "
            f"{name} plans no relays (those that do: {relaying}, and the Fast Downward / SymK configurations)"
        )
    if prepared.lower_bound is None:  # (every strategy would prove it the long way)
        search = SearchResult(
            Outcome.UNSOLVABLE,
            None,
            "lower bound",
            "no allocation of the parts to the arms lets each arm deliver its own (pickplan.planners.bounds)",
            0.0,
        )
        return Solution(Outcome.UNSOLVABLE, None, prepared, search, dict(prepared.timings))
    labelled = _labelled(name, request)
    solution = strategy.run(prepared, labelled) if strategy else strategies.portfolio(prepared, labelled, members)
    if solution.plan is not None:
        solution.plan = _with_strategy(solution.plan, name)
    return solution


def _check(request: Request) -> None:
    if request.via not in ("auto", *ROUTES):
        raise InputError(f"--via: unknown route '{request.via}' (known: auto, {', '.join(ROUTES)})")
    for option, value in (
        ("--time-limit", request.time_limit),
        ("--memory-limit", request.memory_limit_mb),
        ("--batch-size", request.batch_size),
    ):
        if value is not None and not value > 0:
            raise InputError(f"{option}: must be greater than 0, got {value}")


def _with_strategy(plan, name: str):
    """The plan as plan.json records it: planner.strategy names what ran (the registry's choice or --engine)."""
    return plan.model_copy(update={"planner": plan.planner.model_copy(update={"strategy": name})})


def _labelled(name: str, request: Request) -> Request:
    """The request whose on_plan gets each plan labelled with the strategy, as the final one is."""
    if request.on_plan is None:
        return request
    on_plan = request.on_plan
    return replace(request, on_plan=lambda plan: on_plan(_with_strategy(plan, name)))


def _portfolio(name: str) -> list[SearchConfig]:
    """The configurations an --engine that is no strategy names; an unknown name lists both kinds."""
    unknown = [n.strip() for n in name.split(",") if n.strip() not in CONFIGS]
    if unknown:
        close = [c for c in CONFIGS if c.split(":")[1] == unknown[0].removeprefix("symk-")]
        hint = f"; did you mean {close[0]}?" if close else ""
        raise InputError(
            f"--engine: unknown engine '{unknown[0]}'{hint} (strategies: {', '.join(STRATEGIES)}; "
            f"Fast Downward / SymK configurations, comma-separated to run side by side: {', '.join(CONFIGS)})"
        )
    return portfolio_configs(name)
