"""Robot programs and trajectories from a plan: pickplan export PLAN --format F -o DIR.

Formats (which controller each needs, from plan.json arms[].controller):
- rapid (abb, the dual-arm YuMi): T_ROB_R.mod and T_ROB_L.mod, one module per arm task:
  start checks, a jointtarget per frame, synchronised moves (SyncMoveOn, \\ID = step; MoveL
  for the descents and rises of picks and drops), the checked SmartGripper, the return to
  the start, error handling (templates/export/rapid.mod.j2); a cell of several YuMis gets one
  folder per YuMi controller (W/T_ROB_R.mod, ...), held in step by a start gate and step
  handshakes over digital I/O between the controllers;
- urscript (ur): ARM.script per arm: start checks, a start gate and step handshakes over
  digital I/O, movej / movel in radians with t= and r= from the step timing, the checked
  gripper, the return to the start (templates/export/urscript.script.j2);
- robotstudio (abb, the YuMi): robotstudio.txt, the published system's plan text;
- csv, json (any controller): trajectory_ARM.csv per arm, trajectory.json;
- joint-trajectory (any controller): joint_trajectory_ARM.yaml and .json per arm, the shape
  of ROS trajectory_msgs/JointTrajectory.

What a program needs beyond the plan (tool, loads, gripper checks, I/O) comes from
ProgramSettings (programs/settings.py); the return to the start and the clearance the
arms keep out of step from programs/cycle.py.

Before anything is rendered the plan is checked: fully against its scene and database
when one is given (pickplan.plan.validate.check), otherwise on what plan.json alone shows
(frames, arms, joint counts); the joint limits always (pickplan.plan.motion). Every file is
rendered in memory first and written all-or-nothing (pickplan.files.write_files).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pickplan.database.model import Database
from pickplan.errors import InputError, ValidationError
from pickplan.plan.model import ArmFrame, Plan
from pickplan.plan.motion import ArmMotion, Motion, build_motion
from pickplan.programs.cycle import Drift, drift_clearance, repeats, return_steps, start_move_s
from pickplan.programs.limits import arm_dynamics
from pickplan.programs.settings import ProgramSettings, Tool, load_settings, tool_for
from pickplan.scene.scene import Scene
from pickplan.templating import environment
from pickplan.version import __version__

TRAJECTORY_SCHEMA = "pickplan.trajectory/1"
YUMI_TASKS = {"right": "T_ROB_R", "left": "T_ROB_L"}  # arm -> RAPID task, right first (the published order)
YUMI_SIDES = {"r": "T_ROB_R", "l": "T_ROB_L"}  # a YuMi joint's side (yumi_joint_N_r) -> the task of its arm
# A YuMi joint as a cell names it: the robot's prefix (w_ for the YuMi of arms w_right, w_left), axis, side.
YUMI_JOINT = re.compile(r"(.*)yumi_joint_([1-7])_([lr])")
RAPID_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,15}")  # a controller's name in folder and signal names
# RAPID's predefined zonedata (TCP zone radius in mm); a blend gets the largest one that fits.
RAPID_ZONES = (1, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200)
UR_JOINTS = 6


@dataclass(frozen=True)
class Job:
    """Everything a format renders from: the timed motion, the program settings, and with a scene the
    clearance the arms keep when their steps drift apart (None without one)."""

    motion: Motion
    settings: ProgramSettings
    drift: list[Drift] | None = None
    min_distance_mm: float | None = None


@dataclass(frozen=True)
class Format:
    controller: str | None  # the controller every arm must have; None: any
    render: Callable[[Job], dict[str, str]]
    robot: str | None = None  # the robot model every arm must be, where the program is robot-specific
    arms: tuple[str, ...] | None = None  # the exact arm names, where the program has one task per named arm
    fits: Callable[[Plan], str | None] | None = None  # why the plan's arms do not fit the program, or None
    # arm -> its controller, where one controller moves several arms in step (for the drift clearance)
    controllers: Callable[[Motion], dict[str, str]] | None = None
    # a robot program: it moves onto the start first, acts a gripper before the step's move and returns to
    # the start, and its cycle counts all three; a trajectory is the plan's steps alone
    program: bool = False


@dataclass(frozen=True)
class Exported:
    files: list[Path]
    motion: Motion = field(repr=False)  # (arrays: too long to print)


def export(
    plan: Plan | str | Path,
    format: str,
    out_dir: str | Path,
    *,
    timing: str = "scene",
    gripper_s: float | None = None,
    scene: Scene | str | Path | None = None,
    settings: ProgramSettings | str | Path | None = None,
) -> Exported:
    """Check the plan, render `format` and write its files to out_dir (all or none). `settings`: the
    program settings, or a settings file (YAML/JSON), or None for the defaults (docs/export.md)."""
    from pickplan.files import write_files

    files, motion = render_export(plan, format, timing=timing, gripper_s=gripper_s, scene=scene, settings=settings)
    return Exported(files=write_files(out_dir, files), motion=motion)


def render_export(
    plan: Plan | str | Path,
    format: str,
    *,
    timing: str = "scene",
    gripper_s: float | None = None,
    scene: Scene | str | Path | None = None,
    settings: ProgramSettings | str | Path | None = None,
) -> tuple[dict[str, str], Motion]:
    """File name -> text for `format`, and the timed motion they were rendered from; nothing is written."""
    from pickplan.plan.validate import load_plan

    where = str(plan) if isinstance(plan, (str, Path)) else "plan"
    if not isinstance(plan, Plan):
        plan = load_plan(plan)
    if format not in EXPORTERS:
        raise InputError(f"format: unknown format '{format}' (known: {', '.join(EXPORTERS)})")
    spec = EXPORTERS[format]
    _check_exporter(plan, format, spec, where)
    program = load_settings(settings)
    if scene is not None:
        scene, db = _check_against_scene(plan, scene, where)
    else:
        _check_structure(plan, where)
    dynamics = arm_dynamics(plan, program, scene) if timing == "limits" else None
    motion = build_motion(plan, timing, gripper_s, where, dynamics, gripper_first=spec.program)
    if spec.program:
        back = return_steps(motion)
        motion = replace(motion, start_s=start_move_s(motion, program), return_s=sum(r.duration_s for r in back))
    _check_partners(program, motion)
    job = Job(motion=motion, settings=program)
    if scene is not None:
        together = spec.controllers(motion) if spec.controllers is not None else None
        job = Job(motion, program, drift_clearance(motion, db, together), scene.min_distance_mm)
    return spec.render(job), motion


def formats_for(plan: Plan) -> list[str]:
    """The formats this plan's robots have an exporter for."""
    return [name for name, spec in EXPORTERS.items() if _exporter_gap(plan, spec) is None]


# --- checks --------------------------------------------------------------------


def _exporter_gap(plan: Plan, spec: Format) -> str | None:
    """Why `spec` cannot export this plan, or None."""
    for i, arm in enumerate(plan.arms):
        if spec.controller is not None and arm.controller != spec.controller:
            return f"arms[{i}] ('{arm.name}', robot {arm.robot}) runs on controller '{arm.controller}'"
        if spec.robot is not None and arm.robot != spec.robot:
            return f"arms[{i}] ('{arm.name}') is robot '{arm.robot}', this program is for '{spec.robot}'"
        if spec.controller == "ur" and len(arm.joint_names) != UR_JOINTS:
            return f"arms[{i}] ('{arm.name}') has {len(arm.joint_names)} joints, a UR arm has {UR_JOINTS}"
    if spec.arms is not None and sorted(a.name for a in plan.arms) != sorted(spec.arms):
        return f"arms are {[a.name for a in plan.arms]}, this program needs exactly {list(spec.arms)}"
    return spec.fits(plan) if spec.fits is not None else None


def _check_exporter(plan: Plan, format: str, spec: Format, where: str) -> None:
    gap = _exporter_gap(plan, spec)
    if gap is not None:
        need = f"controller '{spec.controller}'" + (f", robot '{spec.robot}'" if spec.robot else "")
        others = ", ".join(formats_for(plan)) or "none"
        raise InputError(
            f"{where}: no {format} exporter for this plan: {gap}; {format} needs {need} "
            f"(formats for this plan: {others})"
        )


def _check_against_scene(plan: Plan, scene: Scene | str | Path, where: str) -> tuple[Scene, Database]:
    from pickplan.database.load import load_database
    from pickplan.plan.validate import check
    from pickplan.scene.scene import load_scene

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    db = load_database(scene.database)
    try:
        check(plan, scene, db)
    except ValidationError as exc:
        raise InputError(f"{where}: invalid plan: {exc}") from None
    return scene, db


def _check_partners(settings: ProgramSettings, motion: Motion) -> None:
    """partner_inputs, where given, names every arm of the plan, and no controller reads two lines on one input."""
    given = settings.partner_inputs
    if given is None:
        return
    if sorted(given) != sorted(motion.arms):
        raise InputError(
            f"program settings: partner_inputs: names {sorted(given)}, "
            f"it needs every arm of the plan: {sorted(motion.arms)}"
        )
    for arm in motion.arms:
        inputs = [n for other, pair in given.items() if other != arm for n in pair]
        if len(set(inputs)) != len(inputs):
            raise InputError(f"program settings: partner_inputs: {arm}'s controller would read two lines on one input")


def _check_structure(plan: Plan, where: str) -> None:
    """What plan.json shows without its scene: one frame per step plus the start, every arm in every frame."""
    names = sorted(a.name for a in plan.arms)
    if len(set(names)) != len(names):
        raise InputError(f"{where}: arms: two arms share a name")
    if len(plan.frames) != plan.makespan + 1:
        raise InputError(f"{where}: frames: {len(plan.frames)} frames for makespan {plan.makespan} (need makespan + 1)")
    for t, frame in enumerate(plan.frames):
        if frame.t != t:
            raise InputError(f"{where}: frames[{t}].t: frame {t} is labelled t={frame.t}")
        if sorted(frame.arms) != names:
            raise InputError(f"{where}: frames[{t}].arms: arms {sorted(frame.arms)} differ from {names}")
        for name, f in frame.arms.items():
            if (t == 0) != (f.action == "start"):
                raise InputError(
                    f"{where}: frames[{t}].arms.{name}.action: '{f.action}' "
                    + ("(frame 0 must be the start)" if t == 0 else "(only frame 0 is the start)")
                )


# --- shared wording and numbers ------------------------------------------------

PHASE_TEXT = {
    ("pick", 1): "descend to the table",
    ("pick", 2): "close the gripper",
    ("pick", 3): "rise with the part",
    ("drop", 1): "descend to the table",
    ("drop", 2): "open the gripper",
    ("drop", 3): "rise",
}


def describe(f: ArmFrame) -> str:
    """One step of one arm, for the comment above its instructions."""
    where = "[{:g}, {:g}, {:g}] mm".format(*f.tcp_mm)
    if f.action in ("pick", "drop"):
        return f"{f.action} {f.part}, phase {f.phase}/3: {PHASE_TEXT[(f.action, f.phase)]} at {where}"
    carrying = f", carrying {f.holding}" if f.holding else ""
    return f"{'move to' if f.action == 'move' else 'stay at'} {where}{carrying}"


def _deg(rad: float) -> str:
    """Degrees as the published plan text writes them (Python's float text of a 4-decimal value)."""
    return repr(round(math.degrees(rad), 4) + 0.0)  # + 0.0: never "-0.0"


def _seconds(s: float) -> str:
    return f"{s:.3f}"


def _step_times(motion: Motion) -> list[tuple[int, str, str, float]]:
    """Per step t: (t, start, end, duration) with the times as text."""
    times = motion.times_s
    return [
        (t, _seconds(times[t - 1]), _seconds(times[t]), float(motion.durations_s[t - 1]))
        for t in range(1, motion.plan.makespan + 1)
    ]


def _header(motion: Motion) -> dict:
    plan = motion.plan
    return {
        "version": __version__,
        "makespan": plan.makespan,
        "step_duration_s": plan.step_duration_s,
        "nominal_s": f"{motion.nominal_s:g}",
        "cycle_s": _seconds(motion.cycle_time_s),
        "cycle_parts": _cycle_parts(motion),
        "start_s": _seconds(motion.start_s),
        "limits": _limits_line(motion),
        "timing": motion.timing,
        "optimal": plan.optimal,
        "parts": [_part_line(p) for p in plan.parts],
        "relays": [
            f"{r.part}: {r.giver} leaves it at [{r.cell_mm[0]:g}, {r.cell_mm[1]:g}] mm after step {r.left_at}, "
            f"{r.taker} picks it up from step {r.taken_at}"
            for r in plan.relays
        ],
    }


def _cycle_parts(motion: Motion) -> str:
    """What the program's cycle time is made of."""
    gripping = int(np.count_nonzero(motion.gripper_s))
    gripper = (
        f" + the gripper's {_seconds(float(np.max(motion.gripper_s)))} s in {gripping} of them" if gripping else ""
    )
    back = f" + the return to the start {_seconds(motion.return_s)} s" if motion.return_s else ""
    return (
        f"the move onto the start {_seconds(motion.start_s)} s + {motion.plan.makespan} steps "
        f"{_seconds(float(np.sum(motion.durations_s)))} s{gripper}{back}"
    )


def _limits_line(motion: Motion) -> str:
    """Which limits the step durations keep to, and where they come from ('' with timing scene)."""
    if motion.dynamics is None:
        return ""
    sources = sorted({d.source for d in motion.dynamics.values()})
    return "joint velocity (robot model) and acceleration limits (" + "; ".join(sources) + "), rest to rest per step"


def _part_line(p) -> str:
    """A part's line in a program's header: from where it lies (or whose hand) to its place."""
    start = f"in {p.held_by}'s hand" if p.pick_mm is None else "from [{:g}, {:g}]".format(*p.pick_mm[:2])
    return f"{p.name}: {start} to [{p.place_mm[0]:g}, {p.place_mm[1]:g}] mm"


# --- ABB RAPID (YuMi) ------------------------------------------------------------


def _abb_axis_order(arm: ArmMotion) -> list[int]:
    """Chain positions of ABB axes 1..7 (a YuMi joint [PREFIX]yumi_joint_N_* is ABB axis N)."""
    axis = {}
    for position, name in enumerate(arm.joint_names):
        m = YUMI_JOINT.fullmatch(name)
        if m is None:
            raise InputError(
                f"arm {arm.name}: joint '{name}' is not a YuMi joint (yumi_joint_N_r/l); cannot map it to an ABB axis"
            )
        axis[int(m.group(2))] = position
    if sorted(axis) != list(range(1, 8)):
        raise InputError(f"arm {arm.name}: joints {list(arm.joint_names)} are not the YuMi's axes 1..7")
    return [axis[n] for n in range(1, 8)]


def _abb_degrees(arm: ArmMotion, t: int) -> list[str]:
    """Frame t's joint values in degrees, ABB axes 1..7 (axis 7 last: eax_a in a jointtarget)."""
    return [_deg(arm.q[t, position]) for position in _abb_axis_order(arm)]


def _rapid_zone(radius_mm: float) -> str:
    fitting = [z for z in RAPID_ZONES if z <= radius_mm]
    return f"z{fitting[-1]}" if fitting else "fine"


@dataclass(frozen=True)
class YuMi:
    """One YuMi of the plan, on its own controller: its two arms by RAPID task, T_ROB_R first."""

    name: str  # its joints' prefix without the '_' (w for w_yumi_joint_1_r); '' where unprefixed
    tasks: dict[str, str]  # task -> arm


def _yumis(arms: list[tuple[str, tuple[str, ...]]]) -> list[YuMi] | str:
    """The plan's YuMis in plan order, from (arm, joint names), or why the arms do not form YuMis. A cell
    prefixes every joint of a robot with that robot's prefix (w_yumi_joint_1_r), and a YuMi's right arm's
    joints end in _r, its left arm's in _l: so the arms whose joints share a prefix are one YuMi, one
    controller, and the side gives each arm its task."""
    found: dict[str, dict[str, str]] = {}
    for name, joints in arms:
        keys = {(m.group(1), m.group(3)) if (m := YUMI_JOINT.fullmatch(j)) else None for j in joints}
        if None in keys or len(keys) != 1:
            return f"arm {name}'s joints {list(joints)} are not one YuMi arm's (PREFIXyumi_joint_N_r, or _l)"
        prefix, side = keys.pop()
        robot = found.setdefault(prefix, {})
        if YUMI_SIDES[side] in robot:
            return f"arms {robot[YUMI_SIDES[side]]} and {name} are both the {side} arm of YuMi '{prefix}'"
        robot[YUMI_SIDES[side]] = name
    yumis = [
        YuMi(prefix.rstrip("_"), {t: robot[t] for t in YUMI_SIDES.values() if t in robot})
        for prefix, robot in found.items()
    ]
    for y in yumis:
        if len(y.tasks) != 2:
            return f"YuMi '{y.name}' has one arm in this plan ({', '.join(y.tasks.values())}); its program needs both"
        if len(yumis) > 1 and not RAPID_NAME.fullmatch(y.name):
            return f"YuMi '{y.name}' (arms {', '.join(y.tasks.values())}): a controller's name must be a RAPID name"
    if len({y.name for y in yumis}) != len(yumis):
        return f"two YuMis share the name {sorted(y.name for y in yumis)}"
    return yumis


def _yumi_fit(plan: Plan) -> str | None:
    found = _yumis([(a.name, tuple(a.joint_names)) for a in plan.arms])
    return found if isinstance(found, str) else None


def _motion_yumis(motion: Motion) -> list[YuMi]:
    found = _yumis([(a.name, tuple(a.joint_names)) for a in motion.arms.values()])
    assert not isinstance(found, str), found  # render_export checked the plan's arms (_yumi_fit)
    return found


def _yumi_controllers(motion: Motion) -> dict[str, str]:
    return {arm: y.name for y in _motion_yumis(motion) for arm in y.tasks.values()}


def _rapid(job: Job) -> dict[str, str]:
    """One folder per YuMi controller (its name), or with one YuMi its two modules alone."""
    yumis = _motion_yumis(job.motion)
    if len(yumis) == 1:
        return _rapid_yumi(job, yumis[0], None)
    links = _rapid_links(job, yumis)
    return {f"{y.name}/{name}": text for y in yumis for name, text in _rapid_yumi(job, y, links[y.name]).items()}


def _rapid_links(job: Job, yumis: list[YuMi]) -> dict[str, dict]:
    """Per YuMi controller, what its T_ROB_R module says and does to hold it in step with the others."""
    settings = job.settings
    names = [y.name for y in yumis]
    given = settings.rapid_partner_inputs
    if given is not None and sorted(given) != sorted(names):
        raise InputError(
            f"program settings: rapid_partner_inputs: names {sorted(given)}, "
            f"it needs every YuMi controller: {sorted(names)}"
        )
    inputs = given or {n: (f"pp_di_ready_{n}", f"pp_di_step_{n}") for n in names}
    outputs = (settings.rapid_ready_output, settings.rapid_step_output)
    signals = [s for pair in inputs.values() for s in pair]
    if len(set(signals)) != len(signals) or set(signals) & set(outputs) or len(set(outputs)) != 2:
        raise InputError(
            "program settings: rapid_partner_inputs, rapid_ready_output, rapid_step_output: a controller would "
            "read two lines on one signal (every name must differ)"
        )
    arms = {y.name: ", ".join(y.tasks.values()) for y in yumis}
    links = {}
    for y in yumis:
        others = [n for n in names if n != y.name]
        links[y.name] = {
            "controller": y.name,
            "cell": "; ".join(f"{n} ({arms[n]})" for n in names),
            "ready_output": outputs[0],
            "step_output": outputs[1],
            "partners_ready": " AND ".join(f"{inputs[n][0]} = 1" for n in others),
            "partners_step": " AND ".join(f"{inputs[n][1]} = level" for n in others),
            "reads": [f"{inputs[n][0]}, {inputs[n][1]}: {n}'s {outputs[0]}, {outputs[1]}" for n in others],
            "feeds": [f"{n}'s {inputs[y.name][0]}, {inputs[y.name][1]}" for n in others],
        }
    return links


def _rapid_yumi(job: Job, yumi: YuMi, link: dict | None) -> dict[str, str]:
    """The two modules of one YuMi; `link`: how its controller keeps in step with the others (None: alone)."""
    motion, settings = job.motion, job.settings
    env = environment()
    arms = [motion.arms[name] for name in yumi.tasks.values()]
    stepwise = link is not None and settings.sync == "step"
    # Moves with the same \\ID run together; both tasks get the same zone so the pair ends alike
    # (fine as soon as either arm must stop there, and everywhere a handshake follows: it waits in position).
    blend = [0.0 if stepwise else min(arm.blend_mm[t] for arm in arms) for t in range(motion.plan.makespan + 1)]
    back = return_steps(motion)
    files = {}
    for task, arm in zip(yumi.tasks, arms, strict=True):
        drives = link is not None and task == "T_ROB_R"  # one task per controller drives its I/O lines
        targets = []
        for t, frame in enumerate(arm.frames):
            degrees = _abb_degrees(arm, t)
            targets.append(
                {
                    "name": f"jt_{t}",
                    "robax": ", ".join(degrees[:6]),
                    "eax_a": degrees[6],
                    "comment": "start pose" if t == 0 else f"after step {t}: {describe(frame)}",
                }
            )
        steps = []
        for t, start, end, duration in _step_times(motion):
            gripper = {"close": "pp_close", "open": "pp_open"}.get(arm.gripper_action(t))
            steps.append(
                {
                    "t": t,
                    "start": start,
                    "end": end,
                    "duration": _seconds(duration),
                    "what": describe(arm.frames[t]),
                    "gripper": gripper,
                    "linear": _linear(arm, t),
                    "zone": _rapid_zone(blend[t]),
                    "handshake": _rapid_level(t) if drives and stepwise and t > 1 else None,
                }
            )
        tool = tool_for(arm.robot, settings)
        returns = [
            {
                "id": motion.plan.makespan + i,
                "step": r.step,
                "target": r.targets[arm.name],
                "duration": _seconds(r.duration_s),
                "after": f"step {motion.plan.makespan}" if i == 1 else f"its return step {i - 1}",
                "handshake": _rapid_level(motion.plan.makespan + i) if drives and stepwise else None,
            }
            for i, r in enumerate(back, start=1)
        ]
        link_words: dict = {"link": None, "drives": False}
        if link is not None:
            link_words = {
                "link": link,
                "drives": drives,
                "sync": settings.sync,
                "gate_timeout": _num(settings.gate_timeout_s),
                "handshake_timeout": _num(settings.handshake_timeout_s),
                **_clearance_words(job),
            }
        files[f"{task}.mod"] = env.get_template("export/rapid.mod.j2").render(
            **_header(motion),
            **_program_words(job, arm, tool),
            **link_words,
            task=task,
            other=[t for t in yumi.tasks if t != task][0],
            task_list=", ".join(f'["{t}"]' for t in yumi.tasks),
            targets=targets,
            linear=[f"jt_{s['t']}" for s in steps if s["linear"]],
            steps=steps,
            returns=returns,
            tooldata=_rapid_tooldata(tool),
            loaddata=_rapid_list([settings.part_mass_kg, list(settings.part_cog_mm), [1, 0, 0, 0], 0, 0, 0]),
            hold_force=_num(settings.hold_force_n),
            part_min=_num(settings.part_min_mm),
            open_min=_num(settings.open_min_mm),
            calibrate="TRUE" if settings.calibrate else "FALSE",
        )
    return files


def _rapid_level(exchange: int) -> str:
    """_level as a RAPID dionum."""
    return "1" if exchange % 2 else "0"


def _linear(arm: ArmMotion, t: int) -> bool:
    """Step t is a pick's or drop's descent or rise: straight down or up, a linear move."""
    f = arm.frames[t]
    return f.action in ("pick", "drop") and f.phase in (1, 3)


def _num(x: float) -> str:
    """A number as RAPID and URScript both read it: decimal, no exponent, no trailing zeros."""
    text = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def _rapid_list(value) -> str:
    """A RAPID aggregate ([a, [b, c], ...]) from nested lists of numbers."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_rapid_list(v) for v in value) + "]"
    return _num(float(value))


def _rapid_tooldata(tool: Tool) -> str:
    frame = [[0, 0, tool.tcp_mm], list(tool.rotation)]
    load = [tool.mass_kg, list(tool.cog_mm), [1, 0, 0, 0], *tool.inertia_kgm2]
    return "[TRUE, " + _rapid_list([frame, load])[1:]


def _program_words(job: Job, arm: ArmMotion, tool: Tool) -> dict:
    """What both robot languages' programs say and check at their start and end."""
    settings = job.settings
    return {
        "arm": arm.name,
        "start_tolerance": _num(settings.start_tolerance_deg),
        "start_gripper": arm.frames[0].gripper,
        "gripper_s": _num(settings.gripper_timeout_s),
        "once_reason": _once_reason(job.motion),
        "tool_source": tool.source,
    }


def _once_reason(motion: Motion) -> str:
    """Why a plan runs once (its start is a moment), or '' for a plan that repeats."""
    if repeats(motion):
        return ""
    name, f = next(
        (n, f) for n, f in motion.plan.frames[0].arms.items() if f.action != "start" or f.gripper == "closed"
    )
    if f.action == "start":
        return f"the {name} arm holds {f.holding} at its start"
    return f"the {name} arm's {f.action} of {f.part} is under way at its start"


# --- URScript --------------------------------------------------------------------


def _urscript(job: Job) -> dict[str, str]:
    motion, settings = job.motion, job.settings
    env = environment()
    stepwise = settings.sync == "step"
    back = return_steps(motion)
    files = {}
    for arm in motion.arms.values():
        steps = []
        for t, start, end, duration in _step_times(motion):
            steps.append(
                {
                    "t": t,
                    "start": start,
                    "end": end,
                    "duration": _seconds(duration),
                    "what": describe(arm.frames[t]),
                    "handshake": _level(t) if stepwise and t > 1 else None,
                    "gripper": arm.gripper_action(t),
                    "q": _ur_list(arm.q[t]) if arm.moves(t) else None,
                    "linear": _linear(arm, t),
                    "blend_m": f"{0 if stepwise else arm.blend_mm[t] / 1000:.4f}",
                }
            )
        returns, here = [], arm.q[-1]
        for i, r in enumerate(back, start=1):
            there = arm.q[r.targets[arm.name]]
            moves = bool(np.any(there != here))
            returns.append(
                {
                    "step": r.step,
                    "handshake": _level(motion.plan.makespan + i) if stepwise else None,
                    "after": f"step {motion.plan.makespan}" if i == 1 else f"its return step {i - 1}",
                    "q": _ur_list(there) if moves else None,
                    "duration": _seconds(r.duration_s),
                }
            )
            here = there
        tool = tool_for(arm.robot, settings)
        lines = _partner_lines(settings, motion, arm.name)
        ready, step = zip(*lines)
        others = [a for a in motion.arms if a != arm.name]
        # with one other arm the docs' pair wiring says it all; with more, each script lists its inputs
        inputs = [
            f"standard digital inputs {r}, {st}: {other}'s outputs {settings.ready_output}, {settings.step_output}"
            for other, (r, st) in zip(others, lines, strict=True)
        ]
        files[f"{arm.name}.script"] = env.get_template("export/urscript.script.j2").render(
            **_header(motion),
            **_program_words(job, arm, tool),
            **_clearance_words(job),
            robot=arm.robot,
            joint_names=", ".join(arm.joint_names),
            n_joints=len(arm.joint_names),
            start_q=_ur_list(arm.q[0]),
            steps=steps,
            returns=returns,
            sync=settings.sync,
            gate_timeout=_num(settings.gate_timeout_s),
            handshake_timeout=_num(settings.handshake_timeout_s),
            gripper_timeout=_num(settings.gripper_timeout_s),
            gripper_wait=_num(settings.gripper_wait_s),
            ready_output=settings.ready_output,
            step_output=settings.step_output,
            inputs=inputs if len(others) > 1 else [],
            partners_ready=" and ".join(f"get_standard_digital_in({n})" for n in ready),
            partners_step_high=" and ".join(f"get_standard_digital_in({n})" for n in step),
            partners_step_low=" and ".join(f"not get_standard_digital_in({n})" for n in step),
            gripper_output=settings.gripper_output,
            close_feedback=settings.gripped_input is not None,
            open_feedback=settings.opened_input is not None,
            gripper_closed=_tool_input(settings.gripped_input, f"get_tool_digital_out({settings.gripper_output})"),
            gripper_opened=_tool_input(settings.opened_input, f"not get_tool_digital_out({settings.gripper_output})"),
            tcp_m=f"{tool.tcp_mm / 1000:.4f}",
            payload_empty=_ur_payload(tool, 0.0, settings.part_cog_mm),
            payload_part=_ur_payload(tool, settings.part_mass_kg, settings.part_cog_mm),
        )
    return files


def _level(exchange: int) -> str:
    """The step line's level at the handshake of this number (the start gate's is 1: high)."""
    return "True" if exchange % 2 else "False"


def _partner_lines(settings: ProgramSettings, motion: Motion, arm: str) -> list[tuple[int, int]]:
    """The (ready, step) standard digital inputs on this arm's controller, one pair per other arm."""
    others = [a for a in motion.arms if a != arm]
    if settings.partner_inputs is not None:
        return [settings.partner_inputs[a] for a in others]
    if 2 * len(others) > 8:
        raise InputError(f"program settings: {len(others)} other arms need more than the 8 standard digital inputs")
    return [(2 * i, 2 * i + 1) for i in range(len(others))]


def _tool_input(index: int | None, without: str) -> str:
    """A tool digital input's reading, or (no such input wired) what the output commands."""
    return without if index is None else f"get_tool_digital_in({index})"


def _ur_payload(tool: Tool, part_kg: float, part_cog_mm) -> str:
    """set_target_payload's mass (kg) and centre of gravity (m, flange frame): the gripper and the part."""
    part_cog = np.array(part_cog_mm) + [0.0, 0.0, tool.tcp_mm]
    mass = tool.mass_kg + part_kg
    cog = (np.array(tool.cog_mm) * tool.mass_kg + part_cog * part_kg) / mass if mass > 0 else np.zeros(3)
    return f"{mass:.3f}, [{cog[0] / 1000:.4f}, {cog[1] / 1000:.4f}, {cog[2] / 1000:.4f}]"


def _clearance_words(job: Job) -> dict:
    if job.drift is None:
        return {"clearance": [], "clearance_min": ""}
    lines = []
    for d in job.drift:
        label = "in step" if d.steps == 0 else f"up to {d.steps} step{'s' if d.steps > 1 else ''} apart"
        if d.distance_mm <= 0:
            value = "0 mm: both at one waypoint"
        else:
            below = " (below min_distance)" if d.distance_mm < job.min_distance_mm else ""
            value = f"{d.distance_mm:.1f} mm{below}"
        lines.append(f"{label}: {value}, {d.at}")
    return {"clearance": lines, "clearance_min": _num(job.min_distance_mm)}


def _ur_list(q) -> str:
    return "[" + ", ".join(f"{v:.6f}" for v in q) + "]"


# --- the published RobotStudio plan text -----------------------------------------


def _robotstudio(job: Job) -> dict[str, str]:
    """Per frame one line per arm, right first: 7 angles (degrees, ABB axes 1..7) and the gripper
    flag (0 open, 1 closed), comma-separated, no spaces, no header, LF line ends: as the published
    system's generateTxtPlan writes it for its RAPID reader."""
    motion = job.motion
    arms = [motion.arms[name] for name in YUMI_TASKS]
    lines = []
    for t in range(motion.plan.makespan + 1):
        for arm in arms:
            flag = "1" if arm.frames[t].gripper == "closed" else "0"
            lines.append(",".join([*_abb_degrees(arm, t), flag]) + "\n")
    return {"robotstudio.txt": "".join(lines)}


# --- CSV and JSON trajectories ---------------------------------------------------


def _trajectory_points(motion: Motion, arm: ArmMotion) -> list[dict]:
    times = motion.times_s
    return [
        {
            "step": t,
            "time_s": round(float(times[t]), 6),
            "action": f.action,
            "phase": f.phase,
            "gripper": f.gripper,
            "piece": f.part,
            "q": [float(v) for v in arm.q[t]],
        }
        for t, f in enumerate(arm.frames)
    ]


def _csv(job: Job) -> dict[str, str]:
    motion = job.motion
    files = {}
    for arm in motion.arms.values():
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["step", "time_s", "action", "phase", "gripper", "piece", *arm.joint_names])
        for p in _trajectory_points(motion, arm):
            writer.writerow(
                [
                    p["step"],
                    repr(p["time_s"]),
                    p["action"],
                    p["phase"],
                    p["gripper"],
                    p["piece"] or "",
                    *(repr(v) for v in p["q"]),
                ]
            )
        files[f"trajectory_{arm.name}.csv"] = buffer.getvalue()
    return files


def _json(job: Job) -> dict[str, str]:
    motion = job.motion
    plan = motion.plan
    data = {
        "schema": TRAJECTORY_SCHEMA,
        "timing": motion.timing,
        "makespan": plan.makespan,
        "step_duration_s": plan.step_duration_s,
        "nominal_s": motion.nominal_s,
        "cycle_time_s": round(motion.cycle_time_s, 6),
        "step_durations_s": [float(d) for d in motion.durations_s],
        "arms": [
            {
                "name": arm.name,
                "robot": arm.robot,
                "controller": arm.controller,
                "joint_names": list(arm.joint_names),
                "points": _trajectory_points(motion, arm),
            }
            for arm in motion.arms.values()
        ],
    }
    return {"trajectory.json": json.dumps(data, indent=1) + "\n"}


# --- ROS JointTrajectory ---------------------------------------------------------


def joint_velocities(motion: Motion, arm: ArmMotion) -> np.ndarray:
    """[frames, joints] rad/s at each frame: 0 where the arm stops (no blend: the start, the end,
    around a stay or a gripper step), else per joint the smaller of the two steps' mean speeds
    (change of position / duration) where both go the same way, 0 where it turns back
    (pickplan.plan.motion, "Blends")."""
    return arm.velocity


def _duration_msg(seconds: float) -> dict:
    """builtin_interfaces/Duration: whole seconds and nanoseconds."""
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def _joint_trajectory(job: Job) -> dict[str, str]:
    """Per arm trajectory_msgs/JointTrajectory as YAML and JSON: one point per frame, at the time
    the timing gives it; positions radians (plan.json joint_names order, continuous), velocities
    joint_velocities; accelerations and effort left empty (not modelled)."""
    import yaml

    motion = job.motion
    files = {}
    for arm in motion.arms.values():
        velocities = joint_velocities(motion, arm)
        message = {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(arm.joint_names),
            "points": [
                {
                    "positions": [float(v) for v in arm.q[t]],
                    "velocities": [float(v) for v in velocities[t]],
                    "accelerations": [],
                    "effort": [],
                    "time_from_start": _duration_msg(float(motion.times_s[t])),
                }
                for t in range(len(arm.frames))
            ],
        }
        name = f"joint_trajectory_{arm.name}"
        files[f"{name}.yaml"] = yaml.safe_dump(message, sort_keys=False, default_flow_style=None, width=120)
        files[f"{name}.json"] = json.dumps(message, indent=1) + "\n"
    return files


EXPORTERS: dict[str, Format] = {
    "rapid": Format(
        controller="abb",
        robot="abb_yumi",
        fits=_yumi_fit,
        controllers=_yumi_controllers,
        render=_rapid,
        program=True,
    ),
    "urscript": Format(controller="ur", render=_urscript, program=True),
    "robotstudio": Format(controller="abb", robot="abb_yumi", arms=tuple(YUMI_TASKS), render=_robotstudio),
    "csv": Format(controller=None, render=_csv),
    "json": Format(controller=None, render=_json),
    "joint-trajectory": Format(controller=None, render=_joint_trajectory),
}
