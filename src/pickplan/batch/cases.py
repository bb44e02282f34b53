"""The cases of a batch: which scenes (or cells) it runs, with which planner and limits, and the
command line that runs each one.

A case is named by its input and what is asked of it (planner, engine, route, encoding): that
name stays the same from one run of the batch to the next, which is how a batch resumes. The
limits are not part of it (a case recorded under other limits is not run again); the input
file's sha256 is recorded beside the result, and a case whose file changed runs again.

Inputs: scene files (.yaml, .yml, .json); folders, searched (with the folders in them) for the
files that declare a scene's schema (`schema: pickplan.scene/1`; cell files, plans and results
are left out); and benchmark set folders, found so too, whose manifest.json lists the instances
(MANIFEST)."""

from __future__ import annotations

import hashlib
import json
import re
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from pickplan.errors import InputError
from pickplan.files import MAX_SCENE_BYTES, read_bytes

SCENE_SUFFIXES = (".yaml", ".yml", ".json")
# A file declares a scene in its first lines, in YAML or JSON: read that far, not the whole file.
DECLARES_SCENE = re.compile(rb"""(^|[{,])\s*"?schema"?\s*:\s*["']?pickplan\.scene/""", re.MULTILINE)
MANIFEST = "manifest.json"  # {"instances": [{"name": ..., "scene": "PATH relative to the folder"}, ...]}


@dataclass(frozen=True)
class Case:
    """One run: `pickplan solve SCENE` (kind "solve") or `pickplan db build CELL` (kind "build").
    path: the scene or cell file, absolute (or a shipped cell's name), as every worker reads it;
    source: the input as the batch was given it, for the table."""

    id: str
    kind: str
    source: str
    path: str
    sha256: str
    planner: str = ""
    engine: str = ""
    via: str = "auto"
    encoding: str = "auto"
    batch_size: int | None = None
    time_limit_s: float | None = None
    memory_limit_mb: int | None = None
    optimum: int | None = None  # the benchmark set's proven optimum, where its manifest gives one

    def command(self, out: Path) -> list[str]:
        """The command line that runs the case and writes its files in the folder `out`."""
        pickplan = [sys.executable, "-m", "pickplan.cli"]
        if self.kind == "build":
            return [*pickplan, "db", "build", self.path, "-o", str(out / "db.npz"), "--force", "--json"]
        options = ["--planner", self.planner, "--via", self.via, "--encoding", self.encoding]
        options += ["--engine", self.engine] if self.engine else []
        options += ["--batch-size", str(self.batch_size)] if self.batch_size else []
        options += ["--time-limit", f"{self.time_limit_s:g}"] if self.time_limit_s else []
        options += ["--memory-limit", str(self.memory_limit_mb)] if self.memory_limit_mb else []
        return [*pickplan, "solve", self.path, "-o", str(out), "--json", *options]


def find_cases(
    inputs: list[str | Path],
    *,
    planner: str = "optimal",
    engine: str | None = None,
    via: str = "auto",
    encoding: str = "auto",
    batch_size: int | None = None,
    time_limit_s: float | None = None,
    memory_limit_mb: int | None = None,
) -> list[Case]:
    """A case for every scene among the inputs (files, folders, benchmark set folders), in the
    order given, each once."""
    asked = dict(planner=planner, engine=engine or "", via=via, encoding=encoding, batch_size=batch_size)
    limits = dict(time_limit_s=time_limit_s, memory_limit_mb=memory_limit_mb)
    cases = {}
    for name, path, optimum in _scenes(inputs):
        digest = _digest(path)
        case = Case(_case_id(name, "solve", path, asked), "solve", name, str(path), digest, **asked, **limits)
        cases.setdefault(case.id, replace(case, optimum=optimum))
    return list(cases.values())


def build_cases(cells: list[str], *, time_limit_s: float | None = None) -> list[Case]:
    """A case for every cell: a shipped cell's name (yumi, ur5e_pair) or a cell file."""
    cases = {}
    for cell in cells:
        path = Path(cell)
        where = str(path.resolve()) if path.exists() else cell  # (else a shipped cell: its models ship with pickplan)
        digest = _digest(path) if path.is_file() else ""
        case = Case(_case_id(cell, "build", where, {}), "build", cell, where, digest, time_limit_s=time_limit_s)
        cases.setdefault(case.id, case)
    return list(cases.values())


def _scenes(inputs: list[str | Path]) -> list[tuple[str, Path, int | None]]:
    """(the name shown for it, the absolute path, the known optimum) of each scene among the inputs."""
    found = []
    for given in inputs:
        path = Path(given)
        if path.is_dir():
            listed = _folder(path)
            if not listed:
                raise InputError(f"{path}: no scene files in this folder (.yaml, .json with schema pickplan.scene/1)")
            found += listed
        elif path.exists() or path.suffix.lower() in SCENE_SUFFIXES:
            found.append((str(path), path, None))  # (a file that is missing or bad is a case that fails: recorded)
        else:
            raise InputError(f"{path}: no such scene file or folder")
    return [(name, p.resolve(), optimum) for name, p, optimum in found]


def _folder(folder: Path) -> list[tuple[str, Path, int | None]]:
    """The scenes in a folder and the folders in it, in name order: a benchmark set's instances
    where a folder holds a manifest.json (the set's own files, not searched further)."""
    if (folder / MANIFEST).is_file():
        return _manifest(folder)
    found = []
    for path in sorted(folder.iterdir()):
        if path.is_dir() and not path.is_symlink():  # (a link may lead back up the tree)
            found += _folder(path)
        elif _declares_scene(path):
            found.append((str(path), path, None))
    return found


def _declares_scene(path: Path) -> bool:
    if path.suffix.lower() not in SCENE_SUFFIXES or not path.is_file():
        return False
    try:
        with open(path, "rb") as f:
            return DECLARES_SCENE.search(f.read(4096)) is not None
    except OSError:
        return False


def _manifest(folder: Path) -> list[tuple[str, Path, int | None]]:
    """The instances a benchmark set's manifest.json lists: each a mapping with `scene`, the
    scene file's path relative to the folder, `name` (or `id`), shown in the table, and
    `optimum`, the proven optimal makespan, where known (an integer; otherwise left out)."""
    manifest = folder / MANIFEST
    try:
        data = json.loads(read_bytes(manifest, "manifest", MAX_SCENE_BYTES))
    except json.JSONDecodeError as exc:
        raise InputError(f"{manifest}:{exc.lineno}: malformed JSON: {exc.msg}") from None
    instances = data.get("instances") if isinstance(data, dict) else None
    if not isinstance(instances, list):
        raise InputError(f"{manifest}: instances: missing field (a list of {{name, scene}})")
    found = []
    for n, instance in enumerate(instances):
        scene = instance.get("scene") if isinstance(instance, dict) else None
        if not isinstance(scene, str):
            raise InputError(f"{manifest}: instances[{n}].scene: missing field (the scene file, relative to the set)")
        name, optimum = instance.get("name", instance.get("id", scene)), instance.get("optimum")
        found.append((f"{folder}/{name}", folder / scene, optimum if type(optimum) is int else None))
    return found


def _case_id(name: str, kind: str, path: str | Path, asked: dict) -> str:
    """A folder name for the case: readable (the input's name, the planner, the engine) and unique
    (a hash of the absolute input and what is asked of it)."""
    key = json.dumps([kind, str(path), asked], sort_keys=True)
    words = [Path(name).stem, *([asked["planner"], asked["engine"]] if asked else ["build"])]
    readable = re.sub(r"[^A-Za-z0-9_.-]+", "_", "-".join(w for w in words if w)).strip("_")[:80]
    return f"{readable}-{hashlib.sha256(key.encode()).hexdigest()[:10]}"


def _digest(path: Path) -> str:
    """The sha256 of the file ('' if it cannot be read: the case then fails and says why)."""
    try:
        return hashlib.sha256(read_bytes(path, "scene file", MAX_SCENE_BYTES)).hexdigest()
    except InputError:
        return ""
