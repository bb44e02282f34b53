"""A benchmark set as a folder that Downward Lab, a planner's own scripts and pickplan run as it is.

The folder is one domain of Downward Lab's benchmark layout (docs/researchers.md):

- per instance NAME (random sets mM-pPP-sSS: mode M, PP parts, draw SS; the published set mM-pPP):
  NAME.pddl, the problem as `pickplan pddl` renders it, and NAME.scene.yaml, its scene, whose
  database is the set's (`pickplan solve NAME.scene.yaml`, `pickplan import PLAN --scene ...`);
- domain.pddl where every instance has the same domain (joint, substep: the mode lives in the
  problem), else NAME-domain.pddl beside each problem (published: a domain per mode); Lab looks
  for exactly these names, and counts as problems the .pddl files without "domain" in their name;
- database.npz, where the cell is a cell file or a database file (the scenes name it);
- manifest.json: the parameters, every instance (its files, lower bound, proven optimum) and the
  sha256 of every other file.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from pickplan.api import prepare, solve
from pickplan.database.model import Database
from pickplan.errors import InputError
from pickplan.files import MAX_DATABASE_BYTES, parse_mapping, read_bytes, read_text, write_files
from pickplan.planners.outcome import Outcome
from pickplan.scene.cell import SHIPPED_CELLS
from pickplan.scene.scene import ComputedDatabase, FileDatabase, PublishedDatabase, Scene, scene_yaml
from pickplan.sets.instances import (
    MIN_DISTANCE_MM,
    MODES,
    PUBLISHED_PARTS_MM,
    PUBLISHED_SIZES,
    published_scene,
    random_scene,
)
from pickplan.version import __version__

SET_SCHEMA = "pickplan.benchmark-set/1"
MANIFEST = "manifest.json"
DATABASE_FILE = "database.npz"
OPTIMUM_TIME_LIMIT_S = 60.0  # the optimal planner's default seconds per instance
PUBLISHED = "published"  # the set of the published instance, and the cell of the published database


@dataclass(frozen=True)
class SetParameters:
    """What a set is made of; two sets of the same parameters are the same files (but the
    manifest's times). kind: "random" (seeds instances per size of the cell) or "published"
    (the published instance's first N parts, on the published database)."""

    kind: str
    cell: str
    modes: tuple[int, ...]
    parts: tuple[int, ...]
    seeds: int | None
    seed: int | None  # the draws' first key: instance n of PP parts is numpy.random.default_rng([seed, PP, n])
    encoding: str
    min_distance_mm: float
    optimum_time_limit_s: float | None  # the optimal planner's limit per instance; None: no optimum sought
    pickplan: str = __version__

    def json(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


def random_set(
    cell: str,
    modes=MODES,
    parts=PUBLISHED_SIZES,
    seeds: int = 1,
    seed: int = 1,
    encoding: str = "auto",
    optimum_time_limit_s: float | None = None,
) -> SetParameters:
    """Random instances of a cell: `seeds` per part count, each in every mode (as benchmarks/core.py
    --seed SEED --instances SEEDS draws them). cell: published (the published database), a shipped
    cell (yumi, yumi_fine, ur5e_pair), a cell file or a database file (.npz)."""
    if seeds < 1:
        raise InputError(f"--seeds: at least 1 instance per size, not {seeds}")
    return _checked(
        SetParameters(
            "random", cell, *_sizes(modes, parts), seeds, seed, encoding, MIN_DISTANCE_MM, optimum_time_limit_s
        )
    )


def published_set(
    modes=MODES, parts=PUBLISHED_SIZES, encoding: str = "auto", optimum_time_limit_s: float | None = None
) -> SetParameters:
    """The published instance's sizes (by default the 24 of the published results: modes 1-4 x
    2, 4, 6, 8, 9, 10 parts)."""
    if any(p > len(PUBLISHED_PARTS_MM) for p in parts):
        raise InputError(f"--parts: the published instance has 1 to {len(PUBLISHED_PARTS_MM)} parts, not {max(parts)}")
    return _checked(
        SetParameters(
            PUBLISHED, PUBLISHED, *_sizes(modes, parts), None, None, encoding, MIN_DISTANCE_MM, optimum_time_limit_s
        )
    )


def set_parameters(
    cell: str | None = None,
    published: bool = False,
    modes=MODES,
    parts=PUBLISHED_SIZES,
    seeds: int | None = None,
    seed: int | None = None,
    encoding: str = "auto",
    optimum: bool = False,
    time_limit: float | None = None,
) -> SetParameters:
    """A set's parameters from the options of `pickplan benchmark generate` (one-line errors naming the option)."""
    if published and (cell is not None or seeds is not None or seed is not None):
        raise InputError("--published: the published instance on the published database; no --cell, --seeds or --seed")
    if not published and cell is None:
        raise InputError("--cell: the cell whose random instances to draw (or --published)")
    if time_limit is not None and not optimum:
        raise InputError("--time-limit: only with --optimum (the optimal planner's seconds per instance)")
    limit = (OPTIMUM_TIME_LIMIT_S if time_limit is None else time_limit) if optimum else None
    if published:
        return published_set(modes, parts, encoding, limit)
    return random_set(cell, modes, parts, 1 if seeds is None else seeds, 1 if seed is None else seed, encoding, limit)


def _sizes(modes, parts) -> tuple[tuple[int, ...], tuple[int, ...]]:
    modes, parts = tuple(dict.fromkeys(modes)), tuple(dict.fromkeys(parts))
    if not modes or any(m not in MODES for m in modes):
        raise InputError(f"--modes: navigation modes 1-4, not {' '.join(map(str, modes)) or 'none'}")
    if not parts or any(p < 1 for p in parts):
        raise InputError(f"--parts: part counts of 1 or more, not {' '.join(map(str, parts)) or 'none'}")
    return modes, parts


def _checked(params: SetParameters) -> SetParameters:
    if params.optimum_time_limit_s is not None and not 0 < params.optimum_time_limit_s < float("inf"):
        raise InputError(f"--time-limit: must be greater than 0 and finite, got {params.optimum_time_limit_s}")
    return params


@dataclass
class Instance:
    """One instance of a set: its name, its scene, and what the manifest says of it."""

    name: str
    scene: Scene
    record: dict


def cell_database(cell: str) -> tuple[Database, object, dict[str, bytes]]:
    """The database of --cell, the scenes' database field for it, and the file the set carries
    for it (none for the published database and the shipped cells, which ship with pickplan)."""
    from pickplan.database.load import load_database
    from pickplan.database.npz import load_npz

    if cell == PUBLISHED:
        spec = PublishedDatabase(kind="published")
        return load_database(spec), spec, {}
    if cell in SHIPPED_CELLS:
        spec = ComputedDatabase(kind="computed", cell=cell)
        return load_database(spec), spec, {}
    path = Path(cell)
    if not path.is_file():
        raise InputError(
            f"--cell: '{cell}' is neither published, a shipped cell ({', '.join(SHIPPED_CELLS)}) nor a cell or "
            "database file"
        )
    if path.suffix != ".npz":
        from pickplan.database.computed import database_for
        from pickplan.scene.cell import load_cell

        path = database_for(load_cell(cell)).path
    data = read_bytes(path, "database file", MAX_DATABASE_BYTES)
    return load_npz(path), FileDatabase(kind="file", path=Path(DATABASE_FILE)), {DATABASE_FILE: data}


def instances(params: SetParameters, db: Database, spec) -> list[Instance]:
    """The set's scenes in the order of their names (mode, parts, draw); one draw serves every mode."""
    found = []
    for parts in params.parts:
        if params.kind == PUBLISHED:
            draws = [(None, published_scene(parts, 1))]
        else:
            draws = [
                (n, random_scene(db, parts, np.random.default_rng([params.seed, parts, n]), spec))
                for n in range(params.seeds)
            ]
        for n, scene in draws:
            for mode in params.modes:
                name = f"m{mode}-p{parts:02d}" + ("" if n is None else f"-s{n:02d}")
                record = {"name": name, "mode": mode, "parts": parts, "arms": len(scene.arms)}
                record |= {} if n is None else {"draw": n, "rng": [params.seed, parts, n]}
                found.append(Instance(name, scene.model_copy(update={"mode": mode}), record))
    return sorted(found, key=lambda inst: inst.name)


def build_set(
    params: SetParameters, on_instance: Callable[[dict], None] | None = None
) -> tuple[dict[str, str | bytes], dict]:
    """Every file of the set (its name in the folder -> content), the manifest included, and the manifest."""
    db, spec, files = cell_database(params.cell)
    found = instances(params, db, spec)
    domains, problems = {}, {}
    for inst in found:
        prepared = prepare(inst.scene, db, params.encoding)
        domains[inst.name], problems[inst.name] = prepared.pddl.domain, prepared.pddl.problem
        inst.record |= {"encoding": prepared.pddl.encoding, "lower_bound": prepared.lower_bound}
        if params.optimum_time_limit_s is not None:
            inst.record |= _optimum(prepared, params.optimum_time_limit_s)
        if on_instance is not None:
            on_instance(inst.record)
    shared = len(set(domains.values())) == 1
    for inst in found:
        domain = "domain.pddl" if shared else f"{inst.name}-domain.pddl"
        files[domain] = domains[inst.name]
        files[f"{inst.name}.pddl"] = problems[inst.name]
        files[f"{inst.name}.scene.yaml"] = scene_yaml(inst.scene)
        inst.record = {
            **inst.record,
            "domain": domain,
            "problem": f"{inst.name}.pddl",
            "scene": f"{inst.name}.scene.yaml",
        }
    manifest = {
        "schema": SET_SCHEMA,
        "parameters": params.json(),
        "instances": [inst.record for inst in found],
        "sha256": {name: sha256(content) for name, content in sorted(files.items())},
    }
    return files | {MANIFEST: json.dumps(manifest, indent=2) + "\n"}, manifest


def _optimum(prepared, time_limit_s: float) -> dict:
    """The optimal planner's result: the optimum where proven, else null and why."""
    started = time.perf_counter()
    solution = solve(prepared, planner="optimal", time_limit=time_limit_s)
    proven = solution.outcome == Outcome.SOLVED_OPTIMALLY
    return {
        "optimum": solution.plan.makespan if proven else None,
        "optimum_outcome": solution.outcome.value,
        "optimum_engine": solution.search.engine,
        "optimum_s": round(time.perf_counter() - started, 3),
    }


def sha256(content: str | bytes) -> str:
    return hashlib.sha256(content.encode() if isinstance(content, str) else content).hexdigest()


@dataclass(frozen=True)
class Written:
    """What write_set did: the files written (none where the folder held the set already)."""

    files: list[Path]
    manifest: dict
    up_to_date: bool


def write_set(out: str | Path, params: SetParameters, on_instance: Callable[[dict], None] | None = None) -> Written:
    """Generate the set and write it to `out` all or nothing. A folder that exists and is not
    empty must hold an earlier set of the same parameters: where its files are unchanged (their
    sha256 as its manifest lists them) nothing is written, else it is written again in full."""
    out = Path(out)
    earlier = _earlier_manifest(out, params)
    if earlier is not None and _unchanged(out, earlier):
        return Written([], earlier, True)
    files, manifest = build_set(params, on_instance)
    return Written(write_files(out, files), manifest, False)


def _earlier_manifest(out: Path, params: SetParameters) -> dict | None:
    """The manifest of the set in `out` (None: no folder, or an empty one); InputError where `out`
    holds anything else, or a set of other parameters."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: not a folder; cannot write a benchmark set there")
    if not out.exists() or not any(out.iterdir()):
        return None
    refusal = f"{out}: not empty and no benchmark set of these parameters"
    if not (out / MANIFEST).is_file():
        raise InputError(f"{refusal} (no {MANIFEST}); choose another folder")
    try:
        manifest = parse_mapping(out / MANIFEST, read_text(out / MANIFEST, "manifest", 1 << 26))
    except InputError as exc:
        raise InputError(f"{refusal} ({exc})") from None
    theirs = manifest.get("parameters") if manifest.get("schema") == SET_SCHEMA else None
    if theirs != params.json():
        differ = [k for k, v in params.json().items() if theirs.get(k) != v] if isinstance(theirs, dict) else ["schema"]
        raise InputError(f"{refusal} ({MANIFEST} differs in {', '.join(differ)}); choose another folder")
    return manifest


def _unchanged(out: Path, manifest: dict) -> bool:
    """Whether every file the manifest lists is in `out` with its sha256."""
    listed = manifest.get("sha256")
    if not isinstance(listed, dict):
        return False
    for name, digest in listed.items():
        path = out / str(name)
        if path.is_symlink() or not path.is_file() or sha256(path.read_bytes()) != digest:
            return False
    return True
