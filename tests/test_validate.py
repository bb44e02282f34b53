"""The independent validator accepts real plans and names the first violation of
a broken one (step, arm, rule); `pickplan validate` exits 2 on it."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import open_db, open_scene, write_scene

import pickplan
from pickplan.cli import main
from pickplan.plan.model import PlannerInfo, plan_from_steps
from pickplan.plan.validate import _Handovers
from pickplan.scene.scene import Scene
from pickplan.task.task import build_task


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("val")
    scene = open_scene(tmp, [((0, 1), (1, 1)), ((1, 2), (0, 3))])
    solution = pickplan.solve(scene)
    loaded = pickplan.load_scene(scene)
    return tmp, scene, loaded, pickplan.load_database(loaded.database), solution.plan


def broken(plan, edit):
    data = json.loads(plan.to_json())
    edit(data)
    return pickplan.Plan.model_validate(data)


def first_violation(solved, edit):
    _, _, scene, db, plan = solved
    if edit is teleport:
        edit = teleport(db)
    with pytest.raises(pickplan.ValidationError) as info:
        pickplan.check(broken(plan, edit), scene, db)
    return info.value


def test_real_plan_is_valid(solved):
    _, _, scene, db, plan = solved
    pickplan.check(plan, scene, db)


def teleport(db):
    """Step 1 takes the right arm from [0, 0, 0] straight to [0, 2, 0], two cells away."""

    def edit(data):
        cell = (0, 2, 0)
        mm = list(db.grid.cell_mm(cell))
        data["frames"][1]["arms"]["right"] = {
            "cell": list(cell),
            "cell_mm": mm,
            "tcp_mm": mm,
            "action": "move",
            "phase": 0,
            "gripper": "open",
            "holding": None,
            "piece": None,
            "q": db.arms["right"].q[cell].tolist(),
        }

    return edit


def skip_phase(data):
    """A pick goes from phase 1 straight to phase 3 (frame otherwise consistent)."""
    for frame, after in zip(data["frames"], data["frames"][1:]):
        for name, arm in frame["arms"].items():
            if arm["action"] == "pick" and arm["phase"] == 2:
                arm.update(phase=3, tcp_mm=arm["cell_mm"], q=after["arms"][name]["q"], holding=arm["piece"])
                return


def wrong_q(data):
    data["frames"][2]["arms"]["left"]["q"][0] += 0.1


def drop_last_step(data):
    data["lower_bound"] = None  # else the (true) bound may exceed the shortened makespan first
    data["frames"].pop()
    data["makespan"] -= 1
    data["duration_s"] = data["makespan"] * data["step_duration_s"]


def idle_step(data):
    frame = json.loads(json.dumps(data["frames"][-1]))
    for arm in frame["arms"].values():
        arm.update(action="stay", phase=0, piece=None)
    frame["t"] = len(data["frames"])
    data["frames"].append(frame)
    data["makespan"] += 1
    data["duration_s"] = data["makespan"] * data["step_duration_s"]


def wrong_frame_count(data):
    data["makespan"] += 1


def bound_above_makespan(data):
    data["lower_bound"] = data["makespan"] + 1


def wider_joint_limits(data):
    data["arms"][0]["limits"]["velocity"][0] *= 10


def another_controller(data):
    data["arms"][1]["controller"] = "none"


def moved_piece(data):
    data["pieces"][0]["place_mm"][0] += 100


@pytest.mark.parametrize(
    "edit,step,arm,rule",
    [
        (teleport, 1, "right", "move"),
        (skip_phase, None, None, "phase-order"),
        (wrong_q, 2, "left", "q"),
        (drop_last_step, None, None, "goal"),
        (idle_step, None, None, "idle-step"),
        (wrong_frame_count, 0, None, "frames"),
        (bound_above_makespan, 0, None, "lower-bound"),
        (wider_joint_limits, 0, "right", "header"),
        (another_controller, 0, "left", "header"),
        (moved_piece, 0, None, "pieces"),
    ],
)
def test_violations_are_named(solved, edit, step, arm, rule):
    err = first_violation(solved, edit)
    assert err.rule == rule
    if step is not None:
        assert err.step == step
    if arm is not None:
        assert err.arm == arm


def test_collision_against_a_stricter_scene(solved, tmp_path):
    _, scene_path, scene, db, plan = solved
    stricter = scene.model_copy(update={"min_distance_mm": 150})
    with pytest.raises(pickplan.ValidationError) as info:
        pickplan.check(plan, stricter, db)
    assert info.value.rule == "collision" and info.value.step == 0


def test_cli_validate(solved, capsys):
    tmp, scene_path, _, _, plan = solved
    good = tmp / "good.json"
    good.write_text(plan.to_json())
    assert main(["validate", str(good), "--scene", str(scene_path)]) == 0
    bad = tmp / "bad.json"
    bad.write_text(broken(plan, wrong_q).to_json())
    capsys.readouterr()
    assert main(["validate", str(bad), "--scene", str(scene_path)]) == 2
    err = capsys.readouterr().err
    assert "step 2, arm left: q:" in err and len(err.strip().splitlines()) == 1
    assert main(["validate", str(bad), "--scene", str(scene_path), "--json"]) == 2
    report = json.loads(capsys.readouterr().out)
    assert (report["ok"], report["step"], report["arm"], report["rule"]) == (False, 2, "left", "q")


def test_cli_validate_malformed_plan(solved, capsys):
    tmp, scene_path, _, _, _ = solved
    bad = tmp / "truncated.json"
    bad.write_text('{"schema": "pickplan.plan/1", "mode": 2')
    assert main(["validate", str(bad), "--scene", str(scene_path)]) == 2
    assert "truncated.json:1: malformed JSON" in capsys.readouterr().err


def test_two_parts_for_one_place(tmp_path):
    """Part b starts at its own target; a plan that drops part a there too is invalid
    (pickplan rejects such a scene; the validator must not trust that it was rejected)."""
    db = open_db(nx=2, ny=4)
    folder = db.write(tmp_path / "db")
    arms = [{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}]
    legal = write_scene(
        tmp_path / "legal.yaml",
        folder,
        mode=2,
        arms=arms,
        pieces=[{"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 1)}],
    )
    plan = pickplan.solve(legal).plan
    # the same motions, judged against a scene where b already lies at a's target
    crowded = write_scene(
        tmp_path / "crowded.yaml",
        folder,
        mode=2,
        arms=arms,
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 1)},
            {"name": "b", "pick_mm": db.xy(1, 1), "place_mm": db.xy(1, 1)},
        ],
    )
    data = json.loads(plan.to_json())
    data["pieces"].append(
        {
            "name": "b",
            "pick_mm": [300, 0, 110],
            "place_mm": [300, 0, 110],
            "pick_cell": [1, 1, 0],
            "place_cell": [1, 1, 0],
        }
    )
    scene = pickplan.load_scene(crowded)
    with pytest.raises(pickplan.ValidationError) as info:
        pickplan.check(pickplan.Plan.model_validate(data), scene, pickplan.load_database(scene.database))
    assert info.value.rule == "pieces" and "share a place waypoint" in info.value.detail


# --- frame 0: the scene's moment ------------------------------------------------------------------
# On the open 2 x 4 cell in mode 2: the right arm starts at (0, 0) with its pick of a under way (phase 1
# done), a going to (0, 1); the left arm starts at (1, 3) with b in its hand, b going to (1, 2); c lies at
# its place (1, 0) already.

STARTED = dict(
    arms=[
        {"name": "right", "start_mm": [200, -100, 180], "underway": {"action": "pick", "phase": 1, "piece": "a"}},
        {"name": "left", "start_mm": [300, 200, 180], "holding": "b"},
    ],
    pieces=[
        {"name": "a", "pick_mm": [200, -100], "place_mm": [200, 0]},
        {"name": "b", "pick_mm": None, "place_mm": [300, 100]},
        {"name": "c", "pick_mm": [300, -100], "place_mm": [300, -100]},
    ],
)
LEFT_DROPS_B = [("move", 0, (1, 2, 0)), ("drop", 1, (1, 2, 0)), ("drop", 2, (1, 2, 0)), ("drop", 3, (1, 2, 0))]
RIGHT_PICKS_A = [("pick", 2, (0, 0, 0)), ("pick", 3, (0, 0, 0)), ("move", 0, (0, 1, 0))]
RIGHT_DROPS_A = [("drop", 1, (0, 1, 0)), ("drop", 2, (0, 1, 0)), ("drop", 3, (0, 1, 0))]


def started(folder: Path, **edits) -> tuple[Scene, object]:
    """(scene, database) of STARTED with some fields replaced: edits arms / pieces = {index: fields}
    (an arm's fields replace all but its name and start)."""
    fields = json.loads(json.dumps(STARTED))
    for n, update in edits.get("arms", {}).items():
        fields["arms"][n] = {key: fields["arms"][n][key] for key in ("name", "start_mm")} | update
    for n, update in edits.get("pieces", {}).items():
        fields["pieces"][n].update(update)
    db_folder = folder / "db"
    if not db_folder.exists():
        open_db(nx=2, ny=4).write(db_folder)
    path = folder / f"scene{len(list(folder.glob('scene*.yaml')))}.yaml"
    scene = pickplan.load_scene(write_scene(path, db_folder, mode=2, **fields))
    return scene, pickplan.load_database(scene.database)


def hand_plan(task, right: list, left: list):
    """plan.json, by the plan writer, of the arms' steps (action, phase, cell after[, part]) from the task's
    start; a pick or drop whose part is not named is of a by the right arm, of b by the left arm; the shorter
    list padded with stays."""
    n = max(len(right), len(left))
    per_arm = {"right": ("a", right), "left": ("b", left)}
    steps = []
    for t in range(n):
        step = {}
        for arm, (part, acts) in per_arm.items():
            last = acts[-1][2] if acts else next(a.start for a in task.arms if a.name == arm)
            kind, phase, cell, *named = acts[t] if t < len(acts) else ("stay", 0, last)
            step[arm] = (kind, phase, (named or [part])[0] if phase else None, cell)
        steps.append(step)
    info = PlannerInfo(engine="hand-made", config="test_validate", time_s=0.0)
    return plan_from_steps(task, steps, optimal=False, planner=info, lower_bound=0)


@pytest.fixture(scope="module")
def start_moment(tmp_path_factory):
    """STARTED and its plan: the right arm finishes its pick and delivers a, the left arm delivers b."""
    scene, db = started(tmp_path_factory.mktemp("started"))
    return scene, db, hand_plan(build_task(scene, db), RIGHT_PICKS_A + RIGHT_DROPS_A, LEFT_DROPS_B)


def violation(plan, scene, db, edit=None) -> pickplan.ValidationError:
    with pytest.raises(pickplan.ValidationError) as info:
        pickplan.check(broken(plan, edit) if edit else plan, scene, db)
    return info.value


def test_plan_from_the_scenes_moment_is_valid(start_moment):
    scene, db, plan = start_moment
    first = plan.frames[0].arms
    assert (first["right"].action, first["right"].phase, first["left"].holding) == ("pick", 1, "b")
    pickplan.check(plan, scene, db)


def above(db, arm: str, cell) -> dict:
    """An arm frame's fields at a waypoint, not at the table below it."""
    mm = list(db.grid.cell_mm(cell))
    return {"cell": list(cell), "cell_mm": mm, "tcp_mm": mm, "q": db.arms[arm].q[cell].tolist()}


def test_start_cell_differs(start_moment):
    scene, db, plan = start_moment
    err = violation(plan, scene, db, lambda d: d["frames"][0]["arms"]["left"].update(above(db, "left", (1, 2, 0))))
    assert (err.step, err.arm, err.rule) == (0, "left", "start") and "starts at" in err.detail


NO_PICK = {"action": "start", "phase": 0, "piece": None}


@pytest.mark.parametrize(
    "arm,fields",
    [
        ("left", {"holding": None}),
        ("left", {"gripper": "open"}),
        ("left", {"holding": "a"}),
        ("right", {"phase": 2, "gripper": "closed"}),
        ("right", {"piece": "c"}),
        ("right", NO_PICK),
    ],
    ids=["holding-nothing", "gripper-open-on-a-part", "holding-another-part", "pick-phase-2", "picking-c", "no-pick"],
)
def test_start_state_differs(start_moment, arm, fields):
    scene, db, plan = start_moment

    def edit(data):
        frame = data["frames"][0]["arms"][arm]
        frame.update(fields)
        if fields is NO_PICK:  # not at the table: the gripper at the waypoint above it
            frame.update(above(db, arm, tuple(frame["cell"])))

    err = violation(plan, scene, db, edit)
    assert (err.step, err.arm, err.rule) == (0, arm, "start"), err


@pytest.mark.parametrize(
    "right",
    [
        [("move", 0, (0, 1, 0))],
        [("stay", 0, (0, 0, 0))],
        [("pick", 1, (0, 0, 0)), *RIGHT_PICKS_A],
        [("pick", 3, (0, 0, 0)), ("move", 0, (0, 1, 0))],
    ],
    ids=["moves", "stays", "begins-again", "skips-phase-2"],
)
def test_pick_under_way_not_finished_first(tmp_path, right):
    scene, db = started(tmp_path)
    err = violation(hand_plan(build_task(scene, db), right + RIGHT_DROPS_A, LEFT_DROPS_B), scene, db)
    assert (err.step, err.arm, err.rule) == (1, "right", "phase-order"), err


def b_on_the_table(data):
    data["pieces"][1].update(pick_mm=[300, 200, 110], pick_cell=[1, 3, 0])


def b_held_by_nobody(data):
    data["pieces"][1]["held_by"] = None


def b_held_by_right(data):
    data["pieces"][1]["held_by"] = "right"


def a_in_rights_hand(data):
    data["pieces"][0].update(pick_mm=None, pick_cell=None, held_by="right")


@pytest.mark.parametrize("edit", [b_on_the_table, b_held_by_nobody, b_held_by_right, a_in_rights_hand])
def test_part_in_hand_differs(start_moment, edit):
    scene, db, plan = start_moment
    err = violation(plan, scene, db, edit)
    assert (err.step, err.rule) == (0, "start"), err


def test_plan_against_a_scene_with_another_start(start_moment, tmp_path):
    """The plan, judged against the scene of the same parts with b on the table and the arms empty."""
    _, db, plan = start_moment
    other, _ = started(tmp_path, arms={0: {}, 1: {}}, pieces={1: {"pick_mm": [300, 200]}})
    err = violation(plan, other, db)
    assert (err.step, err.rule) == (0, "start") and "b lies at [300.0, 200.0] at the start" in err.detail


def test_pick_under_way_where_the_part_does_not_lie(start_moment, tmp_path):
    """A scene (pickplan rejects it) whose right arm picks a where a does not lie, and a plan whose frame 0
    follows it: the validator does not trust the rejection."""
    _, db, plan = start_moment
    scene, _ = started(tmp_path, pieces={0: {"pick_mm": [200, 100]}})
    err = violation(plan, scene, db, lambda d: d["pieces"][0].update(pick_mm=[200, 100, 110], pick_cell=[0, 2, 0]))
    assert (err.step, err.arm, err.rule) == (0, "right", "start") and "a does not lie there" in err.detail


def test_drop_under_way(tmp_path):
    """The right arm starts with its drop of a at a's place under way (phase 1 done): phases 2 and 3 first;
    a scene where c lies at that place is no moment of any plan."""
    drop = {0: {"start_mm": [200, 0, 180], "underway": {"action": "drop", "phase": 1, "piece": "a"}}}
    scene, db = started(tmp_path, arms=drop, pieces={0: {"pick_mm": None}})
    task = build_task(scene, db)
    plan = hand_plan(task, RIGHT_DROPS_A[1:], LEFT_DROPS_B)
    assert (plan.frames[0].arms["right"].gripper, plan.frames[0].arms["right"].holding) == ("closed", "a")
    pickplan.check(plan, scene, db)
    err = violation(hand_plan(task, [("stay", 0, (0, 1, 0)), *RIGHT_DROPS_A[1:]], LEFT_DROPS_B), scene, db)
    assert (err.step, err.arm, err.rule) == (1, "right", "phase-order")
    crowded, _ = started(tmp_path, arms=drop, pieces={0: {"pick_mm": None}, 2: {"pick_mm": [200, 0]}})
    err = violation(plan, crowded, db, lambda d: d["pieces"][2].update(pick_mm=[200, 0, 110], pick_cell=[0, 1, 0]))
    assert (err.step, err.arm, err.rule) == (0, "right", "start") and "where another part lies" in err.detail


# --- relays, parks, stopped arms ------------------------------------------------------------------
# On the open 2 x 4 cell in mode 2 with relays: any: a lies at (0, 0) below the right arm and goes to
# (0, 3); the right arm leaves it at (0, 1) and steps aside to (1, 0), the left arm comes from (1, 3),
# picks it there and delivers it.


def phases(kind: str, cell, part: str = "a") -> list:
    return [(kind, phase, cell, part) for phase in (1, 2, 3)]


def stays(n: int, cell) -> list:
    return [("stay", 0, cell)] * n


RIGHT_LEAVES_A = [*phases("pick", (0, 0, 0)), ("move", 0, (0, 1, 0)), *phases("drop", (0, 1, 0))]
LEFT_COMES_FOR_A = [*stays(6, (1, 3, 0)), ("move", 0, (1, 2, 0)), ("move", 0, (0, 1, 0)), *phases("pick", (0, 1, 0))]
LEFT_TAKES_A = [*LEFT_COMES_FOR_A, ("move", 0, (0, 2, 0)), ("move", 0, (0, 3, 0)), *phases("drop", (0, 3, 0))]
HANDED_OVER = (RIGHT_LEAVES_A + [("move", 0, (1, 0, 0))], LEFT_TAKES_A)


def handover_scene(folder: Path, left_reach=None, mode=2, pieces=(((0, 0), (0, 3)),), **fields):
    """(scene, database): the open 2 x 4 cell, the left arm reaching only `left_reach` if given; the right
    arm at (0, 0), the left arm at (1, 3); pieces a, b, ... as (pick, place); relays: any unless fields say."""
    db = open_db(nx=2, ny=4)
    if left_reach is not None:
        db.reach["left"][:] = False
        for cell in left_reach:
            db.reach["left"][cell] = True
    n = len(list(folder.glob("scene*.yaml")))
    fields = {
        "relays": "any",
        "arms": [{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        "pieces": [
            {"name": chr(ord("a") + k), "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)}
            for k, (pick, place) in enumerate(pieces)
        ],
    } | fields
    scene = pickplan.load_scene(
        write_scene(folder / f"scene{n}.yaml", db.write(folder / f"db{n}"), mode=mode, **fields)
    )
    return scene, pickplan.load_database(scene.database)


def test_part_handed_over_through_a_relay_cell(tmp_path):
    scene, db = handover_scene(tmp_path)
    plan = hand_plan(build_task(scene, db), *HANDED_OVER)
    assert plan.frames[7].arms["right"].holding is None and plan.frames[11].arms["left"].holding == "a"
    pickplan.check(plan, scene, db)


@pytest.mark.parametrize(
    "fields",
    [
        {"relays": "needed"},  # either arm carries a alone
        {"relays": "none"},
        {"relay_cells": [[300, 0]]},  # (1, 1) only
        {"no_relay_cells": [[200, 0]]},  # (0, 1) ruled out
    ],
    ids=["relays-needed", "relays-none", "another-cell-listed", "cell-ruled-out"],
)
def test_drop_at_a_cell_that_is_no_relay_cell(tmp_path, fields):
    scene, db = handover_scene(tmp_path, **fields)
    err = violation(hand_plan(build_task(scene, db), *HANDED_OVER), scene, db)
    assert (err.step, err.arm, err.rule) == (5, "right", "relay") and "[0, 1, 0] is neither a's place" in err.detail


def test_relay_cell_joined_to_both_starts(tmp_path):
    """The left arm reaches (0, 1) and its corner (1, 2), (1, 3): a diagonal joins them in mode 2, nothing in
    mode 1, where (0, 1) is no relay cell."""
    reach, pieces = [(0, 1, 0), (1, 2, 0), (1, 3, 0)], (((0, 0), (1, 2)),)
    scene, db = handover_scene(tmp_path, reach, pieces=pieces)
    left = [*LEFT_COMES_FOR_A, ("move", 0, (1, 2, 0)), *phases("drop", (1, 2, 0))]
    plan = hand_plan(build_task(scene, db), HANDED_OVER[0], left)
    pickplan.check(plan, scene, db)
    scene, db = handover_scene(tmp_path, reach, mode=1, pieces=pieces)
    err = violation(plan, scene, db, lambda data: data.update(mode=1))
    assert (err.step, err.arm, err.rule) == (5, "right", "relay"), err


def test_picked_at_the_relay_cell_by_the_arm_that_left_it(tmp_path):
    scene, db = handover_scene(tmp_path)
    err = violation(hand_plan(build_task(scene, db), RIGHT_LEAVES_A + phases("pick", (0, 1, 0)), []), scene, db)
    assert (err.step, err.arm, err.rule) == (8, "right", "relay") and "carried a already" in err.detail, err


def test_drop_at_a_relay_cell_where_a_part_waits(tmp_path):
    """The right arm leaves a at (0, 1), picks b at (1, 0) and would leave it at (0, 1) too."""
    scene, db = handover_scene(tmp_path, pieces=(((0, 0), (0, 3)), ((1, 0), (1, 2))))
    right = RIGHT_LEAVES_A + [("move", 0, (1, 0, 0)), *phases("pick", (1, 0, 0), "b"), ("move", 0, (0, 1, 0))]
    err = violation(hand_plan(build_task(scene, db), right + phases("drop", (0, 1, 0), "b"), []), scene, db)
    assert (err.step, err.arm, err.rule) == (13, "right", "drop") and "another part lies" in err.detail, err


def test_part_left_at_a_relay_cell_is_not_delivered(tmp_path):
    scene, db = handover_scene(tmp_path)
    err = violation(hand_plan(build_task(scene, db), RIGHT_LEAVES_A, []), scene, db)
    assert (err.step, err.rule) == (7, "goal") and "not delivered: a" in err.detail, err


def test_park(tmp_path):
    """The right arm's park is (1, 0): the plan that ends it there is valid, one that ends it at (1, 1) is not."""
    parked = {"name": "right", "start_mm": [200, -100, 180], "park_mm": [300, -100, 180]}
    scene, db = handover_scene(tmp_path, arms=[parked, {"name": "left", "start_mm": [300, 200, 180]}])
    pickplan.check(hand_plan(build_task(scene, db), *HANDED_OVER), scene, db)
    err = violation(
        hand_plan(build_task(scene, db), RIGHT_LEAVES_A + [("move", 0, (1, 1, 0))], LEFT_TAKES_A), scene, db
    )
    assert (err.step, err.arm, err.rule) == (16, "right", "park") and "not at its park" in err.detail, err


@pytest.mark.parametrize("park", [None, [300, 100, 180]], ids=["no-park", "park"])
def test_stopped_arm(tmp_path, park):
    """The left arm is out of service and the right arm delivers a and b. Without a park the left arm never
    moves; with one, (1, 2), it may, and must end there; it never picks."""
    left = {"name": "left", "start_mm": [300, 200, 180], "stopped": True} | ({"park_mm": park} if park else {})
    arms = [{"name": "right", "start_mm": [200, -100, 180]}, left]
    scene, db = handover_scene(tmp_path, pieces=(((0, 0), (0, 2)), ((1, 2), (1, 1))), arms=arms)
    task = build_task(scene, db)
    right = [*phases("pick", (0, 0, 0)), ("move", 0, (0, 1, 0)), ("move", 0, (0, 2, 0)), *phases("drop", (0, 2, 0))]
    right += [("move", 0, (1, 2, 0)), *phases("pick", (1, 2, 0), "b"), ("move", 0, (1, 1, 0))]
    right += phases("drop", (1, 1, 0), "b")
    to_park = [*stays(12, (1, 3, 0)), ("move", 0, (1, 2, 0))]  # as the right arm leaves (1, 2)
    if park is None:
        pickplan.check(hand_plan(task, right, []), scene, db)
        err = violation(hand_plan(task, right, to_park), scene, db)
        assert (err.step, err.arm, err.rule) == (13, "left", "stopped") and "has no park" in err.detail, err
    else:
        pickplan.check(hand_plan(task, right, to_park), scene, db)
        err = violation(hand_plan(task, right, []), scene, db)
        assert (err.step, err.arm, err.rule) == (len(right), "left", "park"), err
    picks = [("move", 0, (1, 2, 0)), *phases("pick", (1, 2, 0), "b")]
    err = violation(hand_plan(task, phases("pick", (0, 0, 0)), picks), scene, db)
    assert (err.step, err.arm, err.rule) == (1 if park is None else 2, "left", "stopped"), err


@pytest.mark.parametrize("relays", ["needed", "any", "none"])
@pytest.mark.parametrize("mode", [1, 2, 4])
@pytest.mark.parametrize("strict", [False, True])
def test_relay_cells_and_routes_are_the_tasks(relays, mode, strict):
    """The validator's own relay cells, hand-overs and routes (worked out from the scene and the database)
    are the task compiler's, on the published cell with parts only a chain of arms delivers."""
    scene = pickplan.load_scene(Path(__file__).parents[1] / "examples" / "yumi_2parts_published_db.yaml")
    db = pickplan.load_database(scene.database)
    pieces = [((300, -250), (400, 450)), ((400, 50), (300, -350))]  # one arm alone carries these
    pieces += [((200, -450), (200, 450))] if relays != "none" else []  # no arm alone this
    pieces = [{"name": f"p{n}", "pick_mm": pick, "place_mm": place} for n, (pick, place) in enumerate(pieces)]
    fields = {"relays": relays, "mode": mode, "strict_table_reach": strict, "pieces": pieces}
    scene = Scene.model_validate(scene.model_dump(by_alias=True) | fields)
    task = build_task(scene, db)
    source, target = {p.name: p.pick for p in task.parts}, {p.name: p.place for p in task.parts}
    mine = _Handovers(scene, db, task.layers, source, target)
    assert np.array_equal(mine.relay.ravel(), task.relay_cells.reshape(db.grid.shape)[:, :, 0].ravel())
    assert {p.name: sorted(p.routes) for p in task.parts} == {p: sorted(r) for p, r in mine.routes.items()}
    for (a, giver), (b, taker) in itertools.permutations(enumerate(task.arms), 2):
        assert set(task.relays_between(a, b)) == {
            db.grid.flat((i, j, 0)) for i, j in np.argwhere(mine.between(giver.name, taker.name))
        }
    assert [p.name for p in task.parts if p.relayed] == {"needed": ["p2"], "any": ["p0", "p1", "p2"], "none": []}[
        relays
    ]
