"""The cell file (schema pickplan.cell/1): robots, arms, grid and table of a computed database.

A cell says what `pickplan db build` needs to compute a database from robot
models: which URDF(s), where each robot stands, which chain is which arm and
where its tool point is, and the grid of waypoints. The defaults reproduce the
published YuMi grid (docs/database.md): X 200..600 and Y -450..450
every 100 mm, travel layers Z = 180, 310, 440, table plane Z = 110.

The collision threshold is not part of the cell: the database stores distances,
so one database serves every scene's `min_distance_mm`.

A cell is YAML or JSON, or the name of a shipped cell (SHIPPED_CELLS).
URDF paths are resolved against the cell file's folder; `package:NAME/FILE`
names a file shipped in pickplan/robots/.
"""

from __future__ import annotations

import json
from importlib.resources import files
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, Field, model_validator

from pickplan.errors import InputError
from pickplan.files import MAX_SCENE_BYTES, FromList, Name, Strict, load_model

SHIPPED_CELLS = ("yumi", "ur5e_pair", "yumi_fine", "yumi_pair", "ur5e_trio", "yumi_quad")
Vec3 = Annotated[tuple[float, float, float], FromList]
# A waypoint coordinate, mm: within 100 m of the cell's origin, which no robot arm's reach is near
# (and which keeps the reach test's distances finite).
Millimetres = Annotated[float, Field(ge=-100_000, le=100_000)]
# A joint's acceleration (deg/s^2) or jerk (deg/s^3) limit: positive and finite; no arm comes near 1e7.
Rate = Annotated[float, Field(gt=0, le=10_000_000)]
# The joint motion limits of an arm: what a robot program's timing keeps to, nothing a database depends on.
MOTION_LIMITS = ("acceleration_deg_s2", "jerk_deg_s3")


class Axis(Strict):
    """Evenly spaced waypoint coordinates: start, start + step, ... (count values), mm."""

    start: Millimetres
    step: float = Field(gt=0, le=100_000)
    count: int = Field(ge=1, le=200)

    def values(self) -> list[float]:
        return [self.start + n * self.step for n in range(self.count)]


class GridSpec(Strict):
    x_mm: Axis = Axis(start=200, step=100, count=5)
    y_mm: Axis = Axis(start=-450, step=100, count=10)
    layers_mm: list[Millimetres] = Field(
        [180, 310, 440], min_length=1, description="travel layer heights, bottom first"
    )
    table_z_mm: Millimetres = Field(110, description="tool point height when the gripper opens/closes over a part")

    @model_validator(mode="after")
    def _ascending(self) -> GridSpec:
        z = self.layers_mm
        if any(b <= a for a, b in zip(z, z[1:], strict=False)):
            raise ValueError("layers_mm: layer heights must be strictly ascending")
        if self.table_z_mm >= z[0]:
            raise ValueError("table_z_mm: the table plane must lie below the bottom travel layer")
        return self


# fixed: the tool keeps tool_rpy_deg at every waypoint. free: only its z axis does; the rotation about it
# is the IK's, carried on from the neighbouring waypoint (for parts that may turn about the vertical).
ToolYaw = Literal["fixed", "free"]


class ArmSpec(Strict):
    name: Name = Field(description="the arm's name in scenes and plans")
    tool_frame: str = Field(
        description="URDF link or frame at the tool point; the arm's chain runs from the root to it"
    )
    controller: Literal["abb", "ur", "none"] = Field("none", description="which robot language runs this arm")
    home_deg: list[float] | None = Field(
        None, description="natural posture (chain order, degrees): first IK seed and the posture IK leans toward"
    )
    acceleration_deg_s2: list[Rate] | None = Field(
        None,
        description="joint acceleration limits (chain order, deg/s^2), which URDF does not carry: the timing of "
        "robot programs keeps to them (pickplan export --timing limits)",
    )
    jerk_deg_s3: list[Rate] | None = Field(
        None, description="joint jerk limits (chain order, deg/s^3), where the controller has them"
    )
    tool_rpy_deg: Vec3 | None = Field(None, description="this arm's tool orientation (default: the cell's)")
    tool_yaw: ToolYaw | None = Field(None, description="this arm's tool_yaw (default: the cell's)")

    @model_validator(mode="after")
    def _jerk_with_acceleration(self) -> ArmSpec:
        if self.jerk_deg_s3 is not None and (
            self.acceleration_deg_s2 is None or len(self.jerk_deg_s3) != len(self.acceleration_deg_s2)
        ):
            raise ValueError("jerk_deg_s3: needs acceleration_deg_s2, one value per joint in both")
        return self


class RobotSpec(Strict):
    name: Name = Field(description="model name, e.g. abb_yumi; also the prefix of a repeated URDF's names")
    urdf: str = Field(description="URDF path (relative to the cell file) or package:NAME/FILE")
    srdf: str | None = Field(None, description="optional SRDF whose disable_collisions pairs are never checked")
    prefix: str = Field("", description="prepended to every link and joint name, so one URDF can appear twice")
    base_mm: Vec3 = (0.0, 0.0, 0.0)
    base_rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    arms: list[ArmSpec] = Field(min_length=1)


class Cell(Strict):
    schema_: Literal["pickplan.cell/1"] = Field(alias="schema")
    name: Name
    robots: list[RobotSpec] = Field(min_length=1)
    grid: GridSpec = GridSpec()
    table_top_mm: float = Field(0.0, description="table surface height; every link must stay above it")
    tool_rpy_deg: Vec3 = Field(
        (180.0, 0.0, 0.0), description="tool frame orientation at every waypoint (default: z pointing down)"
    )
    tool_yaw: ToolYaw = Field(
        "fixed",
        description="fixed: the tool as tool_rpy_deg says; free: its rotation about its own z axis (the vertical, "
        "tool down) left to the inverse kinematics, carried on between neighbouring waypoints",
    )
    joint_margin_deg: float = Field(2.0, ge=0, le=30, description="keep every joint this far inside its limits")
    apart_mm: float = Field(
        200.0,
        gt=0,
        le=100_000,
        description="two arms that can never come this close (by spheres around each arm's whole reach) are "
        "recorded apart: their distance reads as that bound everywhere, not computed waypoint by waypoint",
    )

    @model_validator(mode="after")
    def _unique_arms(self) -> Cell:
        names = [a.name for r in self.robots for a in r.arms]
        if len(names) < 2:
            raise ValueError("robots: a cell needs at least two arms")
        dup = next((n for n in names if names.count(n) > 1), None)
        if dup:
            raise ValueError(f"robots: the arm name '{dup}' is used twice")
        if self.grid.table_z_mm <= self.table_top_mm:
            raise ValueError("grid.table_z_mm: the tool point at the table plane must be above table_top_mm")
        return self

    @property
    def arms(self) -> list[ArmSpec]:
        return [a for r in self.robots for a in r.arms]

    def tool(self, arm: ArmSpec) -> tuple[Vec3, ToolYaw]:
        """The arm's tool orientation and tool_yaw: its own where it has them, else the cell's."""
        return arm.tool_rpy_deg or self.tool_rpy_deg, arm.tool_yaw or self.tool_yaw


class LoadedCell(BaseModel):
    """A cell and the folder its relative paths are resolved against."""

    cell: Cell
    base: Path
    origin: str  # "shipped:NAME" or the file path, for messages

    def resolve(self, reference: str) -> Path:
        if reference.startswith("package:"):
            return Path(str(files("pickplan.robots").joinpath(reference.removeprefix("package:"))))
        return self.base / reference


def load_cell(where: str | Path | Cell, base: Path | None = None) -> LoadedCell:
    """A cell from a shipped name (`yumi`), a YAML/JSON file, or a Cell (inline in a scene)."""
    if isinstance(where, Cell):
        return LoadedCell(cell=where, base=base or Path.cwd(), origin="database.cell")
    if isinstance(where, str) and where in SHIPPED_CELLS:
        path = Path(str(files("pickplan.robots").joinpath(f"{where}.cell.yaml")))
        return LoadedCell(cell=_load(path), base=path.parent, origin=f"shipped:{where}")
    path = Path(where) if base is None else base / where
    if not path.exists():
        shipped = ", ".join(SHIPPED_CELLS)
        raise InputError(f"{where}: no such cell file (and not a shipped cell: {shipped})")
    return LoadedCell(cell=_load(path), base=path.resolve().parent, origin=str(path))


def _load(path: Path) -> Cell:
    return load_model(path, Cell, "cell file", MAX_SCENE_BYTES)


def cell_json_schema() -> dict:
    return Cell.model_json_schema(by_alias=True)


def canonical_json(cell: Cell) -> str:
    """The cell as its database depends on it (the motion limits left out: they only time programs)."""
    motion = {"robots": {"__all__": {"arms": {"__all__": set(MOTION_LIMITS)}}}}
    return json.dumps(cell.model_dump(mode="json", by_alias=True, exclude=motion), sort_keys=True)
