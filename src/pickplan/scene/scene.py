"""The scene file (schema pickplan.scene/1): the cell, its database and today's parts.

A scene is YAML or JSON. Relative database paths are resolved against the
scene file's folder. Loading never touches the database files; that is the
database module's job.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import Discriminator, Field, Tag, model_validator

from pickplan.files import MAX_SCENE_BYTES, FromList, FromString, Name, Strict, load_model
from pickplan.scene.cell import SHIPPED_CELLS, Cell

SCENE_SCHEMA = "pickplan.scene/1"

Point2 = Annotated[tuple[float, float], FromList]
Point3 = Annotated[tuple[float, float, float], FromList]
FilePath = Annotated[Path, FromString]


class PublishedDatabase(Strict):
    """The published RobotStudio YuMi database, shipped with pickplan (see docs/database.md)."""

    kind: Literal["published"]


class SeedCsvDatabase(Strict):
    """Two CSV files in the published RobotStudio layout (see docs/database.md)."""

    kind: Literal["seed-csv"]
    joints: FilePath = Field(description="db_joint_cfg.csv: reachability and joint angles per waypoint")
    collision: FilePath = Field(description="db_collision.csv: minimum arm-arm distance per waypoint pair")


class ComputedDatabase(Strict):
    """Computed from robot models (pickplan db build): built once, then loaded from the cache."""

    kind: Literal["computed"]
    # A mapping is a cell, anything else a name or path: so an inline cell's errors name its own fields.
    cell: Annotated[
        Annotated[str, Tag("reference")] | Annotated[Cell, Tag("cell")],
        Discriminator(lambda v: "cell" if isinstance(v, (dict, Cell)) else "reference"),
    ] = Field("yumi", description=f"a shipped cell ({', '.join(SHIPPED_CELLS)}), a cell file, or the cell itself")


class FileDatabase(Strict):
    """A database file written by `pickplan db build` (.npz)."""

    kind: Literal["file"]
    path: FilePath


class Underway(Strict):
    """A pick or drop the arm is in the middle of at the start: it finishes it first."""

    action: Literal["pick", "drop"]
    phase: int = Field(ge=1, le=2, description="phases done: 1 at the table, 2 gripper closed (pick) or opened (drop)")
    piece: Name = Field(description="the part picked (it lies below the arm) or dropped (the arm holds it)")


class Arm(Strict):
    name: Name = Field(description="for the published and seed-csv databases: 'right' or 'left' (the CSV column block)")
    start_mm: Point3 = Field(description="start waypoint in the database frame, mm")
    holding: Name | None = Field(None, description="the part in the arm's hand at the start (its pick_mm is null)")
    underway: Underway | None = Field(None, description="a pick or drop under way at the start, finished first")
    park_mm: Point3 | None = Field(None, description="the waypoint where the arm ends the plan (default: anywhere)")
    stopped: bool = Field(
        False, description="out of service: it carries no part, and stays where it is unless park_mm sends it there"
    )

    @property
    def in_hand(self) -> str | None:
        """The part in the arm's hand at the start: the one it holds, or drops."""
        job = self.underway
        return self.holding or (job.piece if job is not None and job.action == "drop" else None)


class Part(Strict):
    name: Name
    pick_mm: Point2 | None = Field(
        description="where the part lies now (X, Y on the table), mm; null while an arm holds it (arms[].holding)"
    )
    place_mm: Point2 = Field(description="where it must go (X, Y on the table), mm")


class Scene(Strict):
    """Everything one solve needs. Field names are part of the file format."""

    schema_: Literal["pickplan.scene/1"] = Field(alias="schema")
    database: PublishedDatabase | SeedCsvDatabase | ComputedDatabase | FileDatabase = Field(discriminator="kind")
    min_distance_mm: float = Field(50.0, ge=0, description="waypoint pairs closer than this collide")
    mode: int = Field(ge=1, le=4, description="navigation mode 1..4")
    layers: int | None = Field(
        None, ge=1, description="travel layers used, from the bottom; default 1 for modes 1-2, all for 3-4"
    )
    swaps: Literal["forbid", "allow"] = "forbid"
    step_duration_s: float = Field(0.5, gt=0, le=3600)
    strict_table_reach: bool = Field(
        False, description="refuse (instead of warn) a pick/drop where the table point below is unreachable"
    )
    relays: Literal["needed", "any", "none"] = Field(
        "needed",
        description="handing parts over between arms through the table: needed (only parts no single arm can "
        "carry), any (every part, where that is faster), none",
    )
    relay_cells: list[Point2] | None = Field(
        None, description="the table points where a part may wait between two arms (default: every one two arms reach)"
    )
    no_relay_cells: list[Point2] = Field(default_factory=list, description="table points never used for relays")
    arms: list[Arm] = Field(min_length=2)
    parts: list[Part] = Field(alias="pieces", min_length=1, description="today's parts (the file's key is `pieces`)")

    @model_validator(mode="after")
    def _consistent(self) -> Scene:
        seen: set[str] = set()  # arms and parts share one namespace (they become PDDL objects)
        for what, items in (("arms", self.arms), ("pieces", self.parts)):
            for i, item in enumerate(items):
                if item.name in seen:
                    raise ValueError(f"{what}[{i}].name: the name '{item.name}' is already used")
                seen.add(item.name)
        self._start_state()
        if self.mode <= 2 and self.layers not in (None, 1):
            raise ValueError(f"layers: mode {self.mode} moves in the bottom layer only, so layers must be 1")
        return self

    def _start_state(self) -> None:
        """Who holds what at the start: every part lies somewhere or is in exactly one hand."""
        parts = {p.name: p for p in self.parts}
        held_by: dict[str, str] = {}
        for i, arm in enumerate(self.arms):
            job = arm.underway
            if job is not None and job.piece not in parts:
                raise ValueError(f"arms[{i}].underway.piece: no piece is named '{job.piece}'")
            if job is not None and job.action == "pick" and arm.holding is not None:
                raise ValueError(f"arms[{i}].underway: {arm.name} picks {job.piece} while holding {arm.holding}")
            if job is not None and job.action == "drop" and arm.holding not in (None, job.piece):
                raise ValueError(f"arms[{i}].underway: {arm.name} drops {job.piece} but holds {arm.holding}")
            held = arm.in_hand
            if arm.stopped and (held is not None or job is not None):
                has = held or job.piece
                raise ValueError(f"arms[{i}].stopped: {arm.name} has {has}; an arm out of service has no part")
            if held is None:
                continue
            if held not in parts:
                raise ValueError(f"arms[{i}].holding: no piece is named '{held}'")
            if held in held_by:
                raise ValueError(f"arms[{i}].holding: {held} is already in {held_by[held]}'s hand")
            if parts[held].pick_mm is not None:
                raise ValueError(f"arms[{i}].holding: {arm.name} holds {held}, whose pick_mm says it lies on the table")
            held_by[held] = arm.name
        for i, part in enumerate(self.parts):
            if part.pick_mm is None and part.name not in held_by:
                raise ValueError(f"pieces[{i}].pick_mm: null, but no arm holds {part.name} (arms[].holding)")

    @property
    def holders(self) -> dict[str, str]:
        """part -> the arm whose hand it is in at the start."""
        return {arm.in_hand: arm.name for arm in self.arms if arm.in_hand is not None}


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; database paths come back absolute."""
    path = Path(path)
    scene = load_model(path, Scene, "scene file", MAX_SCENE_BYTES)
    return scene.model_copy(update={"database": _resolved(scene.database, path.resolve().parent)})


def _resolved(db, base: Path):
    """The database spec with every relative path made absolute against the scene's folder."""
    if db.kind == "published":
        return db
    if db.kind == "seed-csv":
        return db.model_copy(update={"joints": base / db.joints, "collision": base / db.collision})
    if db.kind == "file":
        return db.model_copy(update={"path": base / db.path})
    if isinstance(db.cell, str):
        return db if db.cell in SHIPPED_CELLS else db.model_copy(update={"cell": str(base / db.cell)})
    robots = [
        r.model_copy(update={"urdf": _absolute(r.urdf, base), "srdf": r.srdf and _absolute(r.srdf, base)})
        for r in db.cell.robots
    ]
    return db.model_copy(update={"cell": db.cell.model_copy(update={"robots": robots})})


def _absolute(reference: str, base: Path) -> str:
    return reference if reference.startswith("package:") else str(base / reference)


def scene_yaml(scene: Scene) -> str:
    """The scene as a scene file says it (YAML; what load_scene reads back as the same scene)."""
    data = scene.model_dump(mode="json", by_alias=True, exclude_defaults=True)
    data = {"schema": SCENE_SCHEMA, **data}  # (the schema first, and always said)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def scene_json_schema() -> dict:
    return Scene.model_json_schema(by_alias=True)
