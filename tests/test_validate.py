"""The independent validator accepts real plans and names the first violation of
a broken one (step, arm, rule); `pickplan validate` exits 2 on it."""

from __future__ import annotations

import json

import pytest
from conftest import open_db, open_scene, write_scene

import pickplan
from pickplan.cli import main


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
