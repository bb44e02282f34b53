"""The database a scene names, whatever its kind."""

from __future__ import annotations

from pathlib import Path

from pickplan.database.computed import database_for
from pickplan.database.model import Database
from pickplan.database.npz import load_npz
from pickplan.database.seed_csv import load_published, load_seed_csv
from pickplan.errors import InputError
from pickplan.scene.cell import load_cell


def load_database(spec) -> Database:
    """Load the database a scene names (scene.database)."""
    if spec.kind == "published":
        return load_published()
    if spec.kind == "seed-csv":
        return load_seed_csv(Path(spec.joints), Path(spec.collision))
    if spec.kind == "file":
        return load_npz(Path(spec.path))
    if spec.kind == "computed":
        return database_for(load_cell(spec.cell)).database
    raise InputError(f"database.kind: unsupported kind '{spec.kind}'")
