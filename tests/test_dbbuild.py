"""Databases computed from robot models: the real Pinocchio IK and coal distances, no mocks."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from pickplan.api import solve
from pickplan.cli import main
from pickplan.database.build import build_database
from pickplan.database.compare import compare
from pickplan.database.computed import database_for, inputs_hash, shipped_database
from pickplan.database.kinematics import IK_POSITION_TOL_M, IK_ROTATION_TOL_RAD, load_arms
from pickplan.database.npz import load_npz, npz_meta
from pickplan.database.seed_csv import export_seed_csv, load_seed_csv
from pickplan.plan.validate import check
from pickplan.scene.cell import SHIPPED_CELLS, load_cell
from tests.conftest import one_line_exit_2

ROBOTS = Path(__file__).resolve().parents[1] / "src/pickplan/robots"


@pytest.fixture(scope="module")
def yumi():
    loaded = load_cell("yumi")
    db, report = build_database(loaded)
    return loaded, db, report


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def test_every_configuration_puts_the_tool_on_its_waypoint_down_inside_limits_without_collision(yumi):
    loaded, db, _ = yumi
    arms = load_arms(loaded)
    down = pin.rpy.rpyToMatrix(*np.radians(loaded.cell.tool_rpy_deg))
    margin = np.radians(loaded.cell.joint_margin_deg)
    checked = 0
    for name, data in db.arms.items():
        arm = arms[name]
        for plane, (reach, q) in enumerate(
            [(data.table_reach[..., None], data.table_q[:, :, None]), (data.reach, data.q)]
        ):
            for i, j, k in zip(*np.nonzero(reach)):
                z = db.grid.table_z_mm if plane == 0 else db.grid.zs_mm[k]
                pose = arm.tool_pose(q[i, j, k])
                target = np.array([db.grid.xs_mm[i], db.grid.ys_mm[j], z]) / 1000
                assert np.linalg.norm(pose.translation - target) < IK_POSITION_TOL_M
                assert np.linalg.norm(pin.log3(down.T @ pose.rotation)) < IK_ROTATION_TOL_RAD
                assert np.all(q[i, j, k] >= data.lower + margin - 1e-9)
                assert np.all(q[i, j, k] <= data.upper - margin + 1e-9)
                assert not arm.collides(q[i, j, k])
                checked += 1
    assert checked > 200  # both arms reach most of the grid


def test_distances_follow_the_published_convention(yumi):
    _, db, _ = yumi
    dist = db.distance("right", "left")
    reach = np.outer(db.arms["right"].reach.ravel(), db.arms["left"].reach.ravel())
    assert np.all(dist[~reach] == 0)
    assert np.all(dist >= 0)
    same = np.arange(db.grid.n_cells)
    both = db.arms["right"].reach.ravel() & db.arms["left"].reach.ravel()
    assert np.all(dist[same[both], same[both]] < 50), "two grippers at one waypoint must collide"
    assert dist.max() > 50, "arms far apart must be free"


def test_neighbouring_waypoints_get_close_joint_values_in_the_bottom_layer(yumi):
    """No flips: a 100 mm step moves no joint by more than 60 degrees (the published study: at most 47)."""
    _, db, report = yumi
    for name, data in db.arms.items():
        q, reach = data.q[:, :, 0], data.reach[:, :, 0]
        steps = [
            np.abs(q[i, j] - q[i + di, j + dj]).max()
            for i, j in zip(*np.nonzero(reach))
            for di, dj in ((1, 0), (0, 1))
            if i + di < reach.shape[0] and j + dj < reach.shape[1] and reach[i + di, j + dj]
        ]
        assert np.degrees(max(steps)) < 60, name
        assert report.arms[name].largest_jump_deg >= np.degrees(max(steps)) - 1e-6


def test_database_file_round_trip_and_rebuild_skipped_when_unchanged(tmp_path):
    out = tmp_path / "ur.npz"
    first = database_for(load_cell("ur5e_pair"), out=out)
    assert first.rebuilt and out.is_file()
    again = database_for(load_cell("ur5e_pair"), out=out)
    assert not again.rebuilt
    loaded = load_npz(out)
    for name, arm in first.database.arms.items():
        assert np.array_equal(loaded.arms[name].reach, arm.reach)
        assert np.allclose(loaded.arms[name].q, arm.q)
        assert loaded.arms[name].controller == "ur"
    assert np.allclose(loaded.distance("west", "east"), first.database.distance("west", "east"), atol=1e-3)

    cell_file = tmp_path / "cell.yaml"
    data = yaml.safe_load((ROBOTS / "ur5e_pair.cell.yaml").read_text())
    data["joint_margin_deg"] = 6
    for robot in data["robots"]:
        robot["urdf"] = str(ROBOTS / "ur5e/ur5e.urdf")
    cell_file.write_text(yaml.safe_dump(data))
    changed = load_cell(cell_file)
    assert inputs_hash(changed) != npz_meta(out)["inputs_hash"]
    assert database_for(changed, out=out).rebuilt


@pytest.mark.parametrize(
    "cell",
    ["yumi", "ur5e_pair", "ur5e_trio", *(pytest.param(c, marks=pytest.mark.slow) for c in ("yumi_pair", "yumi_quad"))],
)
def test_shipped_databases_are_fresh(cell, yumi):
    """The packaged .npz must be what the shipped models give today (rebuild with `pickplan db build CELL
    -o src/pickplan/robots/CELL.npz` after changing a model)."""
    loaded = load_cell(cell)
    shipped = shipped_database(cell)
    assert npz_meta(shipped)["inputs_hash"] == inputs_hash(loaded), f"rebuild {shipped.name}"
    built = yumi[1] if cell == "yumi" else build_database(loaded)[0]
    packaged = load_npz(shipped)
    for name, arm in built.arms.items():
        assert np.array_equal(packaged.arms[name].reach, arm.reach)
        assert np.allclose(packaged.arms[name].q, arm.q, atol=1e-6)
    pair = next(iter(built.distances))
    assert np.allclose(packaged.distance(*pair), built.distance(*pair), atol=1e-2)


def test_seed_csv_export_reads_back_as_the_same_database(yumi, tmp_path):
    _, db, _ = yumi
    export_seed_csv(db, tmp_path)
    back = load_seed_csv(tmp_path / "db_joint_cfg.csv", tmp_path / "db_collision.csv")
    for name, arm in db.arms.items():
        assert np.array_equal(back.arms[name].reach, arm.reach)
        assert np.abs(np.degrees(back.arms[name].q - arm.q)).max() < 1e-4 + 1e-9  # 4 decimals in degrees
    loss = db.distance("right", "left") - back.distance("right", "left")  # whole mm, rounded down
    assert np.all(loss >= 0) and np.all(loss < 1)
    agreement = compare(db, back)
    assert all(counts[1] == counts[2] == 0 for planes in agreement.reach.values() for counts in planes)
    assert agreement.collision[1] == agreement.collision[2] == 0, "export changed which pairs collide"


def test_computed_yumi_agrees_with_the_published_study(yumi, seed_db):
    """Regression floor for the YuMi model (docs/database.md has the full comparison)."""
    _, db, _ = yumi
    seed = load_seed_csv(seed_db / "db_joint_cfg.csv", seed_db / "db_collision.csv")
    agreement = compare(seed, db, 50)
    assert agreement.rate(agreement.collision) >= 0.85
    for planes in agreement.reach.values():
        assert np.mean([agreement.rate(c) for c in planes]) >= 0.8


def test_second_cell_two_ur_arms_solves_and_validates(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(
        yaml.safe_dump(
            {
                "schema": "pickplan.scene/1",
                "database": {"kind": "computed", "cell": "ur5e_pair"},
                "mode": 2,
                "arms": [{"name": "west", "start_mm": [300, -300, 150]}, {"name": "east", "start_mm": [700, 300, 150]}],
                "pieces": [
                    {"name": "p1", "pick_mm": [400, -200], "place_mm": [600, 200]},
                    {"name": "p2", "pick_mm": [600, -200], "place_mm": [400, 200]},
                ],
            }
        )
    )
    solution = solve(scene)
    plan = solution.plan
    assert plan is not None and plan.optimal
    assert {a.controller for a in plan.arms} == {"ur"} and plan.arms[0].robot == "ur5e"
    check(plan, solution.prepared.scene, solution.prepared.database)  # solve validated too; this is explicit


def test_cli_build_compare_export(tmp_path, capsys, seed_db):
    out = tmp_path / "y.npz"
    assert main(["db", "build", "yumi", "-o", str(out), "--json"]) == 0
    assert main(["db", "build", "yumi", "-o", str(out)]) == 0
    assert "up to date" in capsys.readouterr().out
    assert main(["db", "compare", str(seed_db), str(out)]) == 0
    text = capsys.readouterr().out
    assert "collision at 50 mm" in text and "reach" in text
    assert main(["db", "export", str(out), "--format", "seed-csv", "-o", str(tmp_path / "csv")]) == 0
    assert (tmp_path / "csv/db_collision.csv").read_text().count("\n") == 22501


# --- bad input: one line, exit 2, nothing written --------------------------------


def _cell_with(tmp_path, edit) -> Path:
    data = yaml.safe_load((ROBOTS / "ur5e_pair.cell.yaml").read_text())
    shutil.copy(ROBOTS / "ur5e/ur5e.urdf", tmp_path / "ur5e.urdf")
    for robot in data["robots"]:
        robot["urdf"] = "ur5e.urdf"
    edit(data, tmp_path)
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _not_xml(data, folder):
    (folder / "ur5e.urdf").write_text("<robot name='x'><link name='a'></robot>")


def _bad_joint(data, folder):
    text = (folder / "ur5e.urdf").read_text().replace('<parent link="wrist_2_link"/>', '<parent link="nowhere"/>')
    (folder / "ur5e.urdf").write_text(text)


def _no_tool(data, folder):
    data["robots"][0]["arms"][0]["tool_frame"] = "w_gripper_tip"


def _far_grid(data, folder):
    data["grid"]["x_mm"] = {"start": 5000, "step": 100, "count": 3}


def _same_base(data, folder):
    data["robots"][1]["base_mm"] = [50, 0, 0]


@pytest.mark.parametrize(
    "edit,fragments",
    [
        (_not_xml, ["ur5e.urdf:1", "not well-formed XML"]),
        (_bad_joint, ["ur5e.urdf", "Pinocchio cannot build"]),
        (_no_tool, ["tool_frame 'w_gripper_tip'"]),
        (_far_grid, ["no arm reaches any waypoint"]),
        (_same_base, ["placed inside each other", "base_mm"]),
    ],
)
def test_bad_cells_are_rejected(tmp_path, capsys, edit, fragments):
    cell = _cell_with(tmp_path, edit)
    out = tmp_path / "db.npz"
    code = main(["db", "build", str(cell), "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err
    assert not out.exists() and not list(tmp_path.glob(".*.tmp"))


def test_damaged_database_files_and_bad_outputs_are_rejected(tmp_path, capsys):
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(shipped_database("yumi").read_bytes()[:20000])
    one_line_exit_2(
        capsys,
        ["db", "export", str(truncated), "--format", "seed-csv", "-o", str(tmp_path / "o")],
        "cut.npz",
        "not a pickplan database file",
    )
    one_line_exit_2(capsys, ["db", "compare", str(tmp_path / "missing.npz"), "yumi"], "no such database file")
    one_line_exit_2(capsys, ["db", "build", "yumi", "-o", str(tmp_path / "db.bin")], "must end in .npz")
    blocker = tmp_path / "afile"
    blocker.write_text("keep me")
    one_line_exit_2(capsys, ["db", "export", "yumi", "--format", "seed-csv", "-o", str(blocker)], "afile")
    assert blocker.read_text() == "keep me"
    assert not (tmp_path / "o").exists()


def test_inline_cell_errors_name_the_cells_own_field(tmp_path, capsys):
    data = yaml.safe_load((ROBOTS / "ur5e_pair.cell.yaml").read_text())
    data["robots"][0]["colour"] = "red"
    scene = tmp_path / "scene.yaml"
    scene.write_text(
        yaml.safe_dump(
            {
                "schema": "pickplan.scene/1",
                "database": {"kind": "computed", "cell": data},
                "mode": 1,
                "arms": [{"name": "west", "start_mm": [300, -300, 150]}, {"name": "east", "start_mm": [700, 300, 150]}],
                "pieces": [{"name": "p1", "pick_mm": [400, -200], "place_mm": [600, 200]}],
            }
        )
    )
    one_line_exit_2(capsys, ["pddl", str(scene), "-o", str(tmp_path / "out")], "robots[0].colour: unknown field")


@pytest.mark.parametrize("cell", SHIPPED_CELLS)
def test_joint_limits_read_from_the_urdf_are_the_robot_models(cell):
    """A database loaded from files takes its arms' joint names and limits from the URDF
    directly (no Pinocchio): the same chain, order and values as the robot model's."""
    from pickplan.database.kinematics import load_arms
    from pickplan.database.urdf_limits import arm_limits

    loaded = load_cell(cell)
    read, model = arm_limits(loaded), load_arms(loaded)
    assert list(read) == list(model)
    for name, arm in model.items():
        assert read[name].joint_names == arm.joint_names
        assert (read[name].robot, read[name].controller) == (arm.robot, arm.controller)
        for limit in ("lower", "upper", "velocity"):
            np.testing.assert_array_equal(getattr(read[name], limit), getattr(arm, limit))
