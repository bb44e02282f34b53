"""The strategies the registry chooses from: each turns a prepared task and a Request into a
checked Solution, by pickplan's own searches, Fast Downward / SymK portfolios, or both in turn.

- allocation: a plan at the lower bound if prioritized planning finds one, else the proof over
  the allocations of the parts to the arms (pickplan.planners.allocation);
- fast_two_arms: a plan at the lower bound if prioritized planning finds one at once, else
  prioritized planning (batches beyond FAST_PRIORITIZED_PARTS parts), the joint
  search over the best allocations where that has no plan or one far from the lower bound, then
  on small tasks a short allocation proof; LAMA where none finds a plan;
- anytime_allocation, anytime_two_arms: fast's plans as they come, then the allocation proof,
  or a portfolio;
- portfolio: Fast Downward / SymK configurations side by side on the whole task.
"""

from __future__ import annotations

import time
from dataclasses import replace

from pickplan.encodings.decode import steps_from_actions
from pickplan.encodings.sas import SasTask
from pickplan.errors import InputError
from pickplan.plan.model import PlannerInfo
from pickplan.planners.base import (
    Outcome,
    Prepared,
    Request,
    SearchResult,
    Solution,
    checked_plan,
    checked_steps,
    combined_failure,
    combined_solution,
    solved,
    time_left,
)
from pickplan.planners.batches import batch_order, solve_in_batches
from pickplan.planners.bounds import allocation_bounds, makespan_lower_bound
from pickplan.planners.fast_downward.configs import CONFIGS, SearchConfig
from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
from pickplan.planners.fast_downward.process import largest_peak
from pickplan.planners.outcome import searches_of
from pickplan.planners.prioritized.planner import solve_prioritized

# fast on two arms: prioritized planning of all the parts up to this many; beyond, batches of
# FAST_BATCH parts, each by prioritized planning, which keep plans within about 1.5x the lower
# bound where one prioritized plan of all the parts takes seconds (docs/performance.md).
FAST_PRIORITIZED_PARTS = 10
FAST_BATCH = 8
# Up to this many parts, where the lower bound does not prove the prioritized plan, fast gives the
# allocation proof FAST_PROOF_S more: it finishes within that on nearly all such tasks, and the
# prioritized plan can be 1.2x the optimum there.
FAST_PROOF_PARTS = 8
FAST_PROOF_S = 1.0
# Where prioritized planning has no plan (no tour planned alone leaves the other arm room) or one
# above FAST_JOINT_SLACK times the lower bound, fast gives the joint search over the best
# allocations (best_allocations) up to FAST_JOINT_S for a shorter one: where the arms' interference
# decides the plan it finds one within a few percent of the optimum in tenths of a second, where
# LAMA's is twice the optimum (docs/performance.md, "fast").
FAST_JOINT_SLACK = 1.1
FAST_JOINT_S = 1.0
# ... on at most this many parts: beyond, one frame of its search (every set of each arm's legs)
# can take longer than FAST_JOINT_S, which it checks between frames.
FAST_JOINT_PARTS = 12
# optimal and fast first ask prioritized planning for a plan as short as the lower bound (then
# nothing is searched) over this many allocations. Two: the balanced allocation and the one of
# the least tour bound, which is where a plan at the bound lies when there is one.
AT_BOUND_ALLOCATIONS = 2


def allocation(prepared: Prepared, request: Request) -> Solution:
    """optimal on two arms: the proof over the task allocations, in numpy."""
    return _allocation_proof(prepared, request, any_head=False)


def allocation_fd(prepared: Prepared, request: Request) -> Solution:
    """The same proof with Fast Downward's A* per allocation (the reference for allocation)."""
    return _allocation_proof(prepared, request, any_head=False, fast_downward=True)


def anytime_allocation(prepared: Prepared, request: Request) -> Solution:
    """anytime on two arms: fast's plans as they come, then the allocation proof's better ones."""
    return _allocation_proof(prepared, request, any_head=True)


def prioritized(prepared: Prepared, request: Request) -> Solution:
    """Prioritized planning alone: one arm's least tour, the other arm's least plan around it."""
    return solve_prioritized(prepared, time_limit=request.left(), on_plan=request.on_plan)


def batches(prepared: Prepared, request: Request) -> Solution:
    """batch_size (default FAST_BATCH) parts at a time, each batch by prioritized planning."""
    return solve_in_batches(prepared, request.batch_size or FAST_BATCH, request.left())


def best_allocations(prepared: Prepared, request: Request) -> Solution:
    """The joint search over the allocations of the least tour bounds alone."""
    return _best_allocations(prepared, None, request.left(), request.memory_limit_mb, time.perf_counter())


def fast_two_arms(prepared: Prepared, request: Request) -> Solution:
    """fast on two arms: prioritized planning or its batches, and the joint search over the best
    allocations where that has no plan or one far from the lower bound; on small tasks whose plan
    the lower bound does not prove, up to FAST_PROOF_S of the allocation proof; LAMA where none
    finds a plan."""
    started = time.perf_counter()
    solution = _fast_plan(prepared, request.left(), request.memory_limit_mb)
    if _fast_proves(prepared, solution, request):
        proven = _allocation_proof(prepared, request, head=solution, proof_limit=FAST_PROOF_S, started=started)
        if proven.plan is not None or proven.outcome == Outcome.UNSOLVABLE:
            return proven  # (the prioritized plan, proven or not, or a shorter one; or the proof that none exists)
    elif solution.plan is not None:
        return solution
    head = solution if solution.plan is not None else None
    return portfolio(prepared, request, [CONFIGS["fd:lama-first"]], head, started)


def anytime_two_arms(prepared: Prepared, request: Request) -> Solution:
    """anytime on two arms beyond the allocation proof's reach: fast's plan (in the time fast would
    have), then LAMA's ever better plans while SymK proves the optimum."""
    started = time.perf_counter()
    solution = _fast_plan(prepared, request.left(), request.memory_limit_mb, request.on_plan)
    if solution.plan is not None and solution.plan.optimal:
        return solution  # (as short as the lower bound: no proof needed)
    head = solution if solution.plan is not None else None
    members = [CONFIGS["fd:lama"], CONFIGS["symk:bd"]]
    return portfolio(prepared, request, members, head, started)


def optimal_many_arms(prepared: Prepared, request: Request) -> Solution:
    """optimal on more than two arms: prioritized planning's plan (in at most half the time), the
    answer where it meets the lower bound, else SymK's proof; prioritized planning's plan stays the
    answer where SymK proves nothing in time."""
    started = time.perf_counter()
    half = None if request.deadline is None else request.left() / 2
    head = _prioritized_or_none(prepared, half, on_plan=request.on_plan)
    if head.plan is not None and head.plan.optimal:
        return head
    members = [CONFIGS["symk:bd"], CONFIGS["symk:bd-pre"]]
    return portfolio(prepared, request, members, head if head.plan is not None else None, started)


def fast_many_arms(prepared: Prepared, request: Request) -> Solution:
    """fast on more than two arms: prioritized planning of the arms in turn; LAMA where it has no plan."""
    started = time.perf_counter()
    solution = _prioritized_or_none(prepared, request.left(), on_plan=request.on_plan)
    if solution.plan is not None:
        return solution
    return portfolio(prepared, request, [CONFIGS["fd:lama-first"]], None, started)


def anytime_many_arms(prepared: Prepared, request: Request) -> Solution:
    """anytime on more than two arms: fast's plan, then LAMA's ever better plans while SymK proves the optimum."""
    started = time.perf_counter()
    solution = _prioritized_or_none(prepared, request.left(), on_plan=request.on_plan)
    if solution.plan is not None and solution.plan.optimal:
        return solution
    head = solution if solution.plan is not None else None
    return portfolio(prepared, request, [CONFIGS["fd:lama"], CONFIGS["symk:bd"]], head, started)


def portfolio(
    prepared: Prepared,
    request: Request,
    members: list[SearchConfig],
    head: Solution | None = None,
    started: float | None = None,
) -> Solution:
    """Fast Downward / SymK configurations side by side on the whole task, by the request's
    route. `head`: a plan found before (since `started`); only shorter plans are reported, and
    it stays the answer unless the portfolio's is shorter or as short and proven."""
    started = time.perf_counter() if started is None else started
    names = ",".join(m.name for m in members)
    if request.left() == 0:  # no time left to start a planner process
        if head is not None:
            return head
        return combined_failure(prepared, Outcome.TIMEOUT, names, "no time left", started, {})
    spent = time.perf_counter() - started
    timings = dict(prepared.timings)
    via = request.via
    if via == "auto":
        via = "sas" if prepared.pddl.encoding == "joint" else "files"
    grounded: dict[str, SasTask] = {}  # pickplan's own grounding, in each form a member reads
    if via == "sas":
        if prepared.pddl.encoding != "joint":
            raise InputError("--via sas: pickplan grounds only the joint encoding (use --via files)")
        start = time.perf_counter()
        grounded = ground_forms(prepared.task, members)
        timings["ground_s"] = time.perf_counter() - start
    if via == "up":
        start = time.perf_counter()
        _ = prepared.pddl.up_problem  # parse now, so the time shows as its own phase
        timings["up_parse_s"] = time.perf_counter() - start

    def makespan(actions: list[str]) -> int:  # idle steps are actions, but no steps of the plan
        return len(steps_from_actions(prepared.task, prepared.pddl.encoding, actions))

    def report(actions: list[str], member: str) -> None:  # better plans, if better than the head start
        if head is not None and makespan(actions) >= head.plan.makespan:
            return
        info = PlannerInfo(
            engine=f"{member} ({via})", config=CONFIGS[member].label, time_s=round(time.perf_counter() - started, 3)
        )
        request.on_plan(checked_plan(prepared, actions, False, info, {}))

    result = run_planner(
        prepared.pddl,
        members,
        request.left(),
        request.memory_limit_mb,
        via,
        grounded or None,
        report if request.on_plan else None,
        makespan,
    )
    if head is not None:  # the head start's searches, then the portfolio's
        result.stats["searches"] = searches_of(head.search.stats, result.stats)
    timings["planner_s"] = spent + result.time_s
    plan = None
    if result.actions is not None:
        info = PlannerInfo(
            engine=result.engine, config=result.config, time_s=round(spent + result.time_s, 3), stats=result.stats
        )
        plan = checked_plan(prepared, result.actions, result.outcome == Outcome.SOLVED_OPTIMALLY, info, timings)
    if head is not None and (
        plan is None or plan.makespan > head.plan.makespan or (plan.makespan == head.plan.makespan and not plan.optimal)
    ):
        return Solution(head.outcome, head.plan, prepared, head.search, timings)
    return Solution(solved(plan) or result.outcome, plan, prepared, result, timings)


def _fast_plan(prepared: Prepared, time_limit: float | None, memory_limit_mb: int | None, on_plan=None) -> Solution:
    """fast's plan (_fast_plan_of); where parts may be handed over that one arm could carry
    alone (relays: any), first the plan with those carried alone, then, if every allocation of
    the task has its bound, the plan with hand-overs where it is shorter."""
    alone = _carried_alone(prepared)
    if alone is None:
        return _fast_plan_of(prepared, time_limit, memory_limit_mb, on_plan)
    started = time.perf_counter()
    solution = _fast_plan_of(
        alone, time_limit, memory_limit_mb, on_plan and (lambda plan: on_plan(_bounded(plan, prepared)))
    )
    solution.prepared = prepared  # (a plan in which no part is handed over that need not be: one of the task's)
    if solution.plan is not None:
        solution.plan = _bounded(solution.plan, prepared)
        solution.outcome = solved(solution.plan)
        solution.search = replace(solution.search, outcome=solution.outcome)
    if prepared.allocations is None or (solution.plan is not None and solution.plan.optimal):
        return solution
    relayed = _fast_plan_of(prepared, time_left(time_limit, started), memory_limit_mb)
    if relayed.plan is None or (solution.plan is not None and relayed.plan.makespan >= solution.plan.makespan):
        return solution
    if on_plan is not None:
        on_plan(relayed.plan)
    return relayed


def _carried_alone(prepared: Prepared) -> Prepared | None:
    """The task with every part that one arm can carry alone on those routes only (None where no
    part has both kinds, or where that task has no plan): its plans are plans of the task,
    hand-overs where they are needed, and its allocations far fewer (relays: any gives each part
    of two arms four routes). Its own lower bound guides its searches; its plans get the
    task's (_bounded)."""
    task = prepared.task
    parts = tuple(replace(p, routes=tuple(r for r in p.routes if len(r) == 1) or p.routes) for p in task.parts)
    if all(p.routes == q.routes for p, q in zip(parts, task.parts)):
        return None
    narrowed = replace(task, parts=parts)
    allocations = allocation_bounds(narrowed)
    bound = makespan_lower_bound(narrowed, allocations)
    if bound is None:  # (no plan without those hand-overs: the task's own searches)
        return None
    return replace(prepared, task=narrowed, lower_bound=bound, allocations=allocations, timings=dict(prepared.timings))


def _bounded(plan, prepared: Prepared):
    """A plan of _carried_alone's task as one of the task's: its lower bound (optimal only if it
    meets that)."""
    return plan.model_copy(
        update={"lower_bound": prepared.lower_bound, "optimal": plan.makespan == prepared.lower_bound}
    )


def _fast_plan_of(prepared: Prepared, time_limit: float | None, memory_limit_mb: int | None, on_plan=None) -> Solution:
    """fast's plan: prioritized planning's or its batches', and where that is none or above
    FAST_JOINT_SLACK times the lower bound (and every allocation has its bound), the joint search
    over the best allocations' shorter one, within FAST_JOINT_S. on_plan gets each as it comes."""
    started = time.perf_counter()
    if prepared.allocations is not None or not _batched(prepared):  # (not on tasks too large to bound)
        at_bound = _plan_at_bound(prepared, time_limit, on_plan)
        if at_bound.plan is not None:
            return at_bound
        time_limit = time_left(time_limit, started)
    solution = _prioritized_or_batches(prepared, time_limit, on_plan)
    plan = solution.plan
    if (
        prepared.allocations is None
        or len(prepared.task.pending) > FAST_JOINT_PARTS
        or (plan is not None and plan.makespan <= FAST_JOINT_SLACK * prepared.lower_bound)
    ):
        return solution
    if _prioritized_alone(prepared, solution):
        return solution
    limit = time_left(time_limit, started)
    joint = _best_allocations(
        prepared,
        None if plan is None else plan.makespan,
        FAST_JOINT_S if limit is None else min(limit, FAST_JOINT_S),
        memory_limit_mb,
        started,
    )
    if joint.plan is None:
        return solution
    if on_plan is not None:
        on_plan(joint.plan)
    return joint


def _best_allocations(
    prepared: Prepared, shorter_than: int | None, time_limit: float | None, memory_limit_mb: int | None, started: float
) -> Solution:
    from pickplan.planners.allocation.best_allocations import search_best_allocations  # (and scipy: when it runs)

    found = search_best_allocations(
        prepared.task, prepared.allocations, prepared.lower_bound, shorter_than, time_limit, memory_limit_mb
    )
    searched = f"{found.stats['allocations']} allocations of the least tour bounds"
    config = f"breadth first over both arms' states in the {searched} (pickplan.planners.allocation)"
    if found.steps is not None:
        return combined_solution(prepared, found.steps, "best-allocations", config, started, found.stats)
    why = "out of time" if found.out_of_time else "no plan" if shorter_than is None else f"none below {shorter_than}"
    outcome = Outcome.TIMEOUT if found.out_of_time else Outcome.NO_PLAN
    return combined_failure(prepared, outcome, "best-allocations", f"{config}: {why}", started, found.stats)


def _prioritized_or_batches(prepared: Prepared, time_limit: float | None, on_plan=None) -> Solution:
    """fast's plan. on_plan gets the plans as they come: prioritized planning's allocation by
    allocation, batches' once combined."""
    if not _batched(prepared):
        return _prioritized_or_none(prepared, time_limit, on_plan=on_plan)
    solution = _fast_batches(prepared, time_limit)
    if solution.plan is not None and on_plan is not None:
        on_plan(solution.plan)
    return solution


def _batched(prepared: Prepared) -> bool:
    """Whether fast plans the task in batches: beyond FAST_PRIORITIZED_PARTS parts, none handed
    over, and none waiting for another's place (those one plan takes all at once)."""
    if len(prepared.task.pending) <= FAST_PRIORITIZED_PARTS or prepared.task.relays:
        return False
    try:
        batch_order(prepared.task)
    except InputError:
        return False
    return True


def _plan_at_bound(prepared: Prepared, time_limit: float | None, on_plan=None) -> Solution:
    """Prioritized planning's plan over AT_BOUND_ALLOCATIONS allocations if it is as short as
    the lower bound (optimal then, nothing to search), else no plan: its searches around a tour
    stop as soon as they show that they hold none that short, so this costs a fraction of a full
    prioritized plan."""
    return _prioritized_or_none(prepared, time_limit, AT_BOUND_ALLOCATIONS, prepared.lower_bound + 1, on_plan)


def _fast_batches(prepared: Prepared, time_limit: float | None) -> Solution:
    """Batches of FAST_BATCH parts, first travelling in as few layers as hold the arms' starts
    (as good plans, several times faster on grids of three layers), else in all of them."""
    started = time.perf_counter()
    narrowed = min(prepared.task.layers, max(arm.start[2] for arm in prepared.task.arms) + 1)
    if narrowed < prepared.task.layers:
        try:
            solution = solve_in_batches(prepared, FAST_BATCH, time_limit, narrowed)
            if solution.plan is not None:
                return solution
        except InputError:  # a part (the scene is valid: prepare built it) only the upper layers reach
            pass
        time_limit = time_left(time_limit, started)
    return solve_in_batches(prepared, FAST_BATCH, time_limit)


def _prioritized_alone(prepared: Prepared, solution: Solution) -> bool:
    """Where parts are handed over, prioritized planning's plan, if it has one, is fast's: the joint
    searches over states with parts at relay cells take seconds beyond two parts handed over, where
    prioritized planning takes tenths (docs/performance.md, "Relays")."""
    return prepared.task.relays and solution.plan is not None


def _fast_proves(prepared: Prepared, solution: Solution, request: Request) -> bool:
    """Whether fast gives its plan (or its failure) the allocation proof: no plan or one the
    lower bound does not prove, of at most FAST_PROOF_PARTS parts, with time left."""
    few = len(prepared.task.pending) <= min(FAST_PROOF_PARTS, FAST_PRIORITIZED_PARTS)
    return (
        few
        and not _prioritized_alone(prepared, solution)
        and (solution.plan is None or not solution.plan.optimal)
        and prepared.allocations is not None
        and request.left() != 0
    )


def _prioritized_or_none(
    prepared: Prepared,
    time_limit: float | None,
    allocations_tried: int | None = None,
    shorter_than: int | None = None,
    on_plan=None,
) -> Solution:
    """Prioritized planning's plan of all the parts, or no plan where it refuses them (more
    parts for one arm than its tours take)."""
    started = time.perf_counter()
    try:
        return solve_prioritized(
            prepared,
            time_limit=time_limit,
            allocations_tried=allocations_tried,
            shorter_than=shorter_than,
            on_plan=on_plan,
        )
    except InputError as refused:
        return combined_failure(prepared, Outcome.NO_PLAN, "prioritized", str(refused), started, {})


def _allocation_proof(
    prepared: Prepared,
    request: Request,
    head: Solution | None = None,
    proof_limit: float | None = None,
    started: float | None = None,
    any_head: bool = True,
    fast_downward: bool = False,
) -> Solution:
    """A plan to beat (fast's in the time fast would have; optimal's in at most half), then the allocation searches
    (pickplan.planners.allocation; fast_downward: Fast Downward's A* per allocation) prove it
    optimal or find the optimum. The plan to beat is fast's (any_head), or prioritized
    planning's only if it is as short as the lower bound; `head`: fast's plan, if at hand,
    and `started` when its planning began. request.on_plan gets the plan to beat and every
    shorter one, checked. proof_limit: at most so many seconds for the proof."""
    if fast_downward:
        from pickplan.planners.allocation.fast_downward import prove
    else:
        from pickplan.planners.allocation.prove import prove

    on_plan = request.on_plan
    started = time.perf_counter() if started is None else started
    # The proof does not need fast's plan (an allocation is searched only once the f limit
    # reaches its bound, whatever the plan to beat), only one at the lower bound (then nothing
    # is searched): optimal asks prioritized planning for that alone (its searches around a
    # tour stop at the bound). anytime's first plans are fast's, as each comes.
    own = head is None  # the plan to beat is made here (else it is fast's own call)
    if own and any_head:  # (its plans go to on_plan as they come; all the time fast would have)
        head = _fast_plan(prepared, request.left(), request.memory_limit_mb, on_plan)
        if head.plan is None:  # fast's last resort as well: anytime holds every plan fast gives
            head = portfolio(prepared, request, [CONFIGS["fd:lama-first"]])
    elif own:
        head = _plan_at_bound(prepared, None if request.deadline is None else request.left() / 2, on_plan)
    elif head.plan is not None and on_plan is not None:
        on_plan(head.plan)
    to_beat = head.plan.makespan if head.plan is not None else None
    timings = dict(prepared.timings)
    engine = "allocation-fd" if fast_downward else "allocation"
    module = "pickplan.planners.allocation" + (".fast_downward" if fast_downward else "")

    def info(config: str, stats: dict) -> PlannerInfo:
        return PlannerInfo(engine=engine, config=config, time_s=round(time.perf_counter() - started, 3), stats=stats)

    def better(steps: list[dict]) -> None:
        on_plan(checked_steps(prepared, steps, info(f"a plan of the allocation searches ({module})", {}), {}))

    if head.plan is None:
        beat = "no plan"
    elif own and any_head:
        beat = f"fast's plan ({head.search.engine})"
    else:
        beat = f"{head.search.engine}'s plan"
    if head.plan is not None and head.plan.optimal:  # as short as the lower bound: nothing to search
        proof = None
        config, stats = f"{beat}, as short as the lower bound", {"plan to beat": to_beat}
    else:
        limit = request.left()
        limit = proof_limit if limit is None else limit if proof_limit is None else min(limit, proof_limit)
        proof = prove(
            prepared.task,
            prepared.allocations,
            to_beat,
            limit,
            request.memory_limit_mb,
            better if on_plan is not None else None,
            **({} if fast_downward else {"on_bound": request.on_bound}),
        )
        unfinished = (
            f", unfinished after {limit:.3g} s" if proof.out_of_time else "" if proof.proven else ", unfinished"
        )
        searched = f"{proof.stats['searched']} of {proof.stats['allocations']} allocations of the parts"
        if fast_downward:
            how = "A* on per-arm pattern databases"
        else:
            passes = proof.stats["passes"]
            how = f"breadth first over both arms' states in {passes} pass{'es' * (passes != 1)}"
        config = f"{beat} to beat, then {how} over {searched} ({module}){unfinished}"
        stats = proof.stats | {"plan to beat": to_beat}
    stats |= largest_peak([head.search.stats, proof.stats if proof else {}])  # the plan to beat's and the proof's
    stats["searches"] = searches_of(head.search.stats, proof.stats if proof else {})
    elapsed = time.perf_counter() - started
    timings["planner_s"] = elapsed
    if proof is None:  # the plan to beat is the proof: its engine's plan
        engine = head.search.engine
    if proof is not None and proof.steps is not None:
        plan = checked_steps(prepared, proof.steps, info(config, stats), timings, proof.proven)
    elif head.plan is not None:  # already checked: it only gains the proof
        plan = head.plan.model_copy(
            update={"optimal": head.plan.optimal or proof.proven, "planner": info(config, stats)}
        )
    else:
        plan = None
    timed_out = request.left() == 0
    if plan is not None:
        outcome = solved(plan)
    elif proof.proven:
        outcome = Outcome.UNSOLVABLE
    elif proof.out_of_memory:
        outcome = Outcome.OUT_OF_MEMORY
    else:
        outcome = Outcome.TIMEOUT if timed_out else Outcome.NO_PLAN
    search = SearchResult(outcome, None, engine, config, elapsed, stats, proof.log if proof else head.search.log)
    return Solution(outcome, plan, prepared, search, timings)
