"""What a robot program needs beyond the plan: the tool and the loads it carries, the checks of the
start and of the gripper, and the digital I/O that holds the controllers of a cell in step (UR arms, several YuMis)
(docs/export.md, "Program settings", gives every field, its default and why).

The tool point and the gripper's load come from the robot model where pickplan knows them
(ROBOT_TOOLS: the YuMi's SmartGripper from ABB's product data, the UR model's 150 mm parallel
gripper); everything else defaults to a value that is safe without a part in the gripper and is
meant to be set to the cell's. A settings file is YAML or JSON (schema pickplan.program/1);
every field is optional.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from pickplan.errors import InputError
from pickplan.files import MAX_SCENE_BYTES, FromList, Name, Strict, load_model

SETTINGS_SCHEMA = "pickplan.program/1"
Vec3 = Annotated[tuple[float, float, float], FromList]
Seconds = Annotated[float, Field(gt=0, le=3600)]
StandardIO = Annotated[int, Field(ge=0, le=7)]  # a UR controller's standard digital in/outputs 0..7
ToolIO = Annotated[int, Field(ge=0, le=1)]  # a UR tool flange's digital in/outputs 0..1
# a RAPID signal name as the controller's I/O configuration declares it (an identifier, at most 32 characters)
RapidSignal = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]{0,31}$")]
Rate = Annotated[float, Field(gt=0, le=10_000_000)]  # a joint's acceleration or jerk limit, deg/s^2 or deg/s^3


@dataclass(frozen=True)
class Tool:
    """The gripper on an arm's flange: tool point along the flange axis, its orientation, its load."""

    tcp_mm: float  # tool point, along flange z
    rotation: tuple[float, float, float, float]  # quaternion (w, x, y, z) of the tool frame on the flange
    mass_kg: float
    cog_mm: tuple[float, float, float]  # centre of gravity in the flange frame
    inertia_kgm2: tuple[float, float, float]  # about the principal axes at the cog
    source: str  # where the numbers come from, for the program header


ROBOT_TOOLS = {
    # Tool point: pickplan's YuMi model (fitted to the published RobotStudio configurations,
    # robots/yumi/README.md), frame turned 180 deg about the flange axis as in the URDF; load: ABB's
    # product data for the SmartGripper servo module with its default fingers.
    "abb_yumi": Tool(
        tcp_mm=121.0,
        rotation=(0.0, 0.0, 0.0, 1.0),
        mass_kg=0.230,
        cog_mm=(8.2, 11.7, 52.0),
        inertia_kgm2=(0.00021, 0.00024, 0.00009),
        source="tool point of pickplan's YuMi model; load of ABB's SmartGripper servo module with fingers",
    ),
    # Tool point: pickplan's UR5e model (robots/ur5e/README.md: a parallel gripper, 150 mm past the
    # flange); its load is not in the model: 1 kg half way down is a placeholder for the cell's gripper.
    "ur5e": Tool(
        tcp_mm=150.0,
        rotation=(1.0, 0.0, 0.0, 0.0),
        mass_kg=1.0,
        cog_mm=(0.0, 0.0, 75.0),
        inertia_kgm2=(0.0, 0.0, 0.0),
        source="tool point of pickplan's UR5e model; gripper load a placeholder (set tool_mass_kg, tool_cog_mm)",
    ),
}


class ProgramSettings(Strict):
    """Every field is optional; docs/export.md says what each one does and why its default is what it is."""

    schema_: Literal["pickplan.program/1"] = Field(SETTINGS_SCHEMA, alias="schema")
    # the tool and the loads
    tool_mass_kg: float | None = Field(None, ge=0, le=50, description="the gripper's mass (default: ROBOT_TOOLS)")
    tool_cog_mm: Vec3 | None = Field(None, description="the gripper's centre of gravity, flange frame, mm")
    part_mass_kg: float = Field(0.1, ge=0, le=50, description="a part's mass, carried from its pick to its drop")
    part_cog_mm: Vec3 = Field((0.0, 0.0, 0.0), description="a part's centre of gravity from the tool point, mm")
    # the timing (--timing limits)
    joint_acceleration_deg_s2: dict[Name, list[Rate]] | None = Field(
        None,
        description="per arm, its joints' acceleration limits (plan.json joint order, deg/s^2) "
        "(default: the robot cell's)",
    )
    joint_jerk_deg_s3: dict[Name, list[Rate]] | None = Field(
        None, description="per arm, its joints' jerk limits (deg/s^3) (default: the robot cell's, else none)"
    )
    # the start
    start_tolerance_deg: float = Field(
        1.0, gt=0, le=10, description="the program refuses to start an arm farther than this from its start pose"
    )
    # the gripper: every format
    gripper_timeout_s: Seconds = Field(
        2.0, description="a gripper that has not closed or opened by then stops the cell"
    )
    # the gripper: ABB SmartGripper (rapid)
    hold_force_n: float = Field(10.0, gt=0, le=20, description="SmartGripper holding force (it allows 0..20 N)")
    part_min_mm: float = Field(
        1.0, ge=0, le=25, description="finger gap at or below which a close found no part (SmartGripper, mm)"
    )
    open_min_mm: float = Field(15.0, ge=0, le=25, description="finger gap from which the gripper counts as open, mm")
    calibrate: bool = Field(
        False, description="calibrate an uncalibrated SmartGripper at the start (the fingers close: only when empty)"
    )
    # the gripper: UR tool I/O (urscript)
    gripper_output: ToolIO = Field(0, description="tool digital output that closes the gripper when high")
    gripped_input: ToolIO | None = Field(0, description="tool digital input high while the gripper holds a part")
    opened_input: ToolIO | None = Field(1, description="tool digital input high while the gripper is open")
    gripper_wait_s: Seconds = Field(0.5, description="without those inputs: how long a close or open is given")
    # holding the UR controllers in step (urscript)
    sync: Literal["start", "step"] = Field(
        "step", description="start: one gate before step 1; step: a handshake before every step as well"
    )
    ready_output: StandardIO = Field(0, description="standard digital output: high while the arm waits at its start")
    step_output: StandardIO = Field(1, description="standard digital output: toggled at every handshake")
    partner_inputs: dict[Name, tuple[StandardIO, StandardIO]] | None = Field(
        None,
        description="per other arm, the standard digital inputs its ready and step outputs are wired to "
        "(default: the other arms in plan order on inputs 0 and 1, 2 and 3, ...)",
    )
    # holding the YuMi controllers of a cell of several YuMis in step (rapid)
    rapid_ready_output: RapidSignal = Field(
        "pp_do_ready", description="digital output of each YuMi controller: high while its arms wait at their start"
    )
    rapid_step_output: RapidSignal = Field(
        "pp_do_step", description="digital output of each YuMi controller: toggled at every handshake"
    )
    rapid_partner_inputs: dict[Name, tuple[RapidSignal, RapidSignal]] | None = Field(
        None,
        description="per YuMi controller (w for arms w_right, w_left), the digital inputs its ready and step "
        "outputs are wired to on every other controller (default: pp_di_ready_W, pp_di_step_W)",
    )
    gate_timeout_s: Seconds = Field(60.0, description="how long an arm waits at its start for the others")
    handshake_timeout_s: Seconds = Field(
        5.0, description="how long an arm waits at a step handshake (beyond which the other arm counts as stopped)"
    )


def load_settings(settings: ProgramSettings | str | Path | None) -> ProgramSettings:
    """The settings given, read from a file, or the defaults."""
    if settings is None:
        return ProgramSettings()
    if isinstance(settings, ProgramSettings):
        return settings
    return load_model(Path(settings), ProgramSettings, "program settings file", MAX_SCENE_BYTES)


def tool_for(robot: str, settings: ProgramSettings) -> Tool:
    """The robot's tool with the settings' load in place of the default's."""
    if robot not in ROBOT_TOOLS:
        raise InputError(f"robot '{robot}': no tool data known (known: {', '.join(ROBOT_TOOLS)})")
    tool = ROBOT_TOOLS[robot]
    if settings.tool_mass_kg is not None:
        tool = replace(tool, mass_kg=settings.tool_mass_kg)
    if settings.tool_cog_mm is not None:
        tool = replace(tool, cog_mm=settings.tool_cog_mm)
    return tool
