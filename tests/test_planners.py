"""The planners and engines: Fast Downward / SymK configurations and portfolios, prioritized
planning, the allocation proofs, batches, fast's fallbacks and --planner anytime."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest
from conftest import open_db, open_scene, write_scene
from reference.exhaustive import optimal_makespan
from test_around import SIX_PARTS  # six parts in mode 2: optimum 41 steps, lower bound 36

import pickplan
import pickplan.files
import pickplan.planners.prioritized.planner
import pickplan.planners.strategies
from pickplan.cli import main
from pickplan.planners.fast_downward.configs import CONFIGS

PUBLISHED_4_PARTS = {  # the published instance's first four parts; optimum 46 steps in mode 1 (the paper's)
    "arms": [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [600, -150, 180]}],
    "pieces": [
        {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
        {"name": "p2", "pick_mm": [300, 250], "place_mm": [400, -450]},
        {"name": "p3", "pick_mm": [600, -50], "place_mm": [200, 350]},
        {"name": "p4", "pick_mm": [600, 50], "place_mm": [200, -350]},
    ],
}


@pytest.fixture
def published_4_parts(tmp_path, seed_db):
    return write_scene(tmp_path / "published4.yaml", seed_db, mode=1, **PUBLISHED_4_PARTS)


def small_scene(tmp_path):
    return open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3))])


@pytest.mark.parametrize(
    "engine", [*(n for n, c in CONFIGS.items() if c.proves_optimal), "symk:bd,fd:blind", "allocation", "allocation-fd"]
)
def test_every_optimal_engine_proves_the_exhaustive_optimum(tmp_path, engine):
    path = small_scene(tmp_path)
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    solution = pickplan.solve(scene, database=db, engine=engine, time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-2000:]
    assert solution.plan.optimal and solution.plan.makespan == optimal_makespan(scene, db)


@pytest.mark.parametrize("engine", [*(n for n, c in CONFIGS.items() if not c.proves_optimal), "prioritized", "batches"])
def test_every_satisficing_engine_finds_a_valid_plan_without_claiming_optimality(tmp_path, engine):
    path = small_scene(tmp_path)
    solution = pickplan.solve(path, engine=engine, time_limit=120)
    assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY), solution.search.log[-2000:]
    # optimal only where the plan meets the admissible lower bound, which proves it
    assert solution.plan.makespan >= solution.plan.lower_bound
    assert solution.plan.optimal == (solution.plan.makespan == solution.plan.lower_bound)
    assert (solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY) == solution.plan.optimal


@pytest.mark.parametrize("engine", ["symk:bd", "symk:bd-pre"])
def test_the_memory_limit_holds_with_and_without_the_driver(tmp_path, engine):
    """symk:bd's search binary runs without Fast Downward's driver (process.planner_command),
    symk:bd-pre's through it (its preprocessor): both stop at --memory-limit, which SymK's
    decision-diagram tables (about 400 MB) exceed, and say so."""
    solution = pickplan.solve(small_scene(tmp_path), engine=engine, memory_limit_mb=150, time_limit=120)
    assert solution.outcome == pickplan.Outcome.OUT_OF_MEMORY and solution.plan is None, solution.search.log[-2000:]


@pytest.mark.slow
def test_portfolio_reports_the_winner_and_the_other_members(tmp_path):
    solution = pickplan.solve(small_scene(tmp_path), engine="symk:bd,symk:bd-pre", via="files", time_limit=120)
    members = solution.search.stats["members"]
    assert set(members) == {"symk:bd", "symk:bd-pre"}
    assert members[solution.search.stats["winner"]] == "solved-optimally"
    assert solution.search.config == CONFIGS[solution.search.stats["winner"]].label


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["anytime-allocation", "anytime-two-arms"])  # the proof, or LAMA and SymK
def test_anytime_reports_ever_better_valid_plans_and_ends_with_the_optimum(published_4_parts, engine):
    scene = pickplan.load_scene(published_4_parts)
    db = pickplan.load_database(scene.database)
    reported = []

    def on_plan(plan: pickplan.Plan) -> None:
        pickplan.check(plan, scene, db)  # already checked by pickplan; re-checked here as a user would
        reported.append(plan)

    solution = pickplan.solve(scene, database=db, engine=engine, time_limit=240, on_plan=on_plan)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-2000:]
    assert solution.plan.optimal and solution.plan.makespan == 46
    makespans = [p.makespan for p in reported]
    assert makespans and makespans == sorted(set(makespans), reverse=True)  # strictly better each time
    assert makespans[-1] == 46
    assert reported[0].planner.engine == "prioritized"  # two arms: fast's plan comes first
    times = [p.planner.time_s for p in reported]
    assert times == sorted(times)


# Two parts in mode 2: prioritized planning's plan (fast's first) takes 19 steps, the optimum 18.
# Prioritized planning alone stops at 19 steps here (close enough to the busier arm's tour); asked
# for a plan as short as the lower bound, 18, it lets the other arm lead too and finds one.
AT_THE_BOUND_WITH_THE_OTHER_ARM_LEADING = {
    "arms": [{"name": "right", "start_mm": [300, -450, 180]}, {"name": "left", "start_mm": [500, 250, 180]}],
    "pieces": [
        {"name": "p0", "pick_mm": [500, -250], "place_mm": [200, 450]},
        {"name": "p1", "pick_mm": [400, -50], "place_mm": [400, -150]},
    ],
}
# Prioritized planning's best is 18 steps, the optimum 17, the lower bound 14.
PRIORITIZED_SHORT_OF_OPTIMAL = {
    "arms": [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [500, -150, 180]}],
    "pieces": [
        {"name": "p0", "pick_mm": [300, -450], "place_mm": [500, 250]},
        {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, -150]},
    ],
}


def test_the_joint_searches_find_what_prioritized_planning_misses_and_anytime_reports_both(tmp_path, seed_db):
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=2, **PRIORITIZED_SHORT_OF_OPTIMAL)
    prioritized = pickplan.solve(scene, engine="prioritized")
    assert prioritized.plan.makespan == 18 and not prioritized.plan.optimal  # guard: not the best plan here
    reported = []
    solution = pickplan.solve(scene, planner="anytime", time_limit=120, on_plan=reported.append)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and solution.plan.makespan == 17
    # prioritized planning's plans as its allocations come (which comes first depends on timing), then the optimum
    makespans = [p.makespan for p in reported]
    assert makespans == sorted(set(makespans), reverse=True) and makespans[-2:] == [18, 17]
    # (18 is above FAST_JOINT_SLACK times the bound: fast's joint search over the best allocations finds 17)
    assert [p.planner.engine for p in reported] == ["prioritized"] * (len(reported) - 1) + ["best-allocations"]
    assert solution.search.engine == "allocation"  # (and the proof shows that none is shorter)
    optimal = pickplan.solve(scene, planner="optimal", time_limit=120)
    assert optimal.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and optimal.plan.makespan == 17
    assert optimal.plan.lower_bound == 14


def test_optimal_and_fast_take_prioritized_planning_s_plan_at_the_lower_bound(tmp_path, seed_db):
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=2, **AT_THE_BOUND_WITH_THE_OTHER_ARM_LEADING)
    assert pickplan.solve(scene, engine="prioritized").plan.makespan == 19  # guard: alone it stops above the bound
    optimal = pickplan.solve(scene, planner="optimal", time_limit=120)
    assert optimal.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and optimal.plan.makespan == 18
    assert optimal.plan.lower_bound == 18 and optimal.search.stats["plan to beat"] == 18
    assert optimal.search.config == "prioritized's plan, as short as the lower bound"
    fast = pickplan.solve(scene, planner="fast", time_limit=120)
    assert fast.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and fast.plan.makespan == 18
    assert fast.search.engine == "prioritized" and fast.plan.planner.strategy == "fast-two-arms"


# Ten parts in mode 3, among the longest proofs of ten parts: optimal proves 65 steps in
# seconds (docs/performance.md).
TEN_PARTS = {
    "arms": [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [600, 150, 180]}],
    "pieces": [
        {"name": f"p{n}", "pick_mm": pick, "place_mm": place}
        for n, (pick, place) in enumerate(
            [
                ([600, -150], [300, 150]),
                ([500, 250], [400, 150]),
                ([400, -250], [300, 50]),
                ([300, 150], [200, -350]),
                ([600, 150], [400, -50]),
                ([400, 250], [300, -250]),
                ([400, 150], [400, -350]),
                ([500, 50], [500, -450]),
                ([600, 50], [500, -150]),
                ([600, -50], [400, -150]),
            ]
        )
    ],
}


# A random instance of 11 parts (mode 3): optimal proves 65 steps in about 0.5 s (allocation-fd,
# with Fast Downward, in about 3 s); fast's batches (beyond 10 parts) give 77.
ELEVEN_PARTS = {
    "arms": [{"name": "right", "start_mm": [300, 250, 180]}, {"name": "left", "start_mm": [500, 350, 180]}],
    "pieces": [
        {"name": f"p{n}", "pick_mm": pick, "place_mm": place}
        for n, (pick, place) in enumerate(
            [
                ([500, 50], [400, 450]),
                ([400, -350], [600, -250]),
                ([300, -350], [400, 150]),
                ([300, 450], [400, -150]),
                ([400, -150], [200, -450]),
                ([200, 350], [600, 250]),
                ([500, -150], [500, 50]),
                ([300, 150], [400, 250]),
                ([500, 250], [200, 450]),
                ([300, -250], [300, 450]),
                ([500, -250], [400, -450]),
            ]
        )
    ],
}


@pytest.mark.parametrize("parts", [TEN_PARTS, ELEVEN_PARTS])
def test_optimal_cut_short_ends_without_a_plan_and_names_what_keeps_one(tmp_path, seed_db, capsys, parts):
    """optimal makes no plan the proof does not need (the prioritized plan counts only at the lower bound,
    whatever the number of parts): stopped by its time limit long before the proof, it ends
    without a plan (exit 4) and says which planner keeps the best plan found within a limit."""
    path = write_scene(tmp_path / "s.yaml", seed_db, mode=3, **parts)
    assert main(["solve", str(path), "-o", str(tmp_path / "out"), "--time-limit", "0.1"]) == 4
    assert "--planner anytime keeps the best plan found within the limit" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


# Ten parts in mode 3: prioritized planning on the balanced allocation alone gives 88 steps
# (the other arm's tour there admits no plan at all), over its allocations 61-62; optimum 61.
NEEDS_SEVERAL_ALLOCATIONS = {
    "arms": [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [500, -150, 180]}],
    "pieces": [
        {"name": f"p{n}", "pick_mm": pick, "place_mm": place}
        for n, (pick, place) in enumerate(
            [
                ([400, -50], [400, 250]),
                ([400, -150], [200, 450]),
                ([200, 350], [300, 350]),
                ([300, -150], [400, 50]),
                ([400, 250], [400, -50]),
                ([400, 150], [200, -350]),
                ([600, -50], [300, 250]),
                ([300, 450], [400, -150]),
                ([300, 350], [300, 450]),
                ([400, 450], [500, 250]),
            ]
        )
    ],
}


def test_anytime_reports_prioritized_plans_allocation_by_allocation(tmp_path, seed_db):
    """anytime's first plans are fast's: prioritized planning over its allocations, each
    allocation's plan reported as soon as it is shorter than all before (not only once all
    are planned)."""
    from pickplan.planners.prioritized.planner import solve_prioritized

    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=3, **NEEDS_SEVERAL_ALLOCATIONS)
    several = solve_prioritized(pickplan.prepare(scene))
    one_allocation = solve_prioritized(pickplan.prepare(scene), allocations_tried=1)
    assert one_allocation.plan.makespan > 1.2 * several.plan.makespan  # guard: one allocation is far off here
    callers = []
    solve_prioritized(pickplan.prepare(scene), on_plan=lambda plan: callers.append(threading.current_thread()))
    assert callers and threading.main_thread() not in callers  # from its threads, as each allocation ends
    reported = []
    solution = pickplan.solve(scene, planner="anytime", time_limit=120, on_plan=reported.append)
    prioritized_plans = [p for p in reported if p.planner.engine == "prioritized"]
    assert prioritized_plans and reported[: len(prioritized_plans)] == prioritized_plans  # they come first
    assert all("(one allocation)" in p.planner.config for p in prioritized_plans)
    assert prioritized_plans[-1].makespan <= 1.1 * solution.plan.makespan and solution.plan.optimal
    makespans = [p.makespan for p in reported]
    assert makespans == sorted(set(makespans), reverse=True)  # each shorter than all before
    loaded = pickplan.load_scene(scene)
    for plan in reported:
        pickplan.check(plan, loaded, pickplan.load_database(loaded.database))


# Two parts in mode 2: p1 goes where the right arm starts, p0 beside it.
PLACES_AT_A_START = {
    "arms": [{"name": "right", "start_mm": [300, -150, 180]}, {"name": "left", "start_mm": [400, 150, 180]}],
    "pieces": [
        {"name": "p0", "pick_mm": [500, 150], "place_mm": [400, -150]},
        {"name": "p1", "pick_mm": [600, -150], "place_mm": [300, -150]},
    ],
}


def test_prioritized_planning_skips_only_tours_that_no_plan_can_follow(tmp_path, seed_db):
    """Where the leader's tour, waits and all, is never clear of a waypoint the other arm must
    pick or drop at for four step ends in a row, prioritized planning does not plan around it:
    here A* (the reference for the searches around a tour) finds no plan around every such
    tour, and one around the others."""
    from reference.around_astar import reference_around

    from pickplan.planners.prioritized.planner import _leaves_room, tour_alone

    task = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **PLACES_AT_A_START)).task
    skipped = followed = 0
    for leader in (0, 1):
        for parts in ([], ["p0"], ["p1"], ["p0", "p1"]):  # the leader's
            tour = tour_alone(task, leader, [p for p in task.parts if p.name in parts])
            if tour is None:
                continue
            others = [p for p in task.parts if p.name not in parts]
            around, result = reference_around(task, leader, tour, 60, 2000)
            if not _leaves_room(task, leader, tour, others):
                assert around is None and result.outcome == pickplan.Outcome.UNSOLVABLE, (leader, parts)
                skipped += 1
            followed += around is not None
    assert skipped >= 3 and followed >= 1  # guard: both kinds occur


def test_prioritized_planning_stops_where_it_cannot_beat_a_given_length(tmp_path, seed_db):
    """solve_prioritized(shorter_than=N): only a plan of fewer than N steps counts (optimal's plan
    to beat must be at the lower bound): the searches around a tour stop at that layer."""
    from pickplan.planners.prioritized.planner import solve_prioritized

    prepared = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **SIX_PARTS))
    assert solve_prioritized(prepared).plan.makespan == 41 and prepared.lower_bound == 36
    assert solve_prioritized(prepared, shorter_than=42).plan.makespan == 41
    refused = solve_prioritized(prepared, shorter_than=41)
    assert refused.plan is None and refused.outcome == pickplan.Outcome.NO_PLAN
    assert refused.search.config.endswith("no plan shorter than 41 steps"), refused.search.config
    assert refused.search.stats["allocations tried"] == 1
    skipped = solve_prioritized(prepared, shorter_than=prepared.lower_bound)  # no allocation's bound is below it
    assert skipped.plan is None and skipped.search.stats["allocations tried"] == 0


def test_prioritized_planning_says_it_ran_out_of_time_when_its_searches_stop_at_the_limit(tmp_path, seed_db):
    from pickplan.planners.prioritized.planner import solve_prioritized

    prepared = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **SIX_PARTS))
    stopped = solve_prioritized(prepared, time_limit=0)
    assert stopped.plan is None and stopped.outcome == pickplan.Outcome.TIMEOUT
    assert stopped.search.config.endswith("out of time"), stopped.search.config
    assert solve_prioritized(prepared, time_limit=60).plan.makespan == 41


# Prioritized planning's best is 37 steps, within FAST_JOINT_SLACK of the lower bound, 34; the optimum is 36.
NEAR_THE_BOUND_SHORT_OF_OPTIMAL = {
    "arms": [{"name": "right", "start_mm": [300, -450, 180]}, {"name": "left", "start_mm": [400, -50, 180]}],
    "pieces": [
        {"name": f"p{n}", "pick_mm": pick, "place_mm": place}
        for n, (pick, place) in enumerate(
            [
                ([600, -350], [300, -150]),
                ([500, -250], [500, 50]),
                ([400, -150], [300, 150]),
                ([500, -50], [200, 450]),
                ([500, 450], [400, -150]),
            ]
        )
    ],
}


def test_optimal_reports_the_bound_its_proof_has_reached(tmp_path, seed_db):
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=2, **NEAR_THE_BOUND_SHORT_OF_OPTIMAL)
    bounds = []
    solution = pickplan.solve(scene, planner="optimal", on_bound=bounds.append)
    assert solution.plan.optimal and solution.plan.makespan == 36 and solution.plan.lower_bound == 34
    assert bounds == sorted(bounds) and bounds[0] == 34 and 34 < bounds[-1] <= 36, bounds


def test_fast_proves_the_optimum_of_a_few_parts_within_its_budget(tmp_path, seed_db, monkeypatch):
    """Up to FAST_PROOF_PARTS parts fast gives the allocation proof FAST_PROOF_S after the
    prioritized plan: here it finds the optimum prioritized planning misses; with no time for
    it, or too many parts, the prioritized plan stands, unproven (and says why)."""
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=2, **NEAR_THE_BOUND_SHORT_OF_OPTIMAL)
    fast = pickplan.solve(scene, planner="fast", time_limit=120)
    assert fast.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and fast.plan.makespan == 36
    assert fast.search.config.startswith("prioritized's plan to beat, then breadth first"), fast.search.config
    assert fast.search.stats["plan to beat"] == 37
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PROOF_S", 0)
    unproven = pickplan.solve(scene, planner="fast", time_limit=120)
    assert unproven.outcome == pickplan.Outcome.SOLVED and unproven.plan.makespan == 37
    assert not unproven.plan.optimal and unproven.search.config.endswith("unfinished after 0 s")
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PROOF_PARTS", 1)
    many = pickplan.solve(scene, planner="fast", time_limit=120)
    assert many.plan.makespan == 37 and many.search.config.startswith("parts allocated to the arms")
    loaded = pickplan.load_scene(scene)
    for solution in (fast, unproven, many):
        pickplan.check(solution.plan, loaded, pickplan.load_database(loaded.database))


def test_a_search_reports_its_f_layer_and_the_least_heuristic_value_it_met(tmp_path, seed_db):
    """What allocation-fd's scheduler reads from a running search's log (process.PlannerRun):
    the f layers climb to the plan's cost, and the least heuristic value met falls to 0 at the
    goal."""
    import time

    from pickplan.encodings.sas import COST_PER_STEP
    from pickplan.planners.fast_downward.portfolio import ground_forms
    from pickplan.planners.fast_downward.process import PlannerRun

    task = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **SIX_PARTS)).task
    sas = ground_forms(task, [CONFIGS["fd:arm-pdbs"]])["flags"]
    (tmp_path / "task.sas").write_text(sas.text)
    run = PlannerRun.start(CONFIGS["fd:arm-pdbs"], [tmp_path / "task.sas"], tmp_path / "run", 2000, sas)
    layers, least = [], []
    while not run.poll():
        layers.append(run.f_layer())
        least.append(run.least_h())
        time.sleep(0.01)
    assert run.new_plans() and run.f_layer() == COST_PER_STEP * 41 and run.least_h() == 0
    seen = [x for x in layers if x is not None]
    assert seen == sorted(seen) and [x for x in least if x is not None] == sorted(
        [x for x in least if x is not None], reverse=True
    )
    run.kill()


def test_a_pass_gives_the_least_plan_its_searches_find(tmp_path, seed_db):
    """Two searches side by side in one pass for a plan shorter than 50: the allocation whose
    bound is 49 holds a plan of 49 steps, found almost at once; the other (bound 36) holds
    the optimum, 41, found later. The first plan only lowers the other search's bound."""
    from pickplan.planners.allocation.joint_search import ArmStates
    from pickplan.planners.allocation.prove import run_pass
    from pickplan.planners.bounds import allocation_bounds

    task = pickplan.prepare(write_scene(tmp_path / "six.yaml", seed_db, mode=2, **SIX_PARTS)).task
    allocations = allocation_bounds(task)
    quick, least = (int(np.flatnonzero(allocations.bounds == bound)[0]) for bound in (49, 36))

    def group(d):
        return [
            (
                d,
                *(
                    ArmStates(task, arm, [p for p, a in zip(allocations.parts, allocations.arm_of[d]) if a == arm])
                    for arm in (0, 1)
                ),
            )
        ]

    plan, searches, stopped = run_pass(task, [group(quick), group(least)], 50, 36, None, None)
    assert stopped is None and len(plan) == 41


@pytest.mark.parametrize("knob,value", [("ALIVE_PER_CORE", 1), ("PARKED_SHARE", 0.0001)])
def test_allocation_fd_still_proves_the_optimum_with_few_searches_alive(tmp_path, seed_db, monkeypatch, knob, value):
    """One search alive per core (the others wait to start), or no memory for paused searches
    (each is killed, and its allocation starts again, deeper, once the others are settled)."""
    import pickplan.planners.allocation.fast_downward
    from pickplan.planners.bounds import allocation_bounds

    monkeypatch.setattr(pickplan.planners.allocation.fast_downward, knob, value)
    task = pickplan.prepare(write_scene(tmp_path / "six.yaml", seed_db, mode=2, **SIX_PARTS)).task
    proof = pickplan.planners.allocation.fast_downward.prove(task, allocation_bounds(task), None, memory_limit_mb=2000)
    assert proof.proven and proof.makespan == 41, proof.stats
    if knob == "PARKED_SHARE":
        assert proof.stats["sent back"] > 0, proof.stats


def test_anytime_cli_keeps_a_validated_plan_on_disk_at_every_write(published_4_parts, tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    written = pickplan.files.write_files
    on_disk = []

    def write_then_validate(outdir, files):
        paths = written(outdir, files)
        on_disk.append(json.loads((out / "plan.json").read_text())["makespan"])
        assert main(["validate", str(out / "plan.json"), "--scene", str(published_4_parts)]) == 0
        return paths

    monkeypatch.setattr(pickplan.files, "write_files", write_then_validate)
    assert main(["solve", str(published_4_parts), "-o", str(out), "--planner", "anytime", "--time-limit", "240"]) == 0
    lines = capsys.readouterr().out.splitlines()
    progress = [line for line in lines if line.startswith("plan: makespan ")]
    makespans = [int(line.split()[2]) for line in progress]
    assert makespans and all(a > b for a, b in zip(makespans, makespans[1:])), progress  # each one better
    assert lines[-1].startswith("makespan 46 steps") and "optimal (proven)" in lines[-1]
    assert len(on_disk) == len(progress) + 1 and on_disk[-1] == 46  # every better plan, then the final one
    assert json.loads((out / "plan.json").read_text())["optimal"] is True


def test_anytime_refuses_the_up_route_instead_of_losing_its_plans(tmp_path, capsys):
    """UP's solve() returns one final plan; LAMA's iterated plans would be lost there."""
    scene = open_scene(tmp_path, [((0, 0), (1, 3))], mode=1)
    args = ["solve", str(scene), "-o", str(tmp_path / "out"), "--engine", "fd:lama,symk:bd", "--via", "up"]
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--via sas or files" in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("planner", ["optimal", "fast", "anytime"])
def test_a_route_never_changes_the_strategy(tmp_path, capsys, planner):
    """--via picks how Fast Downward reads the task; where the strategy runs none (two arms,
    a few parts: pickplan's own searches), another route is an error, not another algorithm."""
    scene = open_scene(tmp_path, [((0, 0), (1, 3))], mode=1)
    code = main(["solve", str(scene), "-o", str(tmp_path / "out"), "--planner", planner, "--via", "files"])
    err = capsys.readouterr().err.strip()
    if planner == "fast":  # its fallback, LAMA, reads the task by the route
        assert code == 0, err
        return
    assert code == 2 and "--via files" in err and "--engine symk:bd" in err and "\n" not in err, err
    assert not (tmp_path / "out").exists()


def test_batches_chain_valid_batches_in_an_order_that_keeps_places_free(tmp_path):
    # c's place is a's pick: a must be moved before c, whatever the scene order says
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    best = optimal_makespan(scene, db)
    makespans = {}
    for size in (1, 2, 3):
        solution = pickplan.solve(scene, database=db, engine="batches", batch_size=size, time_limit=120)
        order = solution.search.stats["order"]
        assert order.index("a") < order.index("c")
        assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
        assert solution.plan.optimal == (solution.plan.makespan == solution.plan.lower_bound)
        assert solution.plan.makespan == sum(solution.search.stats["batches"]) >= best
        pickplan.check(solution.plan, scene, db)  # the chained plan is a plan of the full scene
        makespans[size] = solution.plan.makespan
    assert makespans[3] == best  # one batch holding every part is the optimum


def test_batches_refuse_parts_waiting_for_each_other(tmp_path, capsys):
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 2), (0, 1))])  # each lies where the other must go
    code = main(["solve", str(path), "-o", str(tmp_path / "out"), "--engine", "batches"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "cycle" in err and len(err.splitlines()) == 1, err


def test_prioritized_planning_plans_the_other_arm_around_the_busier_arms_tour(tmp_path, seed_db):
    path = write_scene(tmp_path / "published4.yaml", seed_db, mode=4, **PUBLISHED_4_PARTS)
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    best = pickplan.solve(scene, database=db).plan.makespan
    solution = pickplan.solve(scene, database=db, engine="prioritized", time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED and not solution.plan.optimal
    assert "made around" in solution.search.config
    pickplan.check(solution.plan, scene, db)
    assert solution.plan.makespan >= best >= max(t for t in solution.search.stats["tours"] if t is not None) > 0
    assert solution.plan.lower_bound <= best


def alone(task, arm: int, parts: list[str]):
    """The task of one arm by itself: only the named parts, the other arm parked at its start
    (it may not move or grip), no collisions between them. Its optimal plans are the arm's
    least tours."""
    from dataclasses import replace

    import numpy as np

    other = task.arms[1 - arm]
    parked = np.zeros_like(other.usable)
    parked[task.grid.flat(other.start)] = True
    arms = list(task.arms)
    arms[1 - arm] = replace(other, usable=parked, grip=np.zeros_like(other.grip))
    used = arms[0].usable | arms[1].usable
    return replace(
        task,
        arms=tuple(arms),
        parts=tuple(p for p in task.parts if p.name in parts),
        moves=task.moves[used[task.moves[:, 0]] & used[task.moves[:, 1]]],
        clear={(0, 1): np.outer(arms[0].usable, arms[1].usable)},
        clear_unless_swap={(0, 1): np.zeros((len(used), len(used)), bool)},
    )


@pytest.mark.parametrize("which", ["published 4 parts, mode 4", "a part lies at another's place"])
def test_prioritized_planning_tours_are_each_arms_least_tour_alone(tmp_path, seed_db, which):
    """Prioritized planning takes each arm's tour from the tour bound's Held-Karp table instead of searching:
    for every set of parts an arm can carry, the tour is a tour (moves the mode allows, every
    part picked and dropped at its waypoints in three phases, a part lying at another's place
    picked before that one is dropped) and as short as A*'s optimum on the arm's task alone."""
    import itertools

    from pickplan.encodings.decode import steps_from_actions
    from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
    from pickplan.planners.prioritized.planner import tour_alone
    from pickplan.task.task import arm_moves

    if which.startswith("published"):
        path = write_scene(tmp_path / "s.yaml", seed_db, mode=4, **PUBLISHED_4_PARTS)
    else:  # c's place is a's pick
        path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    task = pickplan.prepare(path).task
    pieces = {p.name: p for p in task.parts}
    checked = 0
    for arm, spec in enumerate(task.arms):
        moves = {tuple(m) for m in arm_moves(task.moves, spec).tolist()}
        carried = [p.name for p in task.parts if spec.name in p.carriers]
        for size in range(1, len(carried) + 1):
            for parts in itertools.combinations(carried, size):
                steps = tour_alone(task, arm, [pieces[name] for name in parts])
                here, held, picked, dropped = spec.start, None, [], []
                for kind, phase, part, cell in steps:
                    if kind == "move":
                        assert (task.grid.flat(here), task.grid.flat(cell)) in moves
                    else:
                        assert cell == here == (pieces[part].pick if kind == "pick" else pieces[part].place)
                    if (kind, phase) == ("pick", 3):
                        assert held is None
                        held = part
                        picked.append(part)
                    if (kind, phase) == ("drop", 3):
                        assert held == part
                        held = None
                        dropped.append(part)
                    here = cell
                assert sorted(dropped) == sorted(parts) == sorted(picked)
                for part in parts:  # a part lying at another one's place leaves before that one comes
                    for other in parts:
                        if pieces[other].place == pieces[part].pick:
                            assert picked.index(part) < dropped.index(other)
                sub = alone(task, arm, list(parts))
                result = run_planner(
                    None, [CONFIGS["fd:arm-pdbs"]], 120, None, "sas", ground_forms(sub, [CONFIGS["fd:arm-pdbs"]])
                )
                assert len(steps) == len(steps_from_actions(sub, "joint", result.actions)), (spec.name, parts)
                checked += 1
    assert checked >= 6


def test_prioritized_planning_refuses_more_parts_per_arm_than_its_tours_take(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(
        pickplan.planners.prioritized.planner, "MAX_TOUR_PARTS", 1
    )  # a small cell: 3 parts are too many for one arm
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    out = tmp_path / "out"
    code = main(["solve", str(path), "-o", str(out), "--engine", "prioritized"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "at most 1 parts per arm" in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def sas_structure_errors(text: str) -> list[str]:
    """What Fast Downward's search assumes of a SAS task and does not check itself: every value
    within its variable's domain, and no operator naming a variable both as a prevail
    condition and in an effect (its pattern databases crash on that)."""
    lines, errors, domains, n = text.split("\n"), [], [], 0
    while n < len(lines):
        if lines[n] == "begin_variable":
            domains.append(int(lines[n + 3]))
        if lines[n] == "begin_operator":
            name, prevails = lines[n + 1], int(lines[n + 2])
            prevail = [tuple(map(int, line.split())) for line in lines[n + 3 : n + 3 + prevails]]
            n += 3 + prevails
            effects = [list(map(int, line.split()))[-3:] for line in lines[n + 1 : n + 1 + int(lines[n])]]
            touched = [v for v, _ in prevail] + [v for v, _, _ in effects]
            if len(touched) != len(set(touched)):
                errors.append(f"{name}: a variable twice")
            if not all(0 <= x < domains[v] for v, x in prevail) or not all(
                -1 <= pre < domains[v] and 0 <= post < domains[v] for v, pre, post in effects
            ):
                errors.append(f"{name}: a value out of its domain")
        n += 1
    return errors


@pytest.mark.slow
def test_the_arm_following_its_optimal_tour_leaves_the_optimum_to_the_other(tmp_path, seed_db):
    """The task of the reference search around a tour (joint_sas with follow=): one arm tied to
    its steps of an optimal plan, the other planned around it. That plan is still possible and
    nothing shorter is (a plan of the tied task is one of the full task), so both blind A* and
    A* on the per-arm pattern databases must prove the same optimum; the task is well formed in
    every form."""
    from pickplan.encodings.decode import steps_from_actions
    from pickplan.encodings.sas import COLLISION_FORMS, joint_sas
    from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
    from pickplan.task.step_model import PDDL_KINDS

    prepared = pickplan.prepare(write_scene(tmp_path / "published4.yaml", seed_db, mode=4, **PUBLISHED_4_PARTS))
    task = prepared.task
    best = pickplan.solve(prepared, engine="symk:bd", time_limit=120)  # one search: its actions
    assert best.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    steps = steps_from_actions(task, "joint", best.search.actions)
    follow = [
        (PDDL_KINDS[(kind, phase)], part, task.grid.flat(cell))
        for kind, phase, part, cell in (step["left"] for step in steps)
    ]
    for form in COLLISION_FORMS:
        assert sas_structure_errors(joint_sas(task, form, follow).text) == [], form
        assert sas_structure_errors(joint_sas(task, form).text) == [], form
    for name in ("fd:blind", "fd:arm-pdbs"):
        grounded = ground_forms(task, [CONFIGS[name]], follow)
        result = run_planner(None, [CONFIGS[name]], 120, 2000, "sas", grounded)
        assert result.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, result.log[-2000:]
        assert len(steps_from_actions(task, "joint", result.actions)) == best.plan.makespan
    patterns = grounded["flags"].arm_patterns
    assert len(patterns) == 2 and len(patterns[1]) == 2  # the tied arm: its turn and progress


def test_sas_tasks_with_swap_guards_are_well_formed(tmp_path):
    from pickplan.encodings.sas import COLLISION_FORMS, joint_sas

    task = pickplan.prepare(open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3))], swaps="forbid")).task
    assert task.swap_guards()
    for form in COLLISION_FORMS:
        assert sas_structure_errors(joint_sas(task, form).text) == [], form


@pytest.mark.parametrize("engine", ["prioritized", "fast-two-arms", "anytime-allocation", "allocation", "batches"])
def test_every_part_already_placed_is_a_plan_of_no_steps(tmp_path, engine):
    solution = pickplan.solve(open_scene(tmp_path, [((0, 1), (0, 1))]), engine=engine, time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY and solution.plan.makespan == 0


def test_prioritized_planning_waits_where_the_tours_would_collide(tmp_path, seed_db):
    """The other arm is planned around the leader's tour in the order it would take its parts
    alone; some arm waits where the tours would collide."""
    path = write_scene(tmp_path / "published4.yaml", seed_db, mode=1, **PUBLISHED_4_PARTS)
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    solution = pickplan.solve(scene, database=db, engine="prioritized", time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED and "in the order it would take alone" in solution.search.config
    pickplan.check(solution.plan, scene, db)
    tours = solution.search.stats["tours"]
    assert solution.plan.makespan >= 46 > max(tours) > 0  # 46: the optimum; the tours collide, some arm waits
    assert any(frame.arms[a.name].action == "stay" for frame in solution.plan.frames for a in scene.arms)


@pytest.mark.parametrize(
    "cells", [[((0, 1), (1, 2)), ((1, 0), (0, 3))], [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))]]
)
def test_prioritized_planning_never_beats_the_exhaustive_optimum(tmp_path, cells):
    # the second cell: c's place is a's pick, so c's drop must wait for a's pick (carried by either arm)
    path = open_scene(tmp_path, cells)
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    solution = pickplan.solve(scene, database=db, engine="prioritized", time_limit=120)
    assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
    pickplan.check(solution.plan, scene, db)
    assert solution.plan.makespan >= optimal_makespan(scene, db)


def corridor_scene(folder, left_reach=((0, 2), (0, 3), (1, 3))):
    """One part, from (0, 1) to the left arm's start (1, 3), mode 1. The right arm's least tour
    runs up the column i = 0 and over to (1, 3); the left arm, which must leave (1, 3) for the
    drop, may stand only at left_reach: by default in that column, so it blocks every way of
    the tour (nor can it carry the part). A plan exists all the same: the right arm comes
    round by (1, 1) and (1, 2) while the left arm waits in the column."""
    db = open_db(nx=2, ny=4)
    db.reach["left"][:] = False
    for i, j in left_reach:
        db.reach["left"][i, j, 0] = True
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[{"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 3)}],
    )


def test_prioritized_planning_says_no_plan_where_none_follows_its_tours(tmp_path, capsys):
    path = corridor_scene(tmp_path)
    scene = pickplan.load_scene(path)
    assert optimal_makespan(scene, pickplan.load_database(scene.database)) is not None  # a plan exists
    out = tmp_path / "out"
    code = main(["solve", str(path), "-o", str(out), "--engine", "prioritized"])
    err = capsys.readouterr().err.strip()
    assert code == 6 and "without a plan" in err, err
    assert not (out / "plan.json").exists()


def test_prioritized_planning_plans_another_allocation_where_the_first_ones_tours_never_fit(tmp_path):
    # the left arm may also carry the part (its column reaches the pick), but the right arm's
    # work is less: that allocation comes first, and no plan follows its tour (the test above)
    path = corridor_scene(tmp_path, left_reach=((0, 1), (0, 2), (0, 3), (1, 3)))
    solution = pickplan.solve(path, engine="prioritized", time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED
    assert solution.search.stats["allocations tried"] == 2 and solution.search.stats["tours"] == [0, 12]
    scene = pickplan.load_scene(path)
    pickplan.check(solution.plan, scene, pickplan.load_database(scene.database))


def test_prioritized_planning_gives_no_plan_for_an_allocation_an_arm_cannot_deliver(tmp_path):
    from pickplan.planners.bounds import Candidate
    from pickplan.planners.prioritized.planner import _plan_allocation, _Shortest

    prepared = pickplan.prepare(corridor_scene(tmp_path))  # only the right arm reaches part a
    tried = _plan_allocation(prepared, Candidate({"a": 1}, [0.0, 0.0], None), None, _Shortest(), lambda *plan: None)
    assert tried.steps is None and tried.tours == [0, None] and not tried.timed_out


def test_fast_falls_back_to_lama_where_prioritized_planning_refuses_the_parts(tmp_path, monkeypatch):
    monkeypatch.setattr(
        pickplan.planners.prioritized.planner, "MAX_TOUR_PARTS", 1
    )  # every allocation gives some arm two parts
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PROOF_PARTS", 0)  # as with the many parts this happens with
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_JOINT_S", 0)  # (and its joint search out of time)
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    solution = pickplan.solve(path, planner="fast", time_limit=120)
    assert solution.plan is not None and solution.search.config == CONFIGS["fd:lama-first"].label
    scene = pickplan.load_scene(path)
    pickplan.check(solution.plan, scene, pickplan.load_database(scene.database))


def test_fast_plans_by_the_joint_search_where_no_plan_follows_prioritized_planning(tmp_path, monkeypatch):
    path = corridor_scene(tmp_path)  # no plan follows prioritized planning's tours (the test above)
    scene = pickplan.load_scene(path)
    optimum = optimal_makespan(scene, pickplan.load_database(scene.database))
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PROOF_PARTS", 0)  # (no proof after it)
    joint = pickplan.solve(path, planner="fast", time_limit=120)
    assert joint.search.engine == "best-allocations" and joint.plan.makespan == optimum  # (one allocation here)
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_JOINT_S", 0)  # out of time: LAMA's plan
    solution = pickplan.solve(path, planner="fast", time_limit=120)
    assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
    assert solution.search.config == CONFIGS["fd:lama-first"].label
    for plan in (joint.plan, solution.plan):
        pickplan.check(plan, scene, pickplan.load_database(scene.database))


def no_plan_at_the_bound(monkeypatch) -> None:
    """fast's first try, a plan as short as the lower bound, finds none (on these small cells it
    would: the tests below are about what fast does then)."""
    strategies = pickplan.planners.strategies

    def none(prepared, time_limit, on_plan=None):
        return strategies.combined_failure(prepared, pickplan.Outcome.NO_PLAN, "prioritized", "none", 0.0, {})

    monkeypatch.setattr(strategies, "_plan_at_bound", none)


def test_fast_solves_many_parts_in_batches_by_prioritized_planning(tmp_path, monkeypatch):
    no_plan_at_the_bound(monkeypatch)
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PRIORITIZED_PARTS", 2)  # "many" for a small cell
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_BATCH", 2)
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_JOINT_S", 0)  # (its joint search out of time)
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    solution = pickplan.solve(path, planner="fast", time_limit=120)
    assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
    assert "2 parts per batch" in solution.search.config and "prioritized" in solution.search.config, (
        solution.search.config
    )
    scene = pickplan.load_scene(path)
    pickplan.check(solution.plan, scene, pickplan.load_database(scene.database))


def test_fast_batches_travel_in_the_layers_of_the_arms_starts(tmp_path, monkeypatch):
    """Many parts: fast's batches keep to the bottom layer where both arms start there (as
    good plans, several times cheaper on a fine grid); the plan is valid in the scene with
    all its layers."""
    no_plan_at_the_bound(monkeypatch)
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PRIORITIZED_PARTS", 2)
    db = open_db(nx=2, ny=4, nz=2)
    folder = db.write(tmp_path / "db")
    path = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=4,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[
            {"name": n, "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)}
            for n, (pick, place) in zip("abc", [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
        ],
    )
    solution = pickplan.solve(path, planner="fast", time_limit=120)
    assert solution.plan is not None
    assert "per batch, travelling in the bottom 1 of 2 layers" in solution.search.config, solution.search.config
    assert {frame.arms[arm].cell[2] for frame in solution.plan.frames for arm in ("right", "left")} == {0}
    scene = pickplan.load_scene(path)
    pickplan.check(solution.plan, scene, pickplan.load_database(scene.database))


def test_fast_batches_take_every_layer_where_the_bottom_one_cuts_a_part_off(tmp_path, monkeypatch):
    """The right arm reaches its part only over the gap in the bottom layer at (0, 1): batches
    kept to the bottom layer are impossible (a task unsolvable on its face), so fast plans
    them with every layer."""
    monkeypatch.setattr(pickplan.planners.strategies, "FAST_PRIORITIZED_PARTS", 0)
    db = open_db(nx=2, ny=4, nz=2)
    db.reach["right"][1] = False
    db.reach["right"][0, 1, 0] = False
    db.reach["left"][0] = False
    folder = db.write(tmp_path / "db")
    path = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=4,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[{"name": "a", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 3)}],
    )
    solution = pickplan.solve(path, planner="fast", time_limit=120)
    assert solution.plan is not None and "travelling in the bottom" not in solution.search.config
    assert any(frame.arms["right"].cell[2] == 1 for frame in solution.plan.frames)
    scene = pickplan.load_scene(path)
    pickplan.check(solution.plan, scene, pickplan.load_database(scene.database))


def test_batches_by_prioritized_planning_are_valid_for_the_full_scene(tmp_path):
    path = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3)), ((1, 1), (0, 1))])
    scene = pickplan.load_scene(path)
    db = pickplan.load_database(scene.database)
    solution = pickplan.solve(scene, database=db, engine="batches", batch_size=2, time_limit=120)
    assert solution.outcome in (pickplan.Outcome.SOLVED, pickplan.Outcome.SOLVED_OPTIMALLY)
    assert "prioritized" in solution.search.config
    pickplan.check(solution.plan, scene, db)
    assert solution.plan.makespan >= optimal_makespan(scene, db)


def test_a_plan_that_meets_the_lower_bound_is_reported_optimal(tmp_path, capsys):
    # one part, nothing in the way: the prioritized plan is as short as the bound, which proves it optimal
    path = open_scene(tmp_path, [((0, 1), (0, 2))], arms=((0, 0), (1, 3)))
    scene = pickplan.load_scene(path)
    solution = pickplan.solve(scene, engine="prioritized")
    assert (
        solution.plan.makespan
        == solution.plan.lower_bound
        == optimal_makespan(scene, pickplan.load_database(scene.database))
    )
    assert solution.plan.optimal and solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    reported = []  # optimal's plan to beat is the prioritized one at the bound: reported, and nothing is searched
    optimal = pickplan.solve(scene, planner="optimal", on_plan=reported.append)
    assert [p.makespan for p in reported] == [optimal.plan.makespan] == [solution.plan.makespan]
    assert optimal.search.config == "prioritized's plan, as short as the lower bound", optimal.search.config
    assert main(["solve", str(path), "-o", str(tmp_path / "out"), "--engine", "prioritized"]) == 0
    assert "optimal (proven: it meets the lower bound)" in capsys.readouterr().out


def test_plan_json_names_the_strategy_and_the_engine_whose_plan_it_is(tmp_path):
    scene = open_scene(tmp_path, [((0, 1), (1, 2)), ((1, 0), (0, 3))])
    fast = pickplan.solve(scene, planner="fast", time_limit=60)
    assert fast.plan.planner.strategy == "fast-two-arms"
    assert fast.plan.planner.engine in ("prioritized", "allocation")
    race = pickplan.solve(scene, engine="symk:bd,fd:blind", time_limit=60)
    assert race.plan.planner.strategy == "symk:bd,fd:blind" and race.plan.planner.engine == "symk:bd,fd:blind (sas)"
    # a plan at the lower bound needs no search: it is the engine's that made it
    one = pickplan.solve(open_scene(tmp_path / "one", [((0, 1), (1, 2))]), planner="anytime", time_limit=60)
    assert one.plan.optimal and one.search.stats["plan to beat"] == one.plan.lower_bound
    assert one.plan.planner.engine == "prioritized" and one.plan.planner.strategy == "anytime-allocation"
    reported = []
    pickplan.solve(scene, planner="anytime", time_limit=60, on_plan=reported.append)
    assert reported and all(p.planner.strategy == "anytime-allocation" for p in reported)


@pytest.mark.parametrize(
    "options,message",
    [
        ({"time_limit": -1}, "--time-limit: must be greater than 0"),
        ({"memory_limit_mb": 0}, "--memory-limit: must be greater than 0"),
        ({"batch_size": 3}, "--batch-size: only --engine batches"),
        ({"planner": "split"}, "'split' is now --engine prioritized"),
        ({"engine": "allocation-fd", "via": "files"}, "takes --via sas only"),
    ],
)
def test_the_api_refuses_what_the_command_line_refuses(tmp_path, options, message):
    with pytest.raises(pickplan.InputError, match=message):
        pickplan.solve(open_scene(tmp_path, [((0, 1), (1, 2))]), **options)


@pytest.mark.parametrize("planner", ["optimal", "fast", "anytime"])
def test_no_time_left_stops_every_planner_at_once(tmp_path, planner):
    """The time limit is one deadline for all the stages of a strategy: with none left, each
    stage stops at once (no stage gets a minimum of its own) and no plan is claimed."""
    import time

    from pickplan.planners.base import Request
    from pickplan.planners.registry import solve_prepared

    prepared = pickplan.prepare(corridor_scene(tmp_path))  # (no plan follows prioritized planning's tours)
    solution = solve_prepared(prepared, planner, request=Request(time_limit=60, deadline=time.perf_counter()))
    assert solution.plan is None and solution.outcome == pickplan.Outcome.TIMEOUT, solution.search.config


def test_the_allocation_proof_stopped_by_the_memory_limit_says_out_of_memory(tmp_path):
    path = corridor_scene(tmp_path)  # (prioritized planning has no plan: the proof must search)
    solution = pickplan.solve(path, engine="allocation", memory_limit_mb=1)  # (below what the process holds)
    assert solution.plan is None and solution.outcome == pickplan.Outcome.OUT_OF_MEMORY, solution.search.config
