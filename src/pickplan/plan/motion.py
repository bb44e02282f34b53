"""From a plan's frames to a timed joint trajectory per arm: the one thing every robot
program export needs (pickplan.programs.export renders it).

- Limits: every q of every frame must lie inside the arm's joint limits (plan.json
  arms[].limits, from the robot model); otherwise InputError naming frame, arm and joint.
- Continuity: a revolute joint at q and at q +- 2 pi puts the arm in the same pose, and
  a controller moving to an absolute joint value takes the difference literally. So each
  joint value is replaced by the representative q + 2 pi k, inside the joint limits,
  closest to the value exported for the previous frame: no move ever turns a joint the
  long way round when the short way is allowed. (The published database never needs it;
  databases computed from a URDF with +-290 deg wrist joints can. A prismatic joint's
  range is far shorter than 2 pi metres, so it is never shifted.)
- Timing: "scene" gives every step the plan's step duration (the scene's step_duration_s);
  "limits" gives each step the shortest duration that keeps every joint of every arm
  within its velocity limit at constant speed (max |dq| / v over the arms' joints), at
  least the gripper time when a gripper closes or opens in that step, at least MIN_STEP_S,
  rounded up to the millisecond.
- Blends: where an arm moves in step t and again in step t+1 (no stop, no gripper), its
  path may round the waypoint of frame t. The blend may take at most BLEND_SHARE of the
  shorter of the two steps' durations, at the slower of the two steps' tool speeds, so
  the radius is BLEND_SHARE x min(d_t, d_t+1) x min(v_t, v_t+1); that is never more than
  BLEND_SHARE of either step's path, so blends never overlap. Everywhere else 0: stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pickplan.errors import InputError
from pickplan.plan import TIMINGS
from pickplan.plan.model import ArmFrame, Plan

MIN_STEP_S = 0.01  # no step of a program takes zero time: a move in no time is no instruction a controller can run
BLEND_SHARE = 0.1
TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class ArmMotion:
    name: str
    robot: str
    controller: str
    joint_names: tuple[str, ...]
    q: np.ndarray  # [frames, joints] radians, continuous (see the module docstring)
    frames: list[ArmFrame]  # the plan's frames for this arm (action, phase, gripper, piece, tcp_mm)
    blend_mm: np.ndarray  # [frames] blend radius around frame t's waypoint; 0 = the arm stops there

    def gripper_action(self, t: int) -> Literal["close", "open"] | None:
        """What the gripper does during step t (pick phase 2 closes it, drop phase 2 opens it)."""
        f = self.frames[t]
        if f.phase != 2:
            return None
        return "close" if f.action == "pick" else "open"

    def moves(self, t: int) -> bool:
        """Whether any joint moves during step t."""
        return bool(np.any(self.q[t] != self.q[t - 1]))


@dataclass(frozen=True)
class Motion:
    plan: Plan
    timing: str
    durations_s: np.ndarray  # [makespan] duration of step t at index t - 1
    arms: dict[str, ArmMotion]  # in plan.arms order

    @property
    def times_s(self) -> np.ndarray:
        """[frames] when frame t is reached (frame 0 at 0)."""
        return np.concatenate([[0.0], np.cumsum(self.durations_s)])

    @property
    def cycle_time_s(self) -> float:
        return float(np.sum(self.durations_s))

    @property
    def nominal_s(self) -> float:
        """makespan x step duration: the plan's own duration."""
        return self.plan.makespan * self.plan.step_duration_s


def build_motion(plan: Plan, timing: str = "scene", gripper_s: float | None = None, where: str = "plan") -> Motion:
    """Check limits, make the joint values continuous, time the steps, place the blends.
    `where` names the plan in error messages (its file name)."""
    if timing not in TIMINGS:
        raise InputError(f"timing: unknown timing '{timing}' (known: {', '.join(TIMINGS)})")
    if gripper_s is not None and not gripper_s > 0:
        raise InputError(f"gripper time must be greater than 0 s, got {gripper_s}")
    if gripper_s is not None and timing != "limits":
        raise InputError(
            "gripper time: only timing 'limits' uses it (with timing 'scene' every step lasts the plan's step duration)"
        )
    q_by_arm = {a.name: _checked_q(plan, i, where) for i, a in enumerate(plan.arms)}
    continuous = {
        a.name: _continuous(q_by_arm[a.name], np.array(a.limits.lower), np.array(a.limits.upper)) for a in plan.arms
    }
    frames = {a.name: [f.arms[a.name] for f in plan.frames] for a in plan.arms}

    if timing == "scene":
        durations = np.full(plan.makespan, plan.step_duration_s)
    else:
        motion_s = np.zeros(plan.makespan)
        for a in plan.arms:
            dq = np.abs(np.diff(continuous[a.name], axis=0))
            motion_s = np.maximum(motion_s, np.max(dq / np.array(a.limits.velocity), axis=1, initial=0.0))
        gripping = np.array(
            [any(frames[a.name][t].phase == 2 for a in plan.arms) for t in range(1, plan.makespan + 1)], dtype=bool
        )
        floor = np.where(gripping, gripper_s if gripper_s is not None else plan.step_duration_s, MIN_STEP_S)
        durations = np.ceil(np.maximum(motion_s, floor) * 1000 - 1e-9) / 1000

    arms = {}
    for a in plan.arms:
        tcp = np.array([f.tcp_mm for f in frames[a.name]])
        arms[a.name] = ArmMotion(
            name=a.name,
            robot=a.robot,
            controller=a.controller,
            joint_names=tuple(a.joint_names),
            q=continuous[a.name],
            frames=frames[a.name],
            blend_mm=_blends(tcp, continuous[a.name], durations),
        )
    return Motion(plan=plan, timing=timing, durations_s=durations, arms=arms)


def _checked_q(plan: Plan, arm_index: int, where: str) -> np.ndarray:
    arm = plan.arms[arm_index]
    n = len(arm.joint_names)
    for field in ("lower", "upper", "velocity"):
        if len(getattr(arm.limits, field)) != n:
            raise InputError(
                f"{where}: arms[{arm_index}].limits.{field}: {len(getattr(arm.limits, field))} values for {n} joints"
            )
    if not all(v > 0 for v in arm.limits.velocity):
        raise InputError(f"{where}: arms[{arm_index}].limits.velocity: every velocity limit must be greater than 0")
    rows = []
    for frame in plan.frames:
        if arm.name not in frame.arms:
            raise InputError(f"{where}: frames[{frame.t}].arms: no entry for arm '{arm.name}'")
        q = frame.arms[arm.name].q
        if len(q) != n:
            raise InputError(f"{where}: frames[{frame.t}].arms.{arm.name}.q: {len(q)} values for {n} joints")
        rows.append(q)
    q = np.array(rows, dtype=float).reshape(len(plan.frames), n)
    lower, upper = np.array(arm.limits.lower), np.array(arm.limits.upper)
    outside = (q < lower - 1e-9) | (q > upper + 1e-9)
    if outside.any():
        t, j = (int(v) for v in np.argwhere(outside)[0])
        raise InputError(
            f"{where}: frames[{t}].arms.{arm.name}.q: joint {arm.joint_names[j]} = {math.degrees(q[t, j]):.4f} deg "
            f"outside its limits [{math.degrees(lower[j]):.4f}, {math.degrees(upper[j]):.4f}] deg"
        )
    return q


def _continuous(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Per joint, the representative q + 2 pi k inside [lower, upper] closest to the previous frame's value
    (q itself is inside, so there always is one)."""
    turns = np.arange(-2, 3)  # joint ranges of industrial arms stay within +-2 turns
    out = q.copy()
    for t in range(1, len(q)):
        candidates = q[t][:, None] + TWO_PI * turns[None, :]  # [joints, turns]
        inside = (candidates >= lower[:, None] - 1e-9) & (candidates <= upper[:, None] + 1e-9)
        gap = np.where(inside, np.abs(candidates - out[t - 1][:, None]), np.inf)
        out[t] = candidates[np.arange(len(lower)), np.argmin(gap, axis=1)]
    return out


def _blends(tcp_mm: np.ndarray, q: np.ndarray, durations: np.ndarray) -> np.ndarray:
    n = len(durations)
    path = np.linalg.norm(np.diff(tcp_mm, axis=0), axis=1)  # [steps] tool path of step t at index t - 1
    turning = np.any(np.diff(q, axis=0) != 0, axis=1)  # [steps] some joint moves in step t
    speed = path / durations
    blend = np.zeros(n + 1)
    for t in range(1, n):  # frame t joins step t and step t + 1 (a gripper step never moves: no blend into it)
        if path[t - 1] > 0 and path[t] > 0 and turning[t - 1] and turning[t]:
            blend[t] = BLEND_SHARE * min(durations[t - 1], durations[t]) * min(speed[t - 1], speed[t])
    return blend
