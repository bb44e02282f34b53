"""pickplan's own database file: one .npz (schema pickplan.db/1), written atomically.

A pair of arms recorded apart (Database.apart) has no distance array in the file, only its bound in
the metadata block ("apart": [a, b, mm]); it reads back as Database.apart_table.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from pickplan.database.model import ArmData, Database, Grid
from pickplan.errors import InputError
from pickplan.files import MAX_DATABASE_BYTES, open_input, write_files

DB_SCHEMA = "pickplan.db/1"
_ARM_ARRAYS = ("reach", "q", "table_reach", "table_q", "lower", "upper", "velocity")


def save_npz(db: Database, path: Path, inputs_hash: str, report: dict | None = None) -> None:
    """Write the database to one .npz file, never half-written (files.write_files)."""
    meta = {
        "schema": DB_SCHEMA,
        "inputs_hash": inputs_hash,
        "source": db.source,
        "table_z_mm": db.grid.table_z_mm,
        "arms": [
            {"name": a.name, "joint_names": list(a.joint_names), "robot": a.robot, "controller": a.controller}
            for a in db.arms.values()
        ],
        "pairs": [list(pair) for pair in db.distances if pair not in db.apart],
        "apart": [[*pair, bound] for pair, bound in db.apart.items()],
        "report": report or {},
    }
    arrays = {
        "meta": np.array(json.dumps(meta)),
        "xs_mm": db.grid.xs_mm,
        "ys_mm": db.grid.ys_mm,
        "zs_mm": db.grid.zs_mm,
    }
    for n, arm in enumerate(db.arms.values()):
        arrays.update({f"arm{n}_{key}": getattr(arm, key) for key in _ARM_ARRAYS})
    for n, pair in enumerate(meta["pairs"]):
        arrays[f"distance{n}"] = db.distances[tuple(pair)].astype(np.float32)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    write_files(path.parent, {path.name: buffer.getvalue()})


def npz_meta(path: Path) -> dict:
    """The metadata block of a database file (cheap: arrays are not read)."""
    try:
        with _open(path) as f:
            meta = json.loads(str(f["meta"]))
    except (OSError, ValueError, KeyError, EOFError, MemoryError, zipfile.BadZipFile) as exc:
        raise InputError(f"{path}: not a pickplan database file ({type(exc).__name__})") from None
    schema = meta.get("schema") if isinstance(meta, dict) else None
    if schema != DB_SCHEMA:
        raise InputError(f"{path}: schema {schema!r}, expected {DB_SCHEMA}")
    return meta


def load_npz(path: Path) -> Database:
    meta = npz_meta(path)
    try:
        with _open(path) as f:
            grid = Grid(f["xs_mm"], f["ys_mm"], f["zs_mm"], float(meta["table_z_mm"]))
            arms = {}
            for n, info in enumerate(meta["arms"]):
                arrays = {key: f[f"arm{n}_{key}"] for key in _ARM_ARRAYS}
                arms[info["name"]] = ArmData(
                    name=info["name"],
                    joint_names=tuple(info["joint_names"]),
                    robot=info["robot"],
                    controller=info["controller"],
                    **arrays,
                )
            distances = {tuple(pair): f[f"distance{n}"].astype(float) for n, pair in enumerate(meta["pairs"])}
            apart = {(a, b): float(bound) for a, b, bound in meta.get("apart", [])}
        source = meta["source"]
    # (a file is only as good as its weakest field: every way its contents can be wrong is one error)
    except (
        KeyError,
        ValueError,
        TypeError,
        AttributeError,
        IndexError,
        OSError,
        EOFError,
        MemoryError,
        zipfile.BadZipFile,
    ) as exc:
        raise InputError(f"{path}: damaged database file ({type(exc).__name__}: {exc})") from None
    if any(len(pair) != 2 or not set(pair) <= arms.keys() for pair in [*distances, *apart]):
        raise InputError(f"{path}: damaged database file (a distance table names no pair of its arms)")
    if not all(np.isfinite(axis).all() for axis in (grid.xs_mm, grid.ys_mm, grid.zs_mm)):
        raise InputError(f"{path}: damaged database file (a grid coordinate is not a finite number)")
    if not all(np.isfinite(bound) and bound > 0 for bound in apart.values()):
        raise InputError(f"{path}: damaged database file (a pair recorded apart has no positive distance)")
    distances |= {pair: Database.apart_table(bound, grid.n_cells) for pair, bound in apart.items()}
    return Database(grid=grid, arms=arms, distances=distances, source=source, apart=apart)


@contextmanager
def _open(path: Path) -> Iterator[np.lib.npyio.NpzFile]:
    with open_input(path, "database file", MAX_DATABASE_BYTES) as handle:
        archive = np.load(handle, allow_pickle=False)
        if not isinstance(archive, np.lib.npyio.NpzFile):  # a single array (.npy)
            raise ValueError("not an .npz archive")
        with archive:
            yield archive
