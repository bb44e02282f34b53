"""The cycle a robot program runs, and what the plan's clearance becomes when the arms fall out of step.

Return to the start. A plan ends with every arm empty, somewhere; a second cycle must begin where
the first began. The way back is the plan played backwards, frame by frame, with each table
excursion (a pick's or drop's descent, gripper step and rise) replaced by staying at the travel
waypoint above it, and the steps in which no arm would move left out. Every return step is then a
plan step reversed: the arms leave the pair of waypoints the plan reached at the end of step t and
reach the pair it reached at the end of step t-1, on the same joint paths traversed the other way.
The validator accepted both pairs (it credits an arm at the table with the waypoint above, which
is where the return keeps it), so the return passes through nothing the plan does not. Only a
plan whose start is a cycle's start (every arm at its start, empty, gripper open) returns; a plan
from a moment (a part in hand, a pick under way) runs once.

Drift. Where nothing holds two controllers in step (UR arms, or YuMis, without a handshake), one arm
may be k steps ahead of the other; the two arms of one YuMi never are. The least body distance
between two arms at step ends with the first at frame i and the second at frame i + k (clamped: an
arm waits at its start before, at its end after), over the whole run and every |k| <= drift, is
read from the database's pair table, at the travel waypoints (as the validator reads it); 0 where
both would be at one waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pickplan.database.model import Database
from pickplan.plan.motion import Motion
from pickplan.programs.settings import ProgramSettings

DRIFTS = (0, 1, 2)  # steps apart the programs' headers state the clearance for
# The move onto the exact start pose, at most start_tolerance_deg (<= 10 deg) on each joint: a fixed
# duration, so the cycle time knows it (10 deg in 1 s needs 40 deg/s^2, far below any arm's limits).
START_MOVE_S = 1.0


@dataclass(frozen=True)
class ReturnStep:
    step: int  # the plan step this one reverses
    targets: dict[str, int]  # per arm: the frame whose joint values it moves to
    duration_s: float  # timing "scene": the reversed step's own; "limits": the least this move allows


def repeats(motion: Motion) -> bool:
    """Whether the plan's start is a cycle's start: every arm at its start, empty, gripper open."""
    start = motion.plan.frames[0].arms.values()
    return all(f.action == "start" and f.holding is None and f.gripper == "open" for f in start)


def travel_frame(motion: Motion, arm: str, t: int) -> int:
    """The frame whose joint values put the arm at frame t's travel waypoint: t itself, or, at the
    table, the frame of the same pick or drop at the waypoint above (after its rise, else before its
    descent)."""
    frames = motion.arms[arm].frames
    f = frames[t]
    if f.action not in ("pick", "drop") or f.phase not in (1, 2):
        return t
    rise = t + 3 - f.phase
    if rise < len(frames) and frames[rise].phase == 3:
        return rise
    return t - f.phase


def return_steps(motion: Motion) -> list[ReturnStep]:
    """The way back from the plan's last frame to its first (module docstring); [] for a plan that runs once."""
    if not repeats(motion):
        return []
    names = list(motion.arms)
    here = {a: motion.plan.makespan for a in names}
    steps = []
    for t in range(motion.plan.makespan, 0, -1):
        there = {a: travel_frame(motion, a, t - 1) for a in names}
        if any(np.any(motion.arms[a].q[there[a]] != motion.arms[a].q[here[a]]) for a in names):
            if motion.dynamics is None:
                duration = float(motion.durations_s[t - 1])
            else:
                duration = motion.least_s({a: (motion.arms[a].q[here[a]], motion.arms[a].q[there[a]]) for a in names})
            steps.append(ReturnStep(step=t, targets=there, duration_s=duration))
            here = there
    return steps


def start_move_s(motion: Motion, settings: ProgramSettings) -> float:
    """How long the program's move onto the exact start pose takes: START_MOVE_S, or with timing "limits"
    longer where an arm's limits need more for start_tolerance_deg on every joint."""
    if motion.dynamics is None:
        return START_MOVE_S
    tolerance = np.radians(settings.start_tolerance_deg)
    moves = {name: (arm.q[0], arm.q[0] + tolerance) for name, arm in motion.arms.items()}
    return max(START_MOVE_S, motion.least_s(moves))


def run_cells(motion: Motion) -> dict[str, np.ndarray]:
    """Per arm, its travel waypoint (cell index triple) at every step end of the run: the plan's
    frames, then the return's."""
    back = return_steps(motion)
    return {
        name: np.array(
            [tuple(f.cell) for f in arm.frames] + [tuple(arm.frames[s.targets[name]].cell) for s in back], dtype=int
        )
        for name, arm in motion.arms.items()
    }


@dataclass(frozen=True)
class Drift:
    steps: int  # how many steps apart the arms may be
    distance_mm: float  # the least body distance over the run (0: at one waypoint)
    at: str  # where it occurs, for the header


def drift_clearance(motion: Motion, db: Database, controllers: dict[str, str] | None = None) -> list[Drift]:
    """The least body distance between any two arms with the arms up to 0, 1, 2 steps apart (module docstring).
    `controllers`: arm -> the controller that moves it; two arms of one controller stay in step (one YuMi's
    synchronised moves), so only arms of different controllers drift apart. None: every arm its own."""
    cells = run_cells(motion)
    names = list(cells)
    n = len(next(iter(cells.values())))
    out = []
    for drift in DRIFTS:
        best, where = np.inf, ""
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                fa = np.ravel_multi_index(cells[a].T, db.grid.shape)
                fb = np.ravel_multi_index(cells[b].T, db.grid.shape)
                table = db.distance(a, b)
                apart = controllers is None or controllers[a] != controllers[b]
                for k in range(-drift, drift + 1) if apart else (0,):
                    j = np.clip(np.arange(n) + k, 0, n - 1)
                    d = np.where(fa == fb[j], 0.0, table[fa, fb[j]])
                    m = int(np.argmin(d))
                    if d[m] < best:
                        ahead = "" if k == 0 else f", {b if k > 0 else a} {abs(k)} ahead"
                        best, where = float(d[m]), f"{a} {_when(motion, m)}, {b} {_when(motion, int(j[m]))}{ahead}"
        out.append(Drift(steps=drift, distance_mm=best, at=where))
    return out


def _when(motion: Motion, i: int) -> str:
    """Step end i of the run in words: the plan's frames first, then the return's steps."""
    n = motion.plan.makespan
    return "at the start" if i == 0 else f"after step {i}" if i <= n else f"after return step {i - n}"
