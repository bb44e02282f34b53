"""pickplan's proven-optimal makespans equal an independent exhaustive search's,
on small random synthetic cells (every mode, swaps forbidden and allowed)."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from conftest import SyntheticDb, open_db, open_scene, random_db, trade_places_scene, write_scene
from reference.exhaustive import optimal_makespan

import pickplan
from pickplan.planners.registry import STRATEGIES


def random_scene(tmp_path, rng, db: SyntheticDb, mode: int, n_pieces: int, swaps="forbid"):
    cells = [(i, j) for i in range(db.nx) for j in range(db.ny)]
    picks = rng.choice(len(cells), n_pieces, replace=False)
    places = rng.choice(len(cells), n_pieces, replace=False)
    # starts: reachable for their arm and not in collision, so most cases reach the planner
    start_pairs = [
        (a, b)
        for a in cells
        for b in cells
        if db.reach["right"][(*a, 0)]
        and db.reach["left"][(*b, 0)]
        and a != b
        and db.dist[
            np.ravel_multi_index((*a, 0), (db.nx, db.ny, db.nz)), np.ravel_multi_index((*b, 0), (db.nx, db.ny, db.nz))
        ]
        >= 50
    ]
    start_right, start_left = start_pairs[rng.integers(len(start_pairs))]
    folder = db.write(tmp_path / "db")
    return write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=mode,
        swaps=swaps,
        arms=[
            {"name": "right", "start_mm": db.xyz(*start_right, 0)},
            {"name": "left", "start_mm": db.xyz(*start_left, 0)},
        ],
        pieces=[
            {"name": f"p{n}", "pick_mm": db.xy(*cells[a]), "place_mm": db.xy(*cells[b])}
            for n, (a, b) in enumerate(zip(picks, places))
        ],
    )


def compare(scene_path, encoding="auto", via="auto", engine=None):
    scene = pickplan.load_scene(scene_path)
    if engine in STRATEGIES and not STRATEGIES[engine].relays or encoding == "published":
        scene = scene.model_copy(update={"relays": "none"})  # (it hands no part over: both searches without)
    db = pickplan.load_database(scene.database)
    expected = optimal_makespan(scene, db)
    try:
        solution = pickplan.solve(scene, database=db, engine=engine, time_limit=300, encoding=encoding, via=via)
    except pickplan.InputError as exc:
        # rejected before planning: the reference must agree that no plan exists
        assert expected is None, f"pickplan refused a solvable scene ({expected} steps): {exc}"
        return None
    if expected is None:
        assert solution.outcome == pickplan.Outcome.UNSOLVABLE, solution.search.log[-3000:]
    else:
        assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-3000:]
        assert solution.plan.makespan == expected
        assert solution.plan.optimal
        assert solution.plan.lower_bound <= expected  # admissible
    return expected


CASES = [  # (seed, mode, layers, pieces)
    (1, 1, 1, 1),
    (2, 1, 1, 2),
    (3, 2, 1, 1),
    (4, 2, 1, 2),
    (5, 2, 1, 2),
    (6, 3, 2, 1),
    (7, 3, 2, 1),
    (8, 4, 2, 1),
    (9, 4, 2, 1),
    (10, 1, 1, 2),
]


# (encoding, swaps, route, engine; None: --planner optimal's choice): the random cells have
# swap-capable pairs, so swaps forbidden exercise the swap rule of both encodings (joint: its
# swap guards). joint is solved by Fast Downward's translator (files) and by pickplan's own
# grounding (sas) in three of its collision forms: SymK reads the one with axioms, blind A* the
# one with areas, A* on the per-arm pattern databases the one with flags; and by the allocation
# proofs (optimal's choice on two arms, and its Fast Downward reference).
SYMK_PAIR = "symk:bd,symk:bd-pre"
ROUTES = [
    ("substep", "forbid", "files", None),
    ("substep", "allow", "files", None),
    ("joint", "allow", "files", SYMK_PAIR),
    ("joint", "forbid", "files", SYMK_PAIR),
    *(
        ("joint", swaps, via, engine)
        for swaps in ("allow", "forbid")
        for via, engine in (
            ("auto", None),
            ("auto", "allocation-fd"),
            ("sas", "symk:bd"),
            ("sas", "fd:blind"),
            ("sas", "fd:arm-pdbs"),
        )
    ),
]


@pytest.mark.slow
@pytest.mark.parametrize("encoding,swaps,via,engine", ROUTES)
@pytest.mark.parametrize("seed,mode,layers,pieces", CASES)
def test_random_cells_match_exhaustive_search(tmp_path, seed, mode, layers, pieces, encoding, swaps, via, engine):
    rng = np.random.default_rng(seed)
    db = random_db(rng, nx=2, ny=3 if layers > 1 else 4, nz=layers)
    compare(random_scene(tmp_path, rng, db, mode, pieces, swaps), encoding, via, engine)


@pytest.mark.slow
def test_joint_without_swap_capable_pairs(tmp_path):
    """joint with swaps forbidden, on a cell where no swap can happen (collisions one-sided)."""
    rng = np.random.default_rng(11)
    db = random_db(rng, nx=2, ny=4, nz=1)
    free = db.dist >= 50
    db.dist[free & free.T & (np.arange(8)[:, None] < np.arange(8)[None, :])] = 10  # keep one orientation only
    scene = random_scene(tmp_path, rng, db, 2, 2)
    assert pickplan.prepare(scene).pddl.encoding == "joint"
    compare(scene, "joint", "files", SYMK_PAIR)
    compare(scene, "joint", "sas", "symk:bd")
    compare(scene, "joint", "sas", "fd:blind")


def corridor_db() -> SyntheticDb:
    """A 1 x 4 corridor where the two arms can pass each other only by swapping:
    every pair of distinct waypoints is free."""
    db = open_db(nx=1, ny=4)
    return db


@pytest.mark.slow
@pytest.mark.parametrize(
    "encoding,via,engine",
    [
        ("joint", "auto", None),
        ("joint", "sas", "symk:bd"),
        ("joint", "sas", "fd:blind"),
        ("joint", "files", SYMK_PAIR),
        ("joint", "up", "symk:bd"),
        ("substep", "files", None),
    ],
)
@pytest.mark.parametrize("swaps", ["forbid", "allow"])
def test_swap_rule(tmp_path, swaps, encoding, via, engine):
    # right at j=1 must carry a part to j=2 while left sits at j=2 and must carry one to j=1:
    # with swaps allowed the arms can exchange places in one step.
    db = corridor_db()
    folder = db.write(tmp_path / "db")
    scene = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=1,
        swaps=swaps,
        arms=[{"name": "right", "start_mm": db.xyz(0, 1, 0)}, {"name": "left", "start_mm": db.xyz(0, 2, 0)}],
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(0, 3)},
            {"name": "b", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 0)},
        ],
    )
    assert compare(scene, encoding, via, engine) is not None


def test_swaps_matter_somewhere(tmp_path):
    """Guard for test_swap_rule: the corridor case really is shorter with swaps allowed."""
    db = corridor_db()
    folder = db.write(tmp_path / "db")
    results = {}
    for swaps in ("forbid", "allow"):
        path = write_scene(
            tmp_path / f"{swaps}.yaml",
            folder,
            mode=1,
            swaps=swaps,
            arms=[{"name": "right", "start_mm": db.xyz(0, 1, 0)}, {"name": "left", "start_mm": db.xyz(0, 2, 0)}],
            pieces=[
                {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(0, 3)},
                {"name": "b", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 0)},
            ],
        )
        results[swaps] = pickplan.solve(path).plan.makespan
    assert results["allow"] < results["forbid"]


def test_place_where_another_part_starts(tmp_path):
    """Part a goes where b lies now: legal once b has been picked (the step model's place after pick)."""
    assert compare(open_scene(tmp_path, [((0, 0), (1, 2)), ((1, 2), (0, 3))], arms=((0, 0), (1, 3)))) is not None


def test_proven_unsolvable_when_only_one_arm_can_work(tmp_path):
    """Two parts that must trade places, and only one arm reaches them: the planner proves it."""
    assert compare(trade_places_scene(tmp_path)) is None


def test_lower_bound_is_tight_for_one_unhindered_part(tmp_path):
    """One part, arms far apart: the bound (reach + pick + carry + drop) is the optimum."""
    scene = open_scene(tmp_path, [((0, 1), (1, 2))], arms=((0, 0), (1, 3)))
    # right: 1 move to the part, 3 pick, 1 diagonal move, 3 drop = 8
    assert pickplan.prepare(scene).lower_bound == 8
    assert compare(scene) == 8


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_lower_bound_never_exceeds_the_exhaustive_optimum_with_several_parts(tmp_path, seed):
    """Three or four parts, where the bound divides the parts between the arms."""
    scene, database, prepared = several_parts_case(tmp_path, seed)
    optimum = optimal_makespan(scene, database)
    assert optimum is None or prepared.lower_bound is not None and prepared.lower_bound <= optimum


def several_parts_case(tmp_path, seed):
    """Three or four parts on a cell where both arms reach everything (many allocations): the
    scene, its database and pickplan.prepare's result (the test skips a scene it rejects)."""
    rng = np.random.default_rng(seed)
    db = random_db(rng, nx=2, ny=4, p_reach=1.0, p_free=0.9)
    scene = pickplan.load_scene(random_scene(tmp_path, rng, db, mode=2, n_pieces=3 + seed % 2))
    database = pickplan.load_database(scene.database)
    try:
        return scene, database, pickplan.prepare(scene, database)
    except pickplan.InputError:
        pytest.skip("a random scene pickplan rejects on its face")


@pytest.mark.slow
@pytest.mark.parametrize("prover", ["prove", "fast_downward"])
@pytest.mark.parametrize("seed", range(6))
def test_the_allocation_proofs_find_the_optimum_with_no_plan_to_beat(tmp_path, seed, prover):
    """The allocation searches alone (no plan from fast to beat) find and prove the optimum,
    in numpy and with Fast Downward."""
    from pickplan.planners.bounds import allocation_bounds

    prove = importlib.import_module(f"pickplan.planners.allocation.{prover}").prove
    scene, database, prepared = several_parts_case(tmp_path, seed)
    task = prepared.task
    proof = prove(task, allocation_bounds(task), None)
    assert proof.proven
    assert proof.makespan == optimal_makespan(scene, database)
    if proof.makespan is not None:
        assert len(proof.steps) == proof.makespan


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_the_allocation_proof_finds_the_optimum_when_the_passes_jump(tmp_path, monkeypatch, seed):
    """Passes that go twice as far beyond the last each time (as where the passes stop
    growing) still give the least plan: a pass searches every allocation that could hold a
    shorter one, and a plan one search finds only lowers the other's bound."""
    import pickplan.planners.allocation.prove
    from pickplan.planners.bounds import allocation_bounds

    monkeypatch.setattr(pickplan.planners.allocation.prove, "SLOW_GROWTH", float("inf"))  # (every pass "grew slowly")
    scene, database, prepared = several_parts_case(tmp_path, seed)
    proof = pickplan.planners.allocation.prove.prove(prepared.task, allocation_bounds(prepared.task), None, parallel=2)
    assert proof.proven and proof.makespan == optimal_makespan(scene, database)
    assert proof.makespan is None or len(proof.steps) == proof.makespan


@pytest.mark.parametrize("prover,no_memory", [("prove", 0), ("fast_downward", 1)])
def test_allocation_proofs_left_unsettled_prove_nothing(tmp_path, prover, no_memory):
    """A search that cannot run (no memory) or is cut off (no time) leaves no proof."""
    from pickplan.planners.bounds import allocation_bounds

    prove = importlib.import_module(f"pickplan.planners.allocation.{prover}").prove
    task = several_parts_case(tmp_path, 0)[2].task
    for limits in ({"memory_limit_mb": no_memory}, {"time_limit": 0}):
        proof = prove(task, allocation_bounds(task), None, **limits)
        assert not proof.proven and proof.stats["unsettled"] > 0, limits
    assert prove(task, allocation_bounds(task), None).proven  # (with both)


def lone_arm_corridor(tmp_path, length: int, pieces: dict[str, tuple[int, int]]):
    """A 1 x length corridor where only the right arm works (from j = 0; the left arm stands
    at the far end, the only waypoint it reaches); pieces: name -> (pick j, place j). The
    scene and its database."""
    db = open_db(nx=1, ny=length)
    db.reach["left"][:] = False
    db.reach["left"][0, length - 1, 0] = True
    folder = db.write(tmp_path / "db")
    path = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(0, length - 1, 0)}],
        pieces=[
            {"name": name, "pick_mm": db.xy(0, pick), "place_mm": db.xy(0, place)}
            for name, (pick, place) in pieces.items()
        ],
    )
    scene = pickplan.load_scene(path)
    return scene, pickplan.load_database(scene.database)


def test_lower_bound_counts_each_arms_approach_to_its_parts(tmp_path):
    """Two parts only the right arm can carry, in sequence: its busy time (approach, pick,
    carry, drop, twice) bounds the makespan beyond any single part's."""
    scene, database = lone_arm_corridor(tmp_path, 4, {"a": (0, 1), "b": (2, 0)})
    # a: 0 + 3 + 1 + 3 = 7; b: approach from a's place 1 move, 3 + 2 + 3 = 9: 16 in all
    assert pickplan.prepare(scene, database).lower_bound == 16
    assert optimal_makespan(scene, database) == 16


def test_lower_bound_is_the_lone_arms_best_tour_in_the_order_the_parts_allow(tmp_path):
    """Only the right arm works, and part a's place is where b lies, so b goes first: 3 moves
    to b, pick, 2 moves, drop (11), 4 moves back to a, pick, 2 moves, drop (12). The bound is
    that tour, 23 steps, the optimum (a first would take 17, were b not in its way)."""
    scene, database = lone_arm_corridor(tmp_path, 7, {"a": (1, 3), "b": (3, 5)})
    assert pickplan.prepare(scene, database).lower_bound == 23
    assert optimal_makespan(scene, database) == 23


@pytest.mark.parametrize("prover", ["prove", "fast_downward"])
def test_the_allocation_proofs_show_that_no_plan_exists_where_the_other_arm_blocks_the_place(tmp_path, prover):
    """Part a must go to the far end, where the left arm stands for ever (the only waypoint it
    reaches): the lower bound (the right arm's tour alone) is no proof, the searches are. The
    numpy searches end once a pass met no bound in its way."""
    from pickplan.planners.bounds import allocation_bounds

    scene, database = lone_arm_corridor(tmp_path, 3, {"a": (0, 2)})
    prepared = pickplan.prepare(scene, database)
    assert prepared.lower_bound == 8 and optimal_makespan(scene, database) is None
    prove = importlib.import_module(f"pickplan.planners.allocation.{prover}").prove
    proof = prove(prepared.task, allocation_bounds(prepared.task), None)
    assert proof.proven and proof.makespan is None and proof.steps is None
    # with a plan to beat, the searches have a bound (Fast Downward's A* ends "unsolvable
    # within the bound", exit 13): nothing shorter, proven
    proof = prove(prepared.task, allocation_bounds(prepared.task), 12)
    assert proof.proven and proof.makespan == 12 and proof.steps is None
    assert pickplan.solve(prepared).outcome == pickplan.Outcome.UNSOLVABLE


@pytest.mark.parametrize("prover", ["prove", "fast_downward"])
def test_the_allocation_proofs_show_that_no_plan_exists_where_no_allocation_lets_the_arms_deliver(tmp_path, prover):
    from pickplan.planners.bounds import allocation_bounds

    path = trade_places_scene(tmp_path)
    scene = pickplan.load_scene(path)
    task = pickplan.build_task(scene, pickplan.load_database(scene.database))
    assert not np.isfinite(allocation_bounds(task).bounds).any()
    proof = importlib.import_module(f"pickplan.planners.allocation.{prover}").prove(task, allocation_bounds(task), None)
    assert proof.proven and proof.makespan is None and proof.steps is None


def test_the_allocation_proof_keeps_the_plan_found_when_the_other_search_then_stops(tmp_path, monkeypatch):
    """A search that finds nothing in the pass where the other finds the plan, and then runs
    out of time (or memory): the plan found is still the least, and proven so."""
    import pickplan.planners.allocation.joint_search
    from pickplan.planners.allocation.prove import prove
    from pickplan.planners.bounds import allocation_bounds

    task = several_parts_case(tmp_path, 0)[2].task
    honest = prove(task, allocation_bounds(task), None)
    run = pickplan.planners.allocation.joint_search.AllocationSearch.run

    def stops_late(search, shorter_than, deadline=None):
        result = run(search, shorter_than, deadline)
        if result is None and shorter_than() == 0:  # (the other search has found the plan)
            raise TimeoutError("allocation search: past the deadline")
        return result

    monkeypatch.setattr(pickplan.planners.allocation.joint_search.AllocationSearch, "run", stops_late)
    proof = prove(task, allocation_bounds(task), None, parallel=2)
    assert proof.proven and proof.makespan == honest.makespan and len(proof.steps) == honest.makespan


@pytest.mark.parametrize("prover", ["prove", "fast_downward"])
def test_a_drop_onto_the_other_arms_part_waits_for_its_pick(tmp_path, prover):
    """A 1 x 5 corridor: only the right arm reaches a (j = 0 -> 2), only the left arm b, which
    lies at a's place (j = 2 -> 4): the right arm's drop starts once the left arm has risen
    with b, in the least plan of both searches."""
    from pickplan.planners.bounds import allocation_bounds

    db = open_db(nx=1, ny=5)
    db.reach["right"][0, 3:, 0] = False
    db.reach["left"][0, :2, 0] = False
    folder = db.write(tmp_path / "db")
    path = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(0, 4, 0)}],
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 0), "place_mm": db.xy(0, 2)},
            {"name": "b", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 4)},
        ],
    )
    optimum = compare(path)
    task = pickplan.prepare(path).task
    proof = importlib.import_module(f"pickplan.planners.allocation.{prover}").prove(task, allocation_bounds(task), None)
    assert proof.proven and proof.makespan == optimum
    risen = next(n for n, step in enumerate(proof.steps) if step["left"][:3] == ("pick", 3, "b"))
    drop = next(n for n, step in enumerate(proof.steps) if step["right"][:3] == ("drop", 1, "a"))
    assert risen < drop


def test_the_balanced_allocation_gives_each_part_to_an_arm_that_can_carry_it(tmp_path):
    """Prioritized planning's first allocation (pickplan.planners.bounds.candidate_allocations):
    parts only the right arm reaches go to it; the part both reach goes to the idle left arm,
    which keeps the busiest arm's work the least."""
    from pickplan.planners.bounds import candidate_allocations

    db = open_db(nx=2, ny=4)
    db.reach["left"][0] = False  # the left arm reaches only the i = 1 row
    folder = db.write(tmp_path / "db")
    path = write_scene(
        tmp_path / "scene.yaml",
        folder,
        mode=2,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 0), "place_mm": db.xy(0, 1)},
            {"name": "b", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 3)},
            {"name": "c", "pick_mm": db.xy(1, 2), "place_mm": db.xy(1, 1)},
        ],
    )
    task = pickplan.prepare(path).task
    allocation = candidate_allocations(task)[0]
    assert allocation.arm_of == {"a": 0, "b": 0, "c": 1}
    assert (
        max(allocation.work) <= pickplan.prepare(path).lower_bound
    )  # its work is less than the tours the bound rests on


def test_the_joint_search_over_the_best_allocations_finds_their_least_plan(tmp_path):
    from pickplan.planners.allocation.best_allocations import search_best_allocations
    from pickplan.planners.allocation.prove import prove

    prepared = several_parts_case(tmp_path, 0)[2]
    task, allocations = prepared.task, prepared.allocations
    every = search_best_allocations(task, allocations, prepared.lower_bound, count=len(allocations.bounds))
    assert len(every.steps) == prove(task, allocations, None).makespan  # all of them: the optimum
    best = search_best_allocations(task, allocations, prepared.lower_bound)
    assert best.stats["allocations"] == 2 and len(best.steps) >= len(every.steps)
    assert search_best_allocations(task, allocations, prepared.lower_bound, shorter_than=len(best.steps)).steps is None
    stopped = search_best_allocations(task, allocations, prepared.lower_bound, time_limit=0)
    assert stopped.steps is None and stopped.out_of_time
