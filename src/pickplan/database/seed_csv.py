"""The published RobotStudio layout (db_joint_cfg.csv + db_collision.csv): read any file in it,
and write any two-arm YuMi database in it (docs/database.md describes the layout). The published
database itself ships with the package (pickplan.database, folder published/)."""

from __future__ import annotations

import dataclasses
import os
from importlib.resources import files
from pathlib import Path

import numpy as np

from pickplan.database.model import ArmData, Database, Grid
from pickplan.database.urdf_limits import arm_limits
from pickplan.errors import InputError
from pickplan.files import MAX_DATABASE_BYTES, read_text, write_files
from pickplan.scene.cell import load_cell

SEED_ARMS = ("right", "left")  # CSV column blocks, in file order
# The CSV has J1..J7 in ABB order; the model's chain order is 1, 2, 7, 3, 4, 5, 6.
_ABB_TO_CHAIN = [0, 1, 6, 2, 3, 4, 5]  # chain position -> CSV J column
SEED_DB_ENV = "PICKPLAN_SEED_DB"  # a folder in the published layout used instead of the shipped one


def published_dir() -> Path:
    """The folder of the published database: $PICKPLAN_SEED_DB if set, else the one shipped with pickplan."""
    override = os.environ.get(SEED_DB_ENV)
    if override:
        folder = Path(override)
        if not folder.is_dir():
            raise InputError(
                f"{SEED_DB_ENV}={override}: no such folder (it must hold db_joint_cfg.csv and db_collision.csv)"
            )
        return folder
    return Path(str(files("pickplan.database") / "published"))


def load_published() -> Database:
    """The published RobotStudio YuMi database (docs/database.md), from published_dir()."""
    folder = published_dir()
    db = load_seed_csv(folder / "db_joint_cfg.csv", folder / "db_collision.csv")
    return db if os.environ.get(SEED_DB_ENV) else dataclasses.replace(db, source="published")


def load_seed_csv(joints: Path, collision: Path) -> Database:
    """Read db_joint_cfg.csv and db_collision.csv (layout: docs/database.md, "The published CSV layout")."""
    jrows = _read_numeric_csv(joints, skip=3, columns=22)
    xs, ys, zs = (np.unique(jrows[:, c]) for c in range(3))
    if len(zs) < 2:
        raise InputError(f"{joints}: need the table plane and at least one travel layer, found Z = {zs.tolist()}")
    table_z, travel_z = zs[0], zs[1:]
    grid = Grid(xs, ys, travel_z, float(table_z))
    nx, ny = len(xs), len(ys)
    expected = nx * ny * len(zs)
    if len(jrows) != expected:
        raise InputError(
            f"{joints}: {len(jrows)} waypoint rows, expected {expected} "
            f"({nx} X x {ny} Y x {len(zs)} Z values): file truncated or duplicated rows"
        )
    i = np.searchsorted(xs, jrows[:, 0])
    j = np.searchsorted(ys, jrows[:, 1])
    k = np.searchsorted(zs, jrows[:, 2])  # 0 = table plane
    if len(np.unique(np.stack([i, j, k]), axis=1).T) != expected:
        raise InputError(f"{joints}: some waypoint appears twice (every X, Y, Z combination must appear once)")
    if not np.array_equal(jrows[:, 11:14], jrows[:, 0:3]):
        bad = int(np.argmax(np.any(jrows[:, 11:14] != jrows[:, 0:3], axis=1)))
        raise InputError(f"{joints}:{bad + 4}: left-arm X,Y,Z differ from right-arm X,Y,Z on the same line")

    yumi = arm_limits(load_cell("yumi"))  # the study's robot: joint names and limits from the shipped YuMi model
    arms = {}
    for block, name in enumerate(SEED_ARMS):
        off = 11 * block
        flag = jrows[:, off + 3]
        if not np.all(np.isin(flag, (0, 1))):
            bad = int(np.argmax(~np.isin(flag, (0, 1))))
            raise InputError(f"{joints}:{bad + 4}: reachability flag of the {name} arm must be 0 or 1")
        full_reach = np.zeros((nx, ny, len(zs)), bool)
        full_q = np.zeros((nx, ny, len(zs), 7))
        full_reach[i, j, k] = flag == 1
        full_q[i, j, k] = np.radians(jrows[:, off + 4 : off + 11][:, _ABB_TO_CHAIN])
        model = yumi[name]
        arms[name] = ArmData(
            name=name,
            joint_names=model.joint_names,
            reach=full_reach[:, :, 1:],
            q=full_q[:, :, 1:],
            table_reach=full_reach[:, :, 0],
            table_q=full_q[:, :, 0],
            robot=model.robot,
            controller=model.controller,
            lower=model.lower,
            upper=model.upper,
            velocity=model.velocity,
        )

    crows = _read_numeric_csv(collision, skip=1, columns=7)
    n_travel = grid.n_cells
    if len(crows) != n_travel * n_travel:
        raise InputError(
            f"{collision}: {len(crows)} pair rows, expected {n_travel * n_travel} "
            f"({n_travel} travel waypoints squared): file truncated?"
        )
    left = _flat_cells(collision, grid, crows[:, 0:3], first_line=2)
    right = _flat_cells(collision, grid, crows[:, 3:6], first_line=2)
    dist = np.full((n_travel, n_travel), np.nan)
    dist[right, left] = crows[:, 6]
    if np.isnan(dist).any():
        raise InputError(f"{collision}: some waypoint pairs are missing (others appear twice)")
    return Database(grid=grid, arms=arms, distances={("right", "left"): dist}, source=f"seed-csv:{joints.parent}")


def _flat_cells(path: Path, grid: Grid, xyz: np.ndarray, first_line: int) -> np.ndarray:
    idx = []
    for axis, values in zip((grid.xs_mm, grid.ys_mm, grid.zs_mm), xyz.T, strict=True):
        n = np.clip(np.searchsorted(axis, values), 0, len(axis) - 1)
        bad = axis[n] != values
        if bad.any():
            row = int(np.argmax(bad))
            raise InputError(
                f"{path}:{row + first_line}: waypoint {xyz[row].tolist()} is not on the grid of the joint file"
            )
        idx.append(n)
    return np.ravel_multi_index(tuple(idx), grid.shape)


def _read_numeric_csv(path: Path, skip: int, columns: int) -> np.ndarray:
    lines = read_text(path, "database file", MAX_DATABASE_BYTES).splitlines()
    if any(not line.strip() for line in lines[skip:]):
        first_blank = next(n for n, line in enumerate(lines[skip:], start=skip + 1) if not line.strip())
        if any(line.strip() for line in lines[first_blank:]):
            raise InputError(f"{path}:{first_blank}: blank line inside the data")
    body = [line for line in lines[skip:] if line.strip()]  # trailing blank lines only
    if not body:
        raise InputError(f"{path}: no data lines after the {skip} header line(s)")
    try:
        data = np.loadtxt(body, delimiter=",", ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape[1] != columns:
        # Slow path, only to name the offending line.
        for n, line in enumerate(lines[skip:], start=skip + 1):
            if not line.strip():
                continue
            fields = line.split(",")
            if len(fields) != columns:
                raise InputError(f"{path}:{n}: expected {columns} comma-separated values, found {len(fields)}")
            for f in fields:
                try:
                    float(f)
                except ValueError:
                    raise InputError(f"{path}:{n}: not a number: {f.strip()!r}") from None
        raise InputError(f"{path}: unreadable numeric data")
    if not np.isfinite(data).all():  # in any row: a file holding inf or nan is damaged, used or not
        row, column = np.argwhere(~np.isfinite(data))[0]
        raise InputError(f"{path}:{skip + 1 + row}: not a finite number: {body[row].split(',')[column].strip()!r}")
    return data


_CHAIN_TO_ABB = np.argsort(_ABB_TO_CHAIN)  # CSV J column -> chain position


def export_seed_csv(db: Database, folder: Path) -> list[Path]:
    """db_joint_cfg.csv and db_collision.csv in the published layout (docs/database.md).
    Distances are written as whole millimetres rounded down, so no colliding pair becomes free."""
    if len(db.arms) != 2 or any(len(a.joint_names) != 7 for a in db.arms.values()):
        raise InputError("seed-csv: the published layout holds exactly two 7-axis arms (right block, then left)")
    right, left = db.arms.values()
    grid = db.grid
    z_all = [grid.table_z_mm, *grid.zs_mm]
    joint_lines = [
        f"Gird Size,{len(grid.ys_mm)},{len(grid.xs_mm)},{len(grid.zs_mm)}" + "," * 18,
        "Coordenada,,,Brazo derecho,,,,,,,,Coordenada,,,Brazo izquierdo,,,,,,,",
        "X,Y,Z,Alcance?,J1,J2,J3,J4,J5,J6,J7,X,Y,Z,Alcance?,J1,J2,J3,J4,J5,J6,J7",
    ]
    for k, z in enumerate(z_all):
        for i, x in enumerate(grid.xs_mm):
            for j, y in enumerate(grid.ys_mm):
                blocks = []
                for arm in (right, left):
                    reach = arm.table_reach[i, j] if k == 0 else arm.reach[i, j, k - 1]
                    q = arm.table_q[i, j] if k == 0 else arm.q[i, j, k - 1]
                    angles = np.degrees(q)[_CHAIN_TO_ABB] if reach else np.zeros(7)
                    blocks.append(
                        f"{_mm(x)},{_mm(y)},{_mm(z)},{int(reach)},"
                        + ",".join("0" if not reach else f"{a:.4f}" for a in angles)
                    )
                joint_lines.append(",".join(blocks))
    dist = db.distance(right.name, left.name)  # right rows, left columns
    cells = [grid.cell(n) for n in range(grid.n_cells)]
    order = sorted(range(grid.n_cells), key=lambda n: (cells[n][2], cells[n][0], cells[n][1]))
    pair_lines = ["X_L,Y_L,Z_L,X_R,Y_R,Z_R,Distancia(mm)"]
    for nl in order:
        left_xyz = ",".join(_mm(v) for v in grid.cell_mm(cells[nl]))
        for nr in order:
            pair_lines.append(
                f"{left_xyz},{','.join(_mm(v) for v in grid.cell_mm(cells[nr]))},{int(np.floor(dist[nr, nl]))}"
            )  # down: a pair that collides stays colliding
    return write_files(
        folder, {"db_joint_cfg.csv": "\n".join(joint_lines) + "\n", "db_collision.csv": "\n".join(pair_lines) + "\n"}
    )


def _mm(value: float) -> str:
    return f"{value:.0f}" if float(value).is_integer() else f"{value:g}"
