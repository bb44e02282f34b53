"""A cell's computed database: the shipped or cached file while it is up to date with the cell, its
robot models and the builder; else built anew (pickplan.database.build) and cached."""

from __future__ import annotations

import hashlib
import os
from dataclasses import asdict, dataclass
from importlib.resources import files
from pathlib import Path

from pickplan.database.model import Database
from pickplan.database.npz import load_npz, npz_meta, save_npz
from pickplan.database.seed_csv import load_published, load_seed_csv
from pickplan.errors import InputError
from pickplan.files import MAX_SCENE_BYTES, read_bytes
from pickplan.scene.cell import SHIPPED_CELLS, LoadedCell, canonical_json, load_cell

BUILDER_VERSION = "3"  # part of every inputs hash: bump when the builder's results change


@dataclass
class Built:
    database: Database
    path: Path | None  # where it was loaded from or saved to
    rebuilt: bool  # False: an up-to-date file was loaded
    report: dict  # BuildReport as saved with the file


def inputs_hash(loaded: LoadedCell) -> str:
    """Everything the database depends on: the cell, the URDF/SRDF bytes, the builder version."""
    digest = hashlib.sha256(f"{BUILDER_VERSION}\n{canonical_json(loaded.cell)}".encode())
    for robot in loaded.cell.robots:
        for reference in (robot.urdf, robot.srdf):
            if reference:
                digest.update(read_bytes(loaded.resolve(reference), "robot model file", MAX_SCENE_BYTES))
    return digest.hexdigest()


def cache_dir() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pickplan"


def shipped_database(name: str) -> Path:
    return Path(str(files("pickplan.robots").joinpath(f"{name}.npz")))


def database_for(loaded: LoadedCell, out: Path | None = None, force: bool = False, progress: bool = False) -> Built:
    """The cell's database: an up-to-date file (out, else the shipped one, else the cache) or a fresh build,
    saved to out (else the cache)."""
    digest = inputs_hash(loaded)
    cached = cache_dir() / f"{loaded.cell.name}-{digest[:16]}.npz"
    if out is not None:
        if out.suffix != ".npz":
            raise InputError(f"{out}: a database file must end in .npz")
        if out.is_dir() or not os.access(_existing_parent(out), os.W_OK):
            raise InputError(f"{out}: cannot write the database file there")
    if out is not None:
        candidates = [out]
    else:
        shipped = [shipped_database(loaded.cell.name)] if loaded.cell.name in SHIPPED_CELLS else []
        candidates = [*shipped, cached]
    for path in candidates if not force else []:
        if path.is_file() and npz_meta(path).get("inputs_hash") == digest:
            return Built(load_npz(path), path, False, npz_meta(path).get("report", {}))
    from pickplan.database.build import build_database  # (Pinocchio and coal: only to build)

    db, report = build_database(loaded, progress)
    target = out or cached
    try:
        save_npz(db, target, digest, asdict(report))
    except InputError:
        if out is not None:
            raise InputError(f"{out}: cannot write the database file") from None
        target = None  # an unwritable cache only costs a rebuild next time
    return Built(db, target, True, asdict(report))


def open_database(reference: str) -> Database:
    """A database named on the command line: the word `published` (the published YuMi database shipped
    with pickplan), a .npz file, a folder in the published CSV layout (./published for a folder of that
    name), or a cell."""
    if reference == "published":
        return load_published()
    path = Path(reference)
    if path.suffix == ".npz":
        if not path.is_file():
            raise InputError(f"{path}: no such database file")
        return load_npz(path)
    if path.is_dir():
        return load_seed_csv(path / "db_joint_cfg.csv", path / "db_collision.csv")
    return database_for(load_cell(reference)).database


def _existing_parent(path: Path) -> Path:
    path = path.absolute().parent
    while not path.exists():
        path = path.parent
    return path
