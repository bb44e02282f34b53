"""Plans from any moment: the rendered PDDL of every encoding and pickplan's own SAS grounding
start from the scene's start state (an arm holding a part, a pick or drop under way, parts
already placed or lying at another part's place). Real Fast Downward and SymK through pickplan
on benches small enough to count their optima by hand; every plan passes the validator."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import SyntheticDb, open_db, translator_sas, write_scene

import pickplan
from pickplan.encodings.decode import steps_from_actions
from pickplan.encodings.sas import joint_sas
from pickplan.plan.model import PlannerInfo, plan_from_steps
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.portfolio import ground_forms, run_planner
from pickplan.task.step_model import PDDL_KINDS
from pickplan.task.task import arms_reversed


def columns_db() -> SyntheticDb:
    """A 2 x 4 bottom layer: right reaches column i = 0 only, left column i = 1 only, so the arm
    that works does it alone, in a 1 x 4 corridor (mode 1: one cell along it per move)."""
    dist = np.full((8, 8), 100)
    np.fill_diagonal(dist, 0)
    reach = {arm: np.zeros((2, 4, 1), bool) for arm in ("right", "left")}
    reach["right"][0], reach["left"][1] = True, True
    return SyntheticDb(2, 4, 1, reach, dist)


# case -> (the working arm's start: cell j of its column and scene fields, parts as (name, pick j or
# None for in its hand, place j), the least makespan). The other arm stands idle at j = 3 of its column.
CASES = {
    # holds a at 0: moves 3 to a's place 3, drops (6); back 2 to b at 1, picks (11), moves 1, drops: 15
    "holding": ((0, {"holding": "a"}), [("a", None, 3), ("b", 1, 2)], 15),
    # picks c at 1, 1 (2) phases done: finishes (2, 1), moves 2 to 3, drops (7, 6); back 1 to d at 2,
    # picks, moves 1 to 1 (vacant since c's pick), drops: 8 more, 15 (14)
    "pick-1": ((1, {"underway": {"action": "pick", "phase": 1, "piece": "c"}}), [("c", 1, 3), ("d", 2, 1)], 15),
    "pick-2": ((1, {"underway": {"action": "pick", "phase": 2, "piece": "c"}}), [("c", 1, 3), ("d", 2, 1)], 14),
    # drops a at 2, 1 (2) phases done: finishes (2, 1); moves 2 to b at 0, picks, moves 3, drops: 11 more
    "drop-1": ((2, {"underway": {"action": "drop", "phase": 1, "piece": "a"}}), [("a", None, 2), ("b", 0, 3)], 13),
    "drop-2": (
        (2, {"holding": "a", "underway": {"action": "drop", "phase": 2, "piece": "a"}}),
        [("a", None, 2), ("b", 0, 3)],
        12,
    ),
    # a already at its place 0; b's place 1 is where e lies: e first (move 1, pick, move 1, drop: 8),
    # then b (move 1, pick, move 2, drop: 9): 17
    "placed": ((0, {}), [("a", 0, 0), ("b", 3, 1), ("e", 1, 2)], 17),
}

# (encoding, route, engine): each collision form of the own grounding (fd:blind reads areas,
# symk:bd axioms, fd:arm-pdbs flags), the translator's task of the joint and substep encodings,
# and the published one
ROUTES = [
    ("joint", "sas", "fd:blind"),
    ("joint", "sas", "symk:bd"),
    ("joint", "sas", "fd:arm-pdbs"),
    ("joint", "files", "fd:blind"),
    ("substep", "files", "fd:blind"),
    ("published", "files", "fd:blind"),
]


def start_scene(folder: Path, case: str, worker: str) -> Path:
    (j, fields), pieces, _ = CASES[case]
    db = columns_db()
    col = 0 if worker == "right" else 1
    arms = {worker: {"start_mm": db.xyz(col, j, 0), **fields}, "idle": {"start_mm": db.xyz(1 - col, 3, 0)}}
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=1,
        swaps="allow",  # the published encoding has no swap check
        arms=[{"name": name, **arms.get(name, arms["idle"])} for name in ("right", "left")],
        pieces=[
            {"name": name, "pick_mm": None if pick is None else db.xy(col, pick), "place_mm": db.xy(col, place)}
            for name, pick, place in pieces
        ],
    )


def check(plan, scene_path: Path) -> None:
    scene = pickplan.load_scene(scene_path)
    pickplan.check(plan, scene, pickplan.load_database(scene.database))


@pytest.mark.parametrize("worker", ["right", "left"])  # the joint encoding's first and second arm
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("encoding,via,engine", ROUTES, ids=lambda v: v)
def test_the_optimum_from_the_start_state(tmp_path, case, worker, encoding, via, engine):
    path = start_scene(tmp_path, case, worker)
    solution = pickplan.solve(path, encoding=encoding, via=via, engine=engine, time_limit=120)
    assert solution.outcome == pickplan.Outcome.SOLVED_OPTIMALLY, solution.search.log[-2000:]
    assert solution.search.actions  # the planner's own plan, not a shortcut
    plan = solution.plan
    assert plan.makespan == CASES[case][2]
    check(plan, path)
    job = CASES[case][0][1].get("underway")
    if job is not None:  # the phases left come first, in consecutive steps
        done = [(f.arms[worker].action, f.arms[worker].phase) for f in plan.frames[: 4 - job["phase"]]]
        assert done == [(job["action"], phase) for phase in range(job["phase"], 4)]


def rendered(tmp_path: Path, case: str, encoding: str) -> tuple[str, str]:
    """The problem's :init and :goal, right working."""
    problem = pickplan.prepare(start_scene(tmp_path, case, "right"), encoding=encoding).pddl.problem
    return problem[problem.index("(:init") : problem.index("(:goal")], problem[problem.index("(:goal") :]


def test_the_problems_state_the_start_in_facts_and_words(tmp_path):
    """Each encoding's :init has the start's facts; its comments say it in words."""
    for encoding in ("joint", "substep"):
        holding, _ = rendered(tmp_path / f"{encoding}-holding", "holding", encoding)
        assert "(at right wp-0-0-0) (ready right) (holding right a)   ; (200, -100, 180); right holds a" in holding
        assert "\n    (target a wp-0-3-0)   ; in right's hand, place (200, 200)\n" in holding
        assert "(empty right)" not in holding and "(source a " not in holding and "(lying a)" not in holding
        picking, _ = rendered(tmp_path / f"{encoding}-pick", "pick-1", encoding)
        assert "(at right wp-0-1-0) (pick-descended right c)   ; (200, 0, 180); right: pick of c under way, " in picking
        assert "1 of 3 phases done" in picking
        assert (
            "\n    (source c wp-0-1-0) (target c wp-0-3-0)   ; pick (200, 0), on d's place, right picking it" in picking
        )
        assert "(ready right)" not in picking and "(empty right)" not in picking and "(lying c)" not in picking
        assert "(vacant wp-0-1-0)" not in picking  # not before the pick's last phase
        dropping, _ = rendered(tmp_path / f"{encoding}-drop", "drop-2", encoding)
        assert (
            "(at right wp-0-2-0) (drop-opened right a) (holding right a)   ; (200, 100, 180); right: drop" in dropping
        )
        assert "(vacant wp-0-2-0)" not in dropping and "(vacant wp-0-3-0)" in dropping
        placed, goals = rendered(tmp_path / f"{encoding}-placed", "placed", encoding)
        assert "\n    (delivered a)   ; already at its place (200, -100)\n" in placed
        assert "(lying e) (source e wp-0-1-0) (target e wp-0-2-0)   ; pick (200, 0), on b's place, place" in placed
        assert "(vacant wp-0-1-0)" not in placed and ";; --- parts at the start ---" in placed
        assert "(delivered b)" in goals and "(delivered a)" not in goals
    published = {case: rendered(tmp_path / f"published-{case}", case, "published")[0] for case in CASES}
    assert "(stage right loaded) (holding right a)   ; (200, -100, 180); right holds a" in published["holding"]
    assert "\n    (status a carried) (target a x0 y3)   ; in right's hand" in published["holding"]
    assert "(stage right picking-2) (holding right c)" in published["pick-2"]
    assert "(status c picked-2) (source c x0 y1) (target c x0 y3)" in published["pick-2"]
    assert "(vacant x0 y1)" in published["pick-2"]  # as the published pick leaves it from its first phase on
    assert "(stage right dropping-1) (holding right a)" in published["drop-1"]
    assert "(status a dropped-1) (target a x0 y2)" in published["drop-1"]
    assert "(vacant x0 y2)" in published["drop-1"]  # its drop needs the place vacant in every phase
    assert "(status a placed) (source a x0 y0) (target a x0 y0)" in published["placed"]


def two_arm_scene(folder: Path, swaps: str = "allow") -> Path:
    """Both arms in the middle of something on an open 2 x 4 cell (mode 2): right picking c (2 phases
    done) at d's place, left dropping a (1 phase done); e already placed."""
    db = open_db(nx=2, ny=4)
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=2,
        swaps=swaps,
        arms=[
            {"name": "right", "start_mm": db.xyz(0, 1, 0), "underway": {"action": "pick", "phase": 2, "piece": "c"}},
            {"name": "left", "start_mm": db.xyz(1, 2, 0), "underway": {"action": "drop", "phase": 1, "piece": "a"}},
        ],
        pieces=[
            {"name": "a", "pick_mm": None, "place_mm": db.xy(1, 2)},
            {"name": "c", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 0)},
            {"name": "d", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 1)},
            {"name": "e", "pick_mm": db.xy(1, 3), "place_mm": db.xy(1, 3)},
        ],
    )


def sas_operators(text: str) -> list[str]:
    return sorted(block.split("\n", 1)[0] for block in text.split("begin_operator\n")[1:])


def sas_start(text: str) -> tuple[set[str], set[str]]:
    """(the atoms true at the start, every atom the task's variables name), the arm's stage atoms
    without the part (the own grounding's stage leaves it implied)."""
    lines = text.split("\n")
    values, n = [], 0
    while lines[n] != "begin_state":
        if lines[n] == "begin_variable":
            values.append(lines[n + 4 : n + 4 + int(lines[n + 3])])
        n += 1
    state = [int(v) for v in lines[n + 1 : lines.index("end_state")]]

    def atom(value: str) -> str:
        return re.sub(r"^Atom ((pick|drop)-\w+)\((\w+), \w+\)$", r"Atom \1(\3)", value)

    true = {atom(v[x]) for v, x in zip(values, state) if v[x].startswith("Atom ")}
    return true, {atom(x) for v in values for x in v}


def test_own_grounding_has_the_translators_actions_and_start(tmp_path):
    """From a start state too, pickplan's SAS task has exactly the ground actions of Fast Downward's
    translation of the rendered joint PDDL, and the same facts true at the start (but those the
    translator finds static and compiles away: e's delivered)."""
    prepared = pickplan.prepare(two_arm_scene(tmp_path), encoding="joint")
    translated = translator_sas(prepared, tmp_path)
    ours = joint_sas(prepared.task, collisions="waypoints").text
    assert sas_operators(ours) == sas_operators(translated)
    (true, _), (theirs, named) = sas_start(ours), sas_start(translated)
    assert {"Atom pick-closed(right)", "Atom drop-descended(left)", "Atom holding(left, a)"} <= theirs
    assert theirs <= true and true - theirs == {"Atom delivered(e)"} and not true - theirs & named


def solve_sas(task, sas: dict, name: str):
    result = run_planner(None, [CONFIGS[name]], 120, 2000, "sas", sas)
    if result.actions is None:
        return result.outcome, None
    return result.outcome, steps_from_actions(task, "joint", result.actions)


def waits_before_its_first_step(text: str, arm: str) -> bool:
    """Whether the tied arm's task has a stay while its tour's progress is 0."""
    lines = text.split("\n")
    names = [lines[n + 1] for n, line in enumerate(lines) if line == "begin_variable"]
    progress = names.index(f"progress-{arm}")
    for n, line in enumerate(lines):
        if line == "begin_operator" and lines[n + 1].startswith("second-stay "):
            if f"{progress} 0" in lines[n + 3 : n + 3 + int(lines[n + 2])]:
                return True
    return False


def test_an_arm_tied_to_its_tour_from_its_start_state(tmp_path):
    """joint_sas(follow=): each arm in turn (the other one first through arms_reversed) tied to its steps
    of an optimal plan, which begin with the phases left of its pick or drop under way (no wait
    before them); the other planned around it reaches the same optimum, and the plan is valid."""
    path = two_arm_scene(tmp_path)
    prepared = pickplan.prepare(path)
    best = pickplan.solve(prepared, engine="symk:bd", via="sas", time_limit=120)
    assert best.outcome == pickplan.Outcome.SOLVED_OPTIMALLY
    steps = steps_from_actions(prepared.task, "joint", best.search.actions)
    for tied, task in (("left", prepared.task), ("right", arms_reversed(prepared.task))):
        tour = [
            (PDDL_KINDS[(kind, phase)], part, task.grid.flat(cell))
            for kind, phase, part, cell in (s[tied] for s in steps)
        ]
        assert tour[0][0] in ("pick-rise", "drop-open")
        for name in ("fd:blind", "fd:arm-pdbs"):
            grounded = ground_forms(task, [CONFIGS[name]], tour)
            assert not waits_before_its_first_step(grounded[CONFIGS[name].sas_collisions].text, tied)
            outcome, around = solve_sas(task, grounded, name)
            assert outcome == pickplan.Outcome.SOLVED_OPTIMALLY and len(around) == best.plan.makespan, (tied, name)
            info = PlannerInfo(engine=name, config="around a tour", time_s=0.0)
            check(plan_from_steps(prepared.task, around, False, info, prepared.lower_bound), path)


def test_one_allocation_from_a_start_state(tmp_path):
    """joint_sas(pickers=): right holds a (place 3 moves away), b lies 2 moves from left's start and
    1 from its place. b to left: right drops a in 6, left picks and drops b in 2 + 3 + 1 + 3 = 9.
    b to right: 6, then 3 moves to b, its pick, 1 move, its drop: 16. a to left: no plan (it is in
    right's hand)."""
    db = open_db(nx=2, ny=4)
    path = write_scene(
        tmp_path / "scene.yaml",
        db.write(tmp_path / "db"),
        mode=1,
        swaps="allow",
        arms=[
            {"name": "right", "start_mm": db.xyz(0, 0, 0), "holding": "a"},
            {"name": "left", "start_mm": db.xyz(1, 3, 0)},
        ],
        pieces=[
            {"name": "a", "pick_mm": None, "place_mm": db.xy(0, 3)},
            {"name": "b", "pick_mm": db.xy(1, 1), "place_mm": db.xy(1, 2)},
        ],
    )
    prepared = pickplan.prepare(path)
    task = prepared.task
    for pickers, makespan in (({"a": 0, "b": 1}, 9), ({"a": 0, "b": 0}, 16), ({"a": 1, "b": 1}, None)):
        sas = joint_sas(task, "flags", pickers=pickers)
        outcome, steps = solve_sas(task, {"flags": sas}, "fd:arm-pdbs")
        if makespan is None:
            assert outcome == pickplan.Outcome.UNSOLVABLE and steps is None
            continue
        assert outcome == pickplan.Outcome.SOLVED_OPTIMALLY and len(steps) == makespan, pickers
        info = PlannerInfo(engine="fd:arm-pdbs", config="one allocation", time_s=0.0)
        check(plan_from_steps(task, steps, False, info, prepared.lower_bound), path)
