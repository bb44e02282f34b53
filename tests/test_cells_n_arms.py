"""Cells of more than one robot and more than two arms: the real Pinocchio models and coal, no mocks."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from pickplan.cli import main
from pickplan.database.kinematics import load_arms
from pickplan.scene.cell import load_cell

UR_HOME = [0, -90, 90, -90, -90, 0]


def _ur(name: str, prefix: str, base_mm, yaw_deg: float = 0) -> dict:
    return {
        "name": name,
        "urdf": "package:ur5e/ur5e.urdf",
        "prefix": prefix,
        "base_mm": base_mm,
        "base_rpy_deg": [0, 0, yaw_deg],
        "arms": [
            {"name": name.removeprefix("ur_"), "tool_frame": f"{prefix}tool0", "controller": "ur", "home_deg": UR_HOME}
        ],
    }


def _three_urs(tmp_path, north_mm) -> str:
    cell = {
        "schema": "pickplan.cell/1",
        "name": "three_urs",
        "robots": [
            _ur("ur_w", "w_", [0, 0, 0], 180),
            _ur("ur_e", "e_", [1000, 0, 0]),
            _ur("ur_n", "n_", north_mm, -90),
        ],
        "grid": {"x_mm": {"start": 300, "step": 100, "count": 5}, "y_mm": {"start": -300, "step": 100, "count": 7}},
    }
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(cell))
    return str(path)


@pytest.mark.parametrize("north_mm", [[500, 700, 0], [500, 900, 0]])
def test_three_copies_of_one_urdf_load_as_three_arms(tmp_path, north_mm):
    arms = load_arms(load_cell(_three_urs(tmp_path, north_mm)))
    assert list(arms) == ["w", "e", "n"]
    assert [arm.joint_names[0] for arm in arms.values()] == [
        "w_shoulder_pan_joint",
        "e_shoulder_pan_joint",
        "n_shoulder_pan_joint",
    ]


def _one_line_exit_2(capsys, argv, *fragments):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err


def test_the_third_robot_inside_another_is_named(tmp_path, capsys):
    out = tmp_path / "db.npz"
    _one_line_exit_2(
        capsys,
        ["db", "build", _three_urs(tmp_path, [950, 50, 0]), "-o", str(out)],
        "robots[1] (ur_e) and robots[2] (ur_n) are placed inside each other",
    )
    assert not out.exists()


def test_robots_sharing_link_names_are_told_to_take_prefixes(tmp_path, capsys):
    path = Path(_three_urs(tmp_path, [500, 900, 0]))
    data = yaml.safe_load(path.read_text())
    data["robots"][2]["prefix"] = "e_"
    data["robots"][2]["arms"][0]["tool_frame"] = "e_tool0"
    path.write_text(yaml.safe_dump(data))
    _one_line_exit_2(
        capsys,
        ["db", "build", str(path), "-o", str(tmp_path / "db.npz")],
        "robots[2] (ur_n) repeats the link or joint name 'e_base_link' of robots[1] (ur_e)",
        "prefix",
    )
