"""Robot programs and trajectories from a plan: pickplan export PLAN --format F -o DIR.

Formats (which controller each needs, from plan.json arms[].controller):
- rapid (abb, the dual-arm YuMi): T_ROB_R.mod and T_ROB_L.mod, one module per arm task,
  a jointtarget per frame, synchronised moves (SyncMoveOn, \\ID = step), SmartGripper
  g_GripIn / g_GripOut, \\T and zone data from the step timing (templates/export/rapid.mod.j2);
- urscript (ur): ARM.script per arm, movej in radians with t= and r= from the step timing
  (templates/export/urscript.script.j2);
- robotstudio (abb, the YuMi): robotstudio.txt, the published system's plan text;
- csv, json (any controller): trajectory_ARM.csv per arm, trajectory.json.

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
from dataclasses import dataclass, field
from pathlib import Path

from pickplan.errors import InputError, ValidationError
from pickplan.plan.model import ArmFrame, Plan
from pickplan.plan.motion import ArmMotion, Motion, build_motion
from pickplan.scene.scene import Scene
from pickplan.templating import environment
from pickplan.version import __version__

TRAJECTORY_SCHEMA = "pickplan.trajectory/1"
YUMI_TASKS = {"right": "T_ROB_R", "left": "T_ROB_L"}  # arm -> RAPID task, right first (the published order)
# RAPID's predefined zonedata (TCP zone radius in mm); a blend gets the largest one that fits.
RAPID_ZONES = (1, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200)
UR_JOINTS = 6


@dataclass(frozen=True)
class Format:
    controller: str | None  # the controller every arm must have; None: any
    render: Callable[[Motion], dict[str, str]]
    robot: str | None = None  # the robot model every arm must be, where the program is robot-specific
    arms: tuple[str, ...] | None = None  # the exact arm names, where the program has one task per named arm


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
) -> Exported:
    """Check the plan, render `format` and write its files to out_dir (all or none)."""
    from pickplan.files import write_files

    files, motion = render_export(plan, format, timing=timing, gripper_s=gripper_s, scene=scene)
    return Exported(files=write_files(out_dir, files), motion=motion)


def render_export(
    plan: Plan | str | Path,
    format: str,
    *,
    timing: str = "scene",
    gripper_s: float | None = None,
    scene: Scene | str | Path | None = None,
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
    if scene is not None:
        _check_against_scene(plan, scene, where)
    else:
        _check_structure(plan, where)
    motion = build_motion(plan, timing, gripper_s, where)
    return spec.render(motion), motion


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
    return None


def _check_exporter(plan: Plan, format: str, spec: Format, where: str) -> None:
    gap = _exporter_gap(plan, spec)
    if gap is not None:
        need = f"controller '{spec.controller}'" + (f", robot '{spec.robot}'" if spec.robot else "")
        others = ", ".join(formats_for(plan)) or "none"
        raise InputError(
            f"{where}: no {format} exporter for this plan: {gap}; {format} needs {need} "
            f"(formats for this plan: {others})"
        )


def _check_against_scene(plan: Plan, scene: Scene | str | Path, where: str) -> None:
    from pickplan.database.load import load_database
    from pickplan.plan.validate import check
    from pickplan.scene.scene import load_scene

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    try:
        check(plan, scene, load_database(scene.database))
    except ValidationError as exc:
        raise InputError(f"{where}: invalid plan: {exc}") from None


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
        "timing": motion.timing,
        "optimal": plan.optimal,
        "parts": [_part_line(p) for p in plan.parts],
        "relays": [
            f"{r.part}: {r.giver} leaves it at [{r.cell_mm[0]:g}, {r.cell_mm[1]:g}] mm after step {r.left_at}, "
            f"{r.taker} picks it up from step {r.taken_at}"
            for r in plan.relays
        ],
    }


def _part_line(p) -> str:
    """A part's line in a program's header: from where it lies (or whose hand) to its place."""
    start = f"in {p.held_by}'s hand" if p.pick_mm is None else "from [{:g}, {:g}]".format(*p.pick_mm[:2])
    return f"{p.name}: {start} to [{p.place_mm[0]:g}, {p.place_mm[1]:g}] mm"


# --- ABB RAPID (YuMi) ------------------------------------------------------------


def _abb_axis_order(arm: ArmMotion) -> list[int]:
    """Chain positions of ABB axes 1..7 (a YuMi joint yumi_joint_N_* is ABB axis N)."""
    axis = {}
    for position, name in enumerate(arm.joint_names):
        m = re.fullmatch(r"yumi_joint_([1-7])_[lr]", name)
        if m is None:
            raise InputError(
                f"arm {arm.name}: joint '{name}' is not a YuMi joint (yumi_joint_N_r/l); cannot map it to an ABB axis"
            )
        axis[int(m.group(1))] = position
    if sorted(axis) != list(range(1, 8)):
        raise InputError(f"arm {arm.name}: joints {list(arm.joint_names)} are not the YuMi's axes 1..7")
    return [axis[n] for n in range(1, 8)]


def _abb_degrees(arm: ArmMotion, t: int) -> list[str]:
    """Frame t's joint values in degrees, ABB axes 1..7 (axis 7 last: eax_a in a jointtarget)."""
    return [_deg(arm.q[t, position]) for position in _abb_axis_order(arm)]


def _rapid_zone(radius_mm: float) -> str:
    fitting = [z for z in RAPID_ZONES if z <= radius_mm]
    return f"z{fitting[-1]}" if fitting else "fine"


def _rapid(motion: Motion) -> dict[str, str]:
    env = environment()
    arms = [motion.arms[name] for name in YUMI_TASKS]
    # Moves with the same \ID run together; both tasks get the same zone so the pair ends alike
    # (fine as soon as either arm must stop there).
    blend = [min(arm.blend_mm[t] for arm in arms) for t in range(motion.plan.makespan + 1)]
    files = {}
    for arm in arms:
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
            gripper = {"close": "g_GripIn", "open": "g_GripOut"}.get(arm.gripper_action(t))
            steps.append(
                {
                    "t": t,
                    "start": start,
                    "end": end,
                    "duration": _seconds(duration),
                    "what": describe(arm.frames[t]),
                    "gripper": gripper,
                    "zone": _rapid_zone(blend[t]),
                }
            )
        files[f"{YUMI_TASKS[arm.name]}.mod"] = env.get_template("export/rapid.mod.j2").render(
            **_header(motion),
            arm=arm.name,
            task=YUMI_TASKS[arm.name],
            other=[t for a, t in YUMI_TASKS.items() if a != arm.name][0],
            task_list=", ".join(f'["{t}"]' for t in YUMI_TASKS.values()),
            targets=targets,
            steps=steps,
        )
    return files


# --- URScript --------------------------------------------------------------------


def _urscript(motion: Motion) -> dict[str, str]:
    env = environment()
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
                    "gripper": arm.gripper_action(t),
                    "q": _ur_list(arm.q[t]) if arm.moves(t) else None,
                    "blend_m": f"{arm.blend_mm[t] / 1000:.4f}",
                }
            )
        files[f"{arm.name}.script"] = env.get_template("export/urscript.script.j2").render(
            **_header(motion),
            arm=arm.name,
            robot=arm.robot,
            joint_names=", ".join(arm.joint_names),
            start_q=_ur_list(arm.q[0]),
            steps=steps,
        )
    return files


def _ur_list(q) -> str:
    return "[" + ", ".join(f"{v:.6f}" for v in q) + "]"


# --- the published RobotStudio plan text -----------------------------------------


def _robotstudio(motion: Motion) -> dict[str, str]:
    """Per frame one line per arm, right first: 7 angles (degrees, ABB axes 1..7) and the gripper
    flag (0 open, 1 closed), comma-separated, no spaces, no header, LF line ends: as the published
    system's generateTxtPlan writes it for its RAPID reader."""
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


def _csv(motion: Motion) -> dict[str, str]:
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


def _json(motion: Motion) -> dict[str, str]:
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


EXPORTERS: dict[str, Format] = {
    "rapid": Format(controller="abb", robot="abb_yumi", arms=tuple(YUMI_TASKS), render=_rapid),
    "urscript": Format(controller="ur", render=_urscript),
    "robotstudio": Format(controller="abb", robot="abb_yumi", arms=tuple(YUMI_TASKS), render=_robotstudio),
    "csv": Format(controller=None, render=_csv),
    "json": Format(controller=None, render=_json),
}
