"""Shared fixtures: the published database (shipped with pickplan, src/pickplan/database/published/)
and small synthetic databases written in the published CSV layout."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pickplan.database.seed_csv import published_dir

REPO = Path(__file__).resolve().parents[1]


def seed_db_dir() -> Path:
    """The folder of the published database: the one shipped with pickplan, or $PICKPLAN_SEED_DB if set."""
    return published_dir()


@pytest.fixture(scope="package")  # (every test module's fixtures may use it; a path, the same all run long)
def seed_db() -> Path:
    return seed_db_dir()


def seed_csv_database(db_dir: Path) -> dict:
    """A scene's database field for the published CSV layout's two files in db_dir."""
    return {
        "kind": "seed-csv",
        "joints": str(db_dir / "db_joint_cfg.csv"),
        "collision": str(db_dir / "db_collision.csv"),
    }


def translator_sas(prepared, folder: Path) -> str:
    """The SAS task Fast Downward's own translator makes of the rendered domain and problem."""
    (folder / "d.pddl").write_text(prepared.pddl.domain)
    (folder / "p.pddl").write_text(prepared.pddl.problem)
    subprocess.run(
        [sys.executable, "-m", "fast_downward.translate", "d.pddl", "p.pddl", "--sas-file", "fd.sas"],
        cwd=folder,
        check=True,
        capture_output=True,
        timeout=600,
    )
    return (folder / "fd.sas").read_text()


def write_scene(path: Path, db_dir: Path, **fields) -> Path:
    scene = {
        "schema": "pickplan.scene/1",
        "database": seed_csv_database(db_dir),
        "min_distance_mm": 50,
        "mode": 2,
        "arms": [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [600, -150, 180]}],
        "pieces": [{"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]}],
    }
    scene.update(fields)
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return path


class SyntheticDb:
    """A small grid in the published CSV layout: 100 mm spacing, table at Z=110,
    travel layers from Z=180, 130 mm apart. reach[arm] is bool [nx, ny, nz] and
    also sets the table point below; dist is [right cell, left cell] in mm over
    the flat (i, j, k) numbering."""

    def __init__(self, nx: int, ny: int, nz: int, reach: dict[str, np.ndarray], dist: np.ndarray):
        self.nx, self.ny, self.nz = nx, ny, nz
        self.reach, self.dist = reach, dist

    @staticmethod
    def xy(i, j) -> list[int]:
        return [200 + 100 * i, -100 + 100 * j]

    @staticmethod
    def xyz(i, j, k) -> list[int]:
        return [200 + 100 * i, -100 + 100 * j, 180 + 130 * k]

    def write(self, folder: Path) -> Path:
        folder.mkdir(parents=True, exist_ok=True)
        zs = [110] + [180 + 130 * k for k in range(self.nz)]
        lines = [f"Gird Size,{self.ny},{self.nx},{self.nz}", "header", "X,Y,Z,..."]
        for kz, z in enumerate(zs):
            for i in range(self.nx):
                for j in range(self.ny):
                    row = []
                    for arm in ("right", "left"):
                        ok = self.reach[arm][i, j, max(kz - 1, 0)]
                        # deterministic fake angles (degrees) that differ per waypoint
                        q = [round(10 * i + j + kz + n, 3) if ok else 0 for n in range(7)]
                        row += [200 + 100 * i, -100 + 100 * j, z, int(ok), *q]
                    lines.append(",".join(str(v) for v in row))
        (folder / "db_joint_cfg.csv").write_text("\n".join(lines) + "\n")
        cells = [(i, j, k) for i in range(self.nx) for j in range(self.ny) for k in range(self.nz)]
        clines = ["X_L,Y_L,Z_L,X_R,Y_R,Z_R,Distancia(mm)"]
        for fl, (il, jl, kl) in enumerate(cells):
            for fr, (ir, jr, kr) in enumerate(cells):
                d = int(self.dist[fr, fl])
                clines.append(
                    f"{200 + 100 * il},{-100 + 100 * jl},{180 + 130 * kl},"
                    f"{200 + 100 * ir},{-100 + 100 * jr},{180 + 130 * kr},{d}"
                )
        (folder / "db_collision.csv").write_text("\n".join(clines) + "\n")
        return folder


def random_db(rng: np.random.Generator, nx=2, ny=4, nz=1, p_reach=0.85, p_free=0.75) -> SyntheticDb:
    n = nx * ny * nz
    reach = {arm: rng.random((nx, ny, nz)) < p_reach for arm in ("right", "left")}
    dist = np.where(rng.random((n, n)) < p_free, 60 + rng.integers(0, 40, (n, n)), rng.integers(0, 50, (n, n)))
    np.fill_diagonal(dist, 0)
    return SyntheticDb(nx, ny, nz, reach, dist)


def open_db(nx=2, ny=4, nz=1) -> SyntheticDb:
    """Every waypoint reachable, every pair of distinct waypoints free."""
    n = nx * ny * nz
    dist = np.full((n, n), 100)
    np.fill_diagonal(dist, 0)
    return SyntheticDb(nx, ny, nz, {a: np.ones((nx, ny, nz), bool) for a in ("right", "left")}, dist)


def open_scene(folder: Path, pieces, arms=((0, 0), (1, 3)), mode=2, name="scene.yaml", **fields) -> Path:
    """A scene on a 2 x 4 open_db() written to folder/db: pieces as (pick (i, j), place (i, j))
    cells, arms (right, left) as bottom-layer start cells."""
    db = open_db(nx=2, ny=4)
    db_dir = db.write(folder / "db")
    return write_scene(
        folder / name,
        db_dir,
        mode=mode,
        arms=[{"name": n, "start_mm": db.xyz(*cell, 0)} for n, cell in zip(("right", "left"), arms, strict=False)],
        pieces=[
            {"name": chr(ord("a") + n), "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)}
            for n, (pick, place) in enumerate(pieces)
        ],
        **fields,
    )


def trade_places_scene(folder: Path) -> Path:
    """Unsolvable: two parts must trade places in a 1 x 4 corridor and only the right arm
    reaches them (the left arm can stand only at the far end)."""
    db = open_db(nx=1, ny=4)
    db.reach["left"][:] = False
    db.reach["left"][0, 3, 0] = True
    db_dir = db.write(folder / "db")
    return write_scene(
        folder / "scene.yaml",
        db_dir,
        mode=1,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(0, 3, 0)}],
        pieces=[
            {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(0, 2)},
            {"name": "b", "pick_mm": db.xy(0, 2), "place_mm": db.xy(0, 1)},
        ],
    )


def one_line_exit_2(capsys, argv, *fragments):
    """The CLI on argv exits 2 with a one-line error holding every fragment."""
    from pickplan.cli import main

    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err
