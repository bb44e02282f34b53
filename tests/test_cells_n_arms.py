"""Cells of more than one robot and more than two arms: the real Pinocchio models and coal, no mocks."""

from __future__ import annotations

import itertools
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml

from pickplan.api import solve
from pickplan.database.build import build_database
from pickplan.database.computed import inputs_hash, shipped_database
from pickplan.database.kinematics import IK_POSITION_TOL_M, IK_ROTATION_TOL_RAD, link_shapes, load_arms, transforms
from pickplan.database.npz import load_npz, npz_meta, save_npz
from pickplan.plan.validate import check
from pickplan.scene.cell import load_cell
from pickplan.scene.scene import ComputedDatabase
from pickplan.sets.instances import random_scene
from tests.conftest import one_line_exit_2

ROBOTS = Path(__file__).resolve().parents[1] / "src/pickplan/robots"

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


def _turned_yumi(tmp_path, arm_edit: dict, cell_edit: dict) -> str:
    """The yumi_pair cell's east YuMi alone (turned to face west), over its own half of the table."""
    data = yaml.safe_load((ROBOTS / "yumi_pair.cell.yaml").read_text())
    data["robots"] = data["robots"][1:]
    for arm in data["robots"][0]["arms"]:
        arm.pop("tool_rpy_deg")
        arm.update(arm_edit)
    data |= {"name": "turned_yumi", **cell_edit}
    data["grid"] |= {"x_mm": {"start": 500, "step": 100, "count": 5}, "layers_mm": [180]}
    path = tmp_path / f"turned{len(list(tmp_path.iterdir()))}.cell.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_a_turned_robot_reaches_as_far_with_its_own_tool_orientation_or_a_free_yaw(tmp_path):
    """One tool orientation for the cell leaves the turned YuMi's right arm short of most of its table;
    its own orientation (turned as its base) or a free rotation about the vertical gives it back."""
    cells = {
        "cell's": _turned_yumi(tmp_path, {}, {}),
        "own": _turned_yumi(tmp_path, {"tool_rpy_deg": [180, 0, 180]}, {}),
        "free": _turned_yumi(tmp_path, {}, {"tool_yaw": "free"}),
    }
    built = {name: build_database(load_cell(path)) for name, path in cells.items()}
    reach = {name: {arm: int(d.table_reach.sum()) for arm, d in db.arms.items()} for name, (db, _) in built.items()}
    published_side = load_npz(shipped_database("yumi")).arms["right"].table_reach.sum()
    assert reach["cell's"]["e_right"] < 0.6 * published_side, reach
    for name in ("own", "free"):
        assert reach[name]["e_right"] >= 0.9 * published_side, reach
        assert reach[name]["e_left"] >= reach["cell's"]["e_left"], reach

    db, _ = built["free"]
    arms = load_arms(load_cell(cells["free"]))
    down = pin.rpy.rpyToMatrix(*np.radians([180, 0, 0]))
    yaws = []
    for name, data in db.arms.items():
        for i, j in zip(*np.nonzero(data.table_reach)):
            pose = arms[name].tool_pose(data.table_q[i, j])
            target = np.array([db.grid.xs_mm[i], db.grid.ys_mm[j], db.grid.table_z_mm]) / 1000
            assert np.linalg.norm(pose.translation - target) < IK_POSITION_TOL_M
            turn = down.T @ pose.rotation  # a rotation about the tool's z axis only
            assert abs(turn[2, 2] - 1) < 1 - np.cos(IK_ROTATION_TOL_RAD)
            yaws.append(np.degrees(np.arctan2(turn[1, 0], turn[0, 0])))
    assert np.ptp(yaws) > 5, "the yaw is the IK's own, not the cell's"


def test_the_third_robot_inside_another_is_named(tmp_path, capsys):
    out = tmp_path / "db.npz"
    one_line_exit_2(
        capsys,
        ["db", "build", _three_urs(tmp_path, [950, 50, 0]), "-o", str(out)],
        "robots[1] (ur_e) and robots[2] (ur_n) are placed inside each other",
    )
    assert not out.exists()


def test_an_arm_that_reaches_no_waypoint_is_named(tmp_path, capsys):
    out = tmp_path / "db.npz"
    one_line_exit_2(
        capsys, ["db", "build", _three_urs(tmp_path, [500, 3000, 0]), "-o", str(out)], "arm n reaches no waypoint"
    )
    assert not out.exists()


def test_robots_sharing_link_names_are_told_to_take_prefixes(tmp_path, capsys):
    path = Path(_three_urs(tmp_path, [500, 900, 0]))
    data = yaml.safe_load(path.read_text())
    data["robots"][2]["prefix"] = "e_"
    data["robots"][2]["arms"][0]["tool_frame"] = "e_tool0"
    path.write_text(yaml.safe_dump(data))
    one_line_exit_2(
        capsys,
        ["db", "build", str(path), "-o", str(tmp_path / "db.npz")],
        "robots[2] (ur_n) repeats the link or joint name 'e_base_link' of robots[1] (ur_e)",
        "prefix",
    )


N_ARM_CELLS = ("yumi_pair", "ur5e_trio", "yumi_quad")


@pytest.mark.parametrize("cell", N_ARM_CELLS)
def test_every_arm_of_a_shipped_cell_reaches_a_share_of_the_table_and_meets_its_neighbours(cell):
    db = load_npz(shipped_database(cell))
    reach = {name: arm.table_reach for name, arm in db.arms.items()}
    table = next(iter(reach.values())).size
    for name, r in reach.items():
        assert r.sum() >= 0.2 * table, f"{name} reaches {r.sum()} of {table} table points"
    # arms that share table points, as a graph: one piece, so parts can pass between any two arms' regions
    sharing = {a: {b for b in reach if b != a and (reach[a] & reach[b]).sum() >= 2} for a in reach}
    seen, todo = set(), [next(iter(reach))]
    while todo:
        arm = todo.pop()
        if arm not in seen:
            seen.add(arm)
            todo += sharing[arm]
    assert seen == set(reach), sharing


def _coal_distance_mm(arms, db, a: str, b: str, cell_a: int, cell_b: int) -> float:
    posed = []
    for name, cell in ((a, cell_a), (b, cell_b)):
        shapes, _, _ = link_shapes(arms[name])
        q = db.arms[name].q.reshape(-1, db.arms[name].q.shape[-1])[cell]
        posed.append((shapes, transforms(arms[name].link_frames(q))))
    (sa, pa), (sb, pb) = posed
    return 1000 * min(
        coal.distance(x, tx, y, ty, coal.DistanceRequest(), coal.DistanceResult())
        for x, tx in zip(sa, pa)
        for y, ty in zip(sb, pb)
    )


def test_arms_recorded_apart_are_apart_and_distances_are_exact_below_the_bound():
    """The 8-arm cell's pairs recorded apart hold no table, only a bound: coal finds every sampled pair of
    their waypoints at least that far apart. In the pairs computed waypoint by waypoint, a distance below
    apart_mm is coal's own and one above it is a lower bound."""
    loaded = load_cell("yumi_quad")
    db, arms = load_npz(shipped_database("yumi_quad")), load_arms(loaded)
    apart_mm = loaded.cell.apart_mm
    assert db.apart and all(bound >= apart_mm for bound in db.apart.values())
    rng = np.random.default_rng(0)
    for a, b in itertools.combinations(db.arms, 2):
        table = db.distance(a, b)
        assert table.shape == (db.grid.n_cells,) * 2
        cells_a, cells_b = (np.flatnonzero(db.arms[n].reach) for n in (a, b))
        for ca, cb in zip(rng.choice(cells_a, 4), rng.choice(cells_b, 4)):
            measured, stored = _coal_distance_mm(arms, db, a, b, ca, cb), table[ca, cb]
            if (a, b) in db.apart or stored >= apart_mm:
                assert measured >= stored - 1e-3, (a, b, ca, cb)
            else:
                assert max(measured, 0) == pytest.approx(stored, abs=0.01), (a, b, ca, cb)
    pair, bound = next(iter(db.apart.items()))
    assert not db.distance(*pair).flags.writeable and np.all(db.distance(*pair) == bound)


def test_a_pair_recorded_apart_is_stored_as_its_bound_alone(tmp_path):
    db = load_npz(shipped_database("yumi_quad"))
    save_npz(db, tmp_path / "q.npz", "x")
    with np.load(tmp_path / "q.npz") as f:
        stored = [k for k in f.files if k.startswith("distance")]
    assert len(stored) == len(db.distances) - len(db.apart)
    again = load_npz(tmp_path / "q.npz")
    assert again.apart == db.apart
    for pair in db.distances:
        assert np.array_equal(again.distance(*pair), db.distance(*pair))


@pytest.mark.parametrize("cell", N_ARM_CELLS)
def test_shipped_n_arm_databases_are_up_to_date_with_their_cells(cell):
    """(The values are rebuilt and compared in test_dbbuild.py's test_shipped_databases_are_fresh.)"""
    assert npz_meta(shipped_database(cell))["inputs_hash"] == inputs_hash(load_cell(cell)), f"rebuild {cell}.npz"


@pytest.mark.slow
@pytest.mark.parametrize("cell", N_ARM_CELLS)
def test_a_small_scene_of_each_shipped_cell_solves_and_validates(cell):
    db = load_npz(shipped_database(cell))
    scene = random_scene(db, 2, np.random.default_rng(1), spec=ComputedDatabase(kind="computed", cell=cell))
    solution = solve(scene, planner="fast", time_limit=120)
    assert solution.plan is not None and len(solution.plan.arms) == len(db.arms)
    check(solution.plan, solution.prepared.scene, solution.prepared.database)
