"""The whole job, stage by stage: scene -> database -> task -> PDDL -> plan -> check.

    import pickplan
    solution = pickplan.solve("examples/yumi_2parts.yaml")
    solution.plan.makespan, solution.pddl.problem, solution.pddl.up_problem
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .bounds import Divisions, division_bounds, makespan_lower_bound
from .database import Database, load_database
from .errors import InputError, PickplanError
from .fileformat import write_files  # noqa: F401  (part of the pipeline's API: pickplan.write_files)
from .pddl import PddlFiles, render
from .plan import Plan, PlannerInfo, plan_from_steps, steps_from_actions
from .planner import CONFIGS, Outcome, SearchResult, largest_peak, planner_config, run_planner
from .sas import SasTask, joint_sas
from .scene import Scene, load_scene
from .task import Task, build_task
from .validate import check


class PlanRejected(PickplanError):
    """The planner's plan failed the independent check: a pickplan bug, never written."""

    exit_code = 1


@dataclass
class Prepared:
    scene: Scene
    database: Database
    task: Task
    pddl: PddlFiles
    lower_bound: int | None  # admissible, from the task alone (pickplan.bounds); None: it proves no plan exists
    timings: dict = field(default_factory=dict)
    divisions: Divisions | None = None  # every division's tour bound (None beyond bounds.MAX_DIVISIONS)


@dataclass
class Solution:
    outcome: Outcome
    plan: Plan | None
    prepared: Prepared
    search: SearchResult
    timings: dict

    @property
    def task(self) -> Task:
        return self.prepared.task

    @property
    def pddl(self) -> PddlFiles:
        return self.prepared.pddl


def prepare(scene: Scene | str | Path, database: Database | None = None, encoding: str = "auto") -> Prepared:
    """Load, compile and render; no planner runs."""
    timings = {}
    start = time.perf_counter()
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    db = database if database is not None else load_database(scene.database)
    timings["load_s"] = time.perf_counter() - start
    start = time.perf_counter()
    task = build_task(scene, db)
    timings["task_s"] = time.perf_counter() - start
    start = time.perf_counter()
    pddl = render(task, encoding)
    timings["render_s"] = time.perf_counter() - start
    start = time.perf_counter()
    divisions = division_bounds(task)
    bound = makespan_lower_bound(task, divisions)
    timings["bound_s"] = time.perf_counter() - start
    return Prepared(scene, db, task, pddl, bound, timings, divisions)


def solve(
    scene: Scene | str | Path | Prepared,
    *,
    database: Database | None = None,
    planner: str = "optimal",
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    encoding: str = "auto",
    via: str = "auto",
    on_plan: Callable[[Plan], None] | None = None,
    batch_size: int = 2,
    batch_planner: str = "optimal",
) -> Solution:
    """Plan, decode and validate. Solution.plan is None unless a plan was found (see outcome).
    `scene` may also be the result of prepare() (then database and encoding are its own).

    on_plan, if given, is called with every plan shorter than all before it, decoded and
    validated, while the planner is still running (planner="anytime" finds a sequence of
    them; plan.planner.time_s is the time since the planner started). The last call may
    still say optimal=False: Solution.plan is the final word."""
    prepared = scene if isinstance(scene, Prepared) else prepare(scene, database, encoding)
    if prepared.lower_bound is None:
        search = SearchResult(Outcome.UNSOLVABLE, None, "lower bound", "no division of the parts between the arms "
                              "lets each arm deliver its own (pickplan.bounds)", 0.0)
        return Solution(Outcome.UNSOLVABLE, None, prepared, search, dict(prepared.timings))
    planner_start = time.perf_counter()
    head_start = None  # anytime on two arms: fast's plan first (at most half the time), then the race
    two_arms = len(prepared.task.arms) == 2 and prepared.pddl.encoding == "joint"
    if two_arms and planner in ("optimal", "optimal-fd", "anytime") and via in ("auto", "sas") and \
            prepared.divisions is not None:
        return _proven_by_divisions(prepared, time_limit, memory_limit_mb, on_plan, any_head=planner == "anytime",
                                    fast_downward=planner == "optimal-fd")
    # (split runs no planner, so on the files route anytime's first plans come from it too, long
    # before the translator has finished for the race's)
    if two_arms and (planner == "fast" or planner == "anytime" and via in ("auto", "sas", "files")):
        share = time_limit if planner == "fast" or time_limit is None else time_limit / 2
        solution = _fast_two_arms(prepared, share, memory_limit_mb, via,
                                  on_plan=on_plan if planner == "anytime" else None)
        if planner == "fast" and _fast_proves(prepared, solution, via, time_limit, planner_start):
            proven = _proven_by_divisions(prepared, time_limit, memory_limit_mb, head=solution,
                                          proof_limit=FAST_PROOF_S, started=planner_start)
            if proven.plan is not None or proven.outcome == Outcome.UNSOLVABLE:
                return proven  # (split's plan, proven or not, or a shorter one; or the proof that none exists)
        elif solution.plan is not None and (planner == "fast" or solution.plan.optimal):
            return solution  # (an anytime plan as short as the lower bound needs no proof)
        head_start = solution if solution.plan is not None else None
        time_limit = time_left(time_limit, planner_start)  # LAMA (and SymK) below, with the time that is left
    spent = time.perf_counter() - planner_start  # in fast's split before the race
    if planner == "batched":  # batch_size parts at a time, each batch solved by batch_planner (pickplan.batches)
        from .batches import solve_in_batches

        return solve_in_batches(prepared, batch_size, time_limit, memory_limit_mb, via, batch_planner)
    if planner == "split":  # one arm's tour alone, the other arm planned around it (pickplan.split)
        from .split import solve_split

        return solve_split(prepared, time_limit=time_limit)
    timings = dict(prepared.timings)
    if via == "auto":
        via = "sas" if prepared.pddl.encoding == "joint" else "files"
    grounded: dict[str, SasTask] = {}  # pickplan's own grounding, in each form a planner member reads
    if via == "sas":
        if prepared.pddl.encoding != "joint":
            raise InputError("--via sas: pickplan grounds only the joint encoding (use --via files)")
        start = time.perf_counter()
        grounded = ground_forms(prepared.task, planner)
        timings["ground_s"] = time.perf_counter() - start
    if via == "up":
        start = time.perf_counter()
        prepared.pddl.up_problem  # parse now, so the time shows as its own phase
        timings["up_parse_s"] = time.perf_counter() - start
    def makespan(actions: list[str]) -> int:  # idle steps are actions, but no steps of the plan
        return len(steps_from_actions(prepared.task, prepared.pddl.encoding, actions))

    def report(actions: list[str], member: str) -> None:  # the race's better plans, if better than the head start
        if head_start is not None and makespan(actions) >= head_start.plan.makespan:
            return
        info = PlannerInfo(engine=f"{member} ({via})", config=CONFIGS[member].label,
                           time_s=round(time.perf_counter() - planner_start, 3))
        on_plan(_checked_plan(prepared, actions, False, info, {}))

    result = run_planner(prepared.pddl, planner, time_limit, memory_limit_mb, via,
                         grounded or None,
                         report if on_plan else None, makespan)
    winner = CONFIGS.get(result.stats.get("winner"))
    if winner is not None and winner.sas_collisions in grounded:
        result.stats["ground_actions"] = grounded[winner.sas_collisions].n_operators
    timings["planner_s"] = spent + result.time_s
    plan = None
    if result.actions is not None:
        info = PlannerInfo(engine=result.engine, config=result.config, time_s=round(spent + result.time_s, 3),
                           stats=result.stats)
        plan = _checked_plan(prepared, result.actions, result.outcome == Outcome.SOLVED_OPTIMALLY, info, timings)
    if head_start is not None and (plan is None or plan.makespan > head_start.plan.makespan or
                                   (plan.makespan == head_start.plan.makespan and not plan.optimal)):
        return Solution(head_start.outcome, head_start.plan, prepared, head_start.search, timings)  # after the race
    return Solution(solved(plan) or result.outcome, plan, prepared, result, timings)


# --planner fast on two arms: split up to this many parts; beyond, batches of FAST_BATCH parts,
# each solved by split (the published grid in mode 4: 12 parts 86 steps in 0.7 s against
# split's 80 in 1.6 s; 16 parts 110 in 0.7 s against 105 in 8.9 s; LAMA 2-2.6x the bound, and
# no plan for 20 parts in 60 s), the batches travelling in as few layers as hold the arms'
# starts: as good plans, 2-4x faster on the fine grid (docs/benchmarks.md, session 5).
FAST_SPLIT_PARTS = 10
FAST_BATCH = 8
# Up to this many parts (and not for batches), where the lower bound does not prove split's
# plan, fast gives the division proof (optimal's searches) FAST_PROOF_S more: on the sweep's
# instances of up to 8 parts optimal took at most about 1 s, and split's plan was up to 1.21x
# the optimum there (docs/benchmarks.md, session 8).
FAST_PROOF_PARTS = 8
FAST_PROOF_S = 1.0
# optimal's plan to beat: split's, of this many divisions, and only at the lower bound. Two:
# the balanced one is skipped where its bound is above it, and the next has the least bound
# (on the sweep's 4/10/3 a plan at the bound there: 1.4 -> 0.4 s; docs/benchmarks.md, session 9).
OPTIMAL_HEAD_DIVISIONS = 2


def _fast_two_arms(prepared: Prepared, time_limit: float | None, memory_limit_mb: int | None,
                   via: str, on_plan: Callable[[Plan], None] | None = None) -> Solution:
    """fast's plan. on_plan gets the plans as they come: split's division by division,
    batches' once combined."""
    from .batches import batch_order

    batched = len(prepared.task.pending) > FAST_SPLIT_PARTS
    if batched:
        try:
            batch_order(prepared.task)
        except InputError:  # parts waiting for each other's places cannot be batched: split takes them all
            batched = False
    if not batched:
        return _split_or_none(prepared, time_limit, on_plan=on_plan)
    solution = _fast_batches(prepared, time_limit, memory_limit_mb, via)
    if solution.plan is not None and on_plan is not None:
        on_plan(solution.plan)
    return solution


def _fast_batches(prepared: Prepared, time_limit: float | None, memory_limit_mb: int | None, via: str) -> Solution:
    """fast's plan beyond FAST_SPLIT_PARTS: batches of FAST_BATCH parts, each solved by split."""
    from .batches import solve_in_batches

    started = time.perf_counter()
    narrowed = min(prepared.task.layers, max(arm.start[2] for arm in prepared.task.arms) + 1)
    if narrowed < prepared.task.layers:  # the layers that hold the arms' starts, if that is fewer
        try:
            solution = solve_in_batches(prepared, FAST_BATCH, time_limit, memory_limit_mb, via, "split", narrowed)
            if solution.plan is not None:
                return solution
        except InputError:  # a part (the scene is valid: prepare built it) only the upper layers reach
            pass
        time_limit = time_left(time_limit, started)
    return solve_in_batches(prepared, FAST_BATCH, time_limit, memory_limit_mb, via, "split")


def _fast_proves(prepared: Prepared, solution: Solution, via: str, time_limit: float | None, started: float) -> bool:
    """Whether fast gives split's plan, or split's failure, the division proof: no plan or one
    the lower bound does not prove, of at most FAST_PROOF_PARTS parts (split's, not
    batches'), on the sas route, with time left."""
    few = len(prepared.task.pending) <= min(FAST_PROOF_PARTS, FAST_SPLIT_PARTS)
    return few and (solution.plan is None or not solution.plan.optimal) and via in ("auto", "sas") and \
        prepared.divisions is not None and (time_limit is None or time.perf_counter() - started < time_limit)


def _split_or_none(prepared: Prepared, time_limit: float | None, divisions_tried: int | None = None,
                   shorter_than: int | None = None, on_plan: Callable[[Plan], None] | None = None) -> Solution:
    """split's plan of all the parts (see pickplan.split.solve_split), or no plan where split
    refuses them (more parts for one arm than its tours take): fast then falls back to LAMA."""
    from .split import solve_split

    started = time.perf_counter()
    try:
        return solve_split(prepared, time_limit=time_limit, divisions_tried=divisions_tried, shorter_than=shorter_than,
                           on_plan=on_plan)
    except InputError as refused:
        return combined_failure(prepared, Outcome.NO_PLAN, "split", str(refused), started, {})


def _proven_by_divisions(prepared: Prepared, time_limit: float | None, memory_limit_mb: int | None,
                         on_plan: Callable[[Plan], None] | None = None, head: Solution | None = None,
                         proof_limit: float | None = None, started: float | None = None,
                         any_head: bool = True, fast_downward: bool = False) -> Solution:
    """--planner optimal and anytime on two arms: a plan to beat (at most half the time), then
    the division searches of pickplan.divisions (fast_downward: pickplan.divisions_fd, for
    optimal-fd) prove it optimal or find the optimum. The plan to beat is fast's (any_head:
    anytime), or split's only if it is as short as the lower bound (optimal); `head`: fast's
    plan, if at hand (--planner fast), and `started` when its planning began. on_plan gets the
    plan to beat and every shorter one, checked. proof_limit: at most so many seconds for the
    divisions."""
    if fast_downward:
        from .divisions_fd import prove
    else:
        from .divisions import prove

    started = time.perf_counter() if started is None else started
    # The proof does not need fast's plan (a division search starts only once the f limit
    # reaches its bound, whatever the plan to beat), only one at the lower bound (then nothing
    # is searched): optimal asks split for that alone, whatever the number of parts (its
    # searches around a tour stop at the bound).
    # anytime's plans before the proof's are fast's, split's as each comes (its searches in each
    # arm's own order first): on the sweep's 8-10 parts the first within about 0.3 s everywhere,
    # the last at most 1.135x the optimum; the proof then ends later by the rest of split's time
    # (docs/benchmarks.md, sessions 9-11).
    own = head is None  # the plan to beat is made here (else it is fast's own call)
    half = None if time_limit is None else time_limit / 2
    if own and any_head:  # (its plans go to on_plan as they come)
        head = _fast_two_arms(prepared, half, memory_limit_mb, "sas", on_plan)
    elif own:
        head = _split_or_none(prepared, half, OPTIMAL_HEAD_DIVISIONS, prepared.lower_bound + 1, on_plan)
    elif head.plan is not None and on_plan is not None:
        on_plan(head.plan)
    to_beat = head.plan.makespan if head.plan is not None else None
    timings = dict(prepared.timings)

    engine, module = ("divisions (fast-downward)", "pickplan.divisions_fd") if fast_downward else \
        ("divisions", "pickplan.divisions")

    def info(config: str, stats: dict) -> PlannerInfo:
        return PlannerInfo(engine=engine, config=config, time_s=round(time.perf_counter() - started, 3), stats=stats)

    def better(steps: list[dict]) -> None:
        on_plan(_checked_steps(prepared, steps, info(f"a plan of the division searches ({module})", {}), {}))

    beat = "no plan" if head.plan is None else f"fast's plan ({head.search.engine})" if own and any_head else \
        f"{head.search.engine}'s plan"
    if head.plan is not None and head.plan.optimal:  # as short as the lower bound: nothing to search
        proof = None
        config, stats = f"{beat}, as short as the lower bound", {"plan to beat": to_beat}
    else:
        limit = time_left(time_limit, started)
        limit = proof_limit if limit is None else limit if proof_limit is None else min(limit, proof_limit)
        proof = prove(prepared.task, prepared.divisions, to_beat, limit, memory_limit_mb,
                      better if on_plan is not None else None)
        unfinished = f", unfinished after {limit:.3g} s" if proof.out_of_time else "" if proof.proven else \
            ", unfinished"
        searched = f"{proof.stats['searched']} of {proof.stats['divisions']} divisions of the parts"
        config = (f"{beat} to beat, then A* on per-arm pattern databases over {searched} ({module}){unfinished}"
                  if fast_downward else f"{beat} to beat, then breadth first over both arms' states in "
                  f"{proof.stats['passes']} pass{'es' * (proof.stats['passes'] != 1)} over {searched} ({module}){unfinished}")
        stats = proof.stats | {"plan to beat": to_beat}
    stats |= largest_peak([head.search.stats, proof.stats if proof else {}])  # the plan to beat's planners' and the divisions'
    elapsed = time.perf_counter() - started
    timings["planner_s"] = elapsed
    if proof is not None and proof.steps is not None:
        plan = _checked_steps(prepared, proof.steps, info(config, stats), timings, proof.proven)
    elif head.plan is not None:  # already checked: it only gains the proof
        plan = head.plan.model_copy(update={"optimal": head.plan.optimal or proof.proven,
                                            "planner": info(config, stats)})
    else:
        plan = None
    timed_out = time_limit is not None and elapsed >= time_limit
    outcome = solved(plan) or (Outcome.UNSOLVABLE if proof.proven else Outcome.TIMEOUT if timed_out else
                               Outcome.NO_PLAN)
    search = SearchResult(outcome, None, engine, config, elapsed, stats, proof.log if proof else head.search.log)
    return Solution(outcome, plan, prepared, search, timings)


def solved(plan: Plan | None) -> Outcome | None:
    """The outcome a plan stands for (None without one): optimal when proven so."""
    if plan is None:
        return None
    return Outcome.SOLVED_OPTIMALLY if plan.optimal else Outcome.SOLVED


def time_left(time_limit: float | None, started: float) -> float | None:
    """What remains of a time limit shared by several planner runs (at least 0.1 s: each run gets a chance)."""
    return None if time_limit is None else max(time_limit - (time.perf_counter() - started), 0.1)


def combined_solution(prepared: Prepared, steps: list[dict], engine: str, config: str, started: float,
                      stats: dict) -> Solution:
    """The solution of a planner that combines the plans of smaller tasks (pickplan.batches,
    pickplan.split): their steps, checked against the full scene."""
    elapsed = time.perf_counter() - started
    info = PlannerInfo(engine=engine, config=config, time_s=round(elapsed, 3), stats=stats)
    timings = dict(prepared.timings) | {"planner_s": elapsed}
    plan = _checked_steps(prepared, steps, info, timings)
    return Solution(solved(plan), plan, prepared, SearchResult(solved(plan), None, engine, config, elapsed, stats),
                    timings)


def combined_failure(prepared: Prepared, outcome: Outcome, engine: str, config: str, started: float,
                     stats: dict, log: str = "") -> Solution:
    """The same without a plan. A smaller task's "unsolvable" is no proof about the scene: no plan."""
    outcome = Outcome.NO_PLAN if outcome == Outcome.UNSOLVABLE else outcome
    search = SearchResult(outcome, None, engine, config, time.perf_counter() - started, stats, log)
    return Solution(outcome, None, prepared, search, dict(prepared.timings))


def ground_forms(task: Task, planner: str, follow=None) -> dict[str, SasTask]:
    """pickplan's own grounding of the task in each collision form the planner's members read
    (follow: see pickplan.sas.joint_sas)."""
    forms = dict.fromkeys(CONFIGS[m].sas_collisions for m in planner_config(planner).members)
    return {form: joint_sas(task, form, follow) for form in forms}


def _checked_plan(prepared: Prepared, actions: list[str], optimal: bool, info: PlannerInfo, timings: dict) -> Plan:
    """Decode the planner's actions and check the plan independently; timings gets decode_s and validate_s."""
    steps = steps_from_actions(prepared.task, prepared.pddl.encoding, actions)
    return _checked_steps(prepared, steps, info, timings, optimal)


def _checked_steps(prepared: Prepared, steps: list[dict], info: PlannerInfo, timings: dict,
                   optimal: bool = False) -> Plan:
    start = time.perf_counter()
    # a plan as short as the admissible lower bound is optimal, whichever planner found it
    optimal = optimal or len(steps) == prepared.lower_bound
    plan = plan_from_steps(prepared.task, steps, optimal, info, prepared.lower_bound)
    timings["decode_s"] = time.perf_counter() - start
    start = time.perf_counter()
    try:
        check(plan, prepared.scene, prepared.database)
    except PickplanError as exc:
        raise PlanRejected(f"internal error: the planner's plan failed the independent check: {exc}") from None
    timings["validate_s"] = time.perf_counter() - start
    return plan
