"""A case's scene and database on disk, its plans as steps, and hand-made plan.json files.

Nothing here asks pickplan how to plan: the database is written in the published CSV layout
(tests/conftest.py SyntheticDb), the scene as YAML, and plan.json frame by frame from the
steps (the way the README's plan.json section describes it), so that the validator judges
plans no part of pickplan has made.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from conftest import SyntheticDb, write_scene

import pickplan
from conformance.cases import Bench, Case, Program
from pickplan.plan.model import Frame, relays_of

ARMS = ("right", "left")
STEP_DURATION_S = 0.5

Step = dict[str, tuple[str, int, str | None, tuple[int, int, int]]]  # arm -> (action, phase, part, cell after)


def synthetic_db(bench: Bench) -> SyntheticDb:
    shape = (bench.nx, bench.ny, bench.nz)
    reach = {arm: np.ones(shape, bool) for arm in ARMS}
    for arm, cells in bench.reach_only:
        reach[arm][:] = False
        for cell in cells:
            reach[arm][cell] = True
    n = bench.nx * bench.ny * bench.nz
    dist = np.full((n, n), 100)
    np.fill_diagonal(dist, bench.same_waypoint_mm)
    for right, left, mm in bench.distances:
        dist[np.ravel_multi_index(right, shape), np.ravel_multi_index(left, shape)] = mm
    return SyntheticDb(bench.nx, bench.ny, bench.nz, reach, dist)


def write_bench(bench: Bench, folder: Path) -> SyntheticDb:
    """The database files in `folder`; table points `table_off` lists are written unreachable."""
    db = synthetic_db(bench)
    db.write(folder)
    if bench.table_off:
        path = folder / "db_joint_cfg.csv"
        lines = path.read_text().splitlines()
        off = {(db.xy(i, j)[0], db.xy(i, j)[1], arm) for arm, cells in bench.table_off for i, j in cells}
        for n, line in enumerate(lines[3:], start=3):
            values = line.split(",")
            for block, arm in enumerate(ARMS):
                x, y, z = (int(float(v)) for v in values[11 * block : 11 * block + 3])
                if z == 110 and (x, y, arm) in off:  # the table plane
                    values[11 * block + 3 : 11 * block + 11] = ["0"] * 8
            lines[n] = ",".join(values)
        path.write_text("\n".join(lines) + "\n")
    return db


def write_case(case: Case, folder: Path) -> Path:
    """The case's scene file (and its database beside it)."""
    db = write_bench(case.bench, folder / "db")
    fields = dict(
        mode=case.mode,
        swaps=case.swaps,
        min_distance_mm=case.min_distance_mm,
        strict_table_reach=case.strict_table_reach,
        step_duration_s=STEP_DURATION_S,
        arms=[_arm(case, arm, db.xyz(*cell)) for arm, cell in zip(ARMS, case.arms, strict=True)],
        pieces=[
            {"name": name, "pick_mm": pick and db.xy(*pick), "place_mm": db.xy(*place)}
            for name, pick, place in case.parts
        ],
    )
    if case.layers is not None:
        fields["layers"] = case.layers
    if case.relays != "needed":
        fields["relays"] = case.relays
    if case.relay_cells is not None:
        fields["relay_cells"] = [db.xy(*ij) for ij in case.relay_cells]
    if case.no_relay_cells:
        fields["no_relay_cells"] = [db.xy(*ij) for ij in case.no_relay_cells]
    return write_scene(folder / "scene.yaml", folder / "db", **fields)


def _arm(case: Case, arm: str, start_mm: list[int]) -> dict:
    """The scene's entry for an arm: its start, the part in its hand, its pick or drop under way, its park,
    whether it is out of service."""
    entry = {"name": arm, "start_mm": start_mm}
    holding, job = case.arm_start(arm)
    if job is not None:
        entry["underway"] = dict(zip(("action", "phase", "piece"), job))
    elif holding is not None:
        entry["holding"] = holding
    parks = dict(case.parks)
    if arm in parks:
        entry["park_mm"] = SyntheticDb.xyz(*parks[arm])
    if arm in case.stopped:
        entry["stopped"] = True
    return entry


@dataclass
class Loaded:
    """A case on disk and loaded: its scene file, the Scene and the Database."""

    case: Case
    path: Path
    scene: object
    db: object


def load_case(case: Case, folder: Path) -> Loaded:
    path = write_case(case, folder)
    scene = pickplan.load_scene(path)
    return Loaded(case, path, scene, pickplan.load_database(scene.database))


# --- programs -> steps ----------------------------------------------------------------------------

_TOKEN = re.compile(r"\(\s*\d+\s*,\s*\d+\s*(?:,\s*\d+\s*)?\)|\S+")


def steps(case: Case, program: Program) -> list[Step]:
    """The steps of a hand-written plan (cases.py says how programs are written), the arms' programs read
    together: a pick takes the part lying below the arm at that step (where it lay at the start, or where
    an arm left it), a drop the part in the arm's hand."""
    per_arm = dict(program)
    assert set(per_arm) <= set(ARMS), program
    actions = {arm: _actions(case, start, per_arm.get(arm, "")) for arm, start in zip(ARMS, case.arms, strict=True)}
    n = max(len(a) for a in actions.values())
    for arm, acts in actions.items():  # pad with stays where the arm ends
        last = acts[-1][2] if acts else tuple(case.arms[ARMS.index(arm)])
        acts += [("stay", 0, last)] * (n - len(acts))
    lying = {(*pick, 0): name for name, pick, _ in case.parts if pick is not None}  # cell -> the part there
    hands = {}  # arm -> (the part it holds, the part it is picking)
    for arm in ARMS:
        holding, job = case.arm_start(arm)
        hands[arm] = [holding, job[2] if job and job[0] == "pick" else None]
    out = []
    for t in range(n):
        step = {}
        for arm in ARMS:
            action, phase, cell = actions[arm][t]
            part = None
            if action == "pick":
                part = (phase > 1 and hands[arm][1]) or lying.get(cell)
            elif action == "drop":
                part = hands[arm][0] or next((name for name, _, place in case.parts if (*place, 0) == cell), None)
            step[arm] = (action, phase, part, cell)
        for arm, (action, phase, part, cell) in step.items():  # what the step's last phases change
            if (action, phase) == ("pick", 1):
                hands[arm][1] = part
            if (action, phase) == ("pick", 3):
                hands[arm] = [part, None]
                if lying.get(cell) == part:
                    del lying[cell]
            if (action, phase) == ("drop", 3):
                hands[arm][0] = None
                if part is not None:
                    lying[cell] = part
        out.append(step)
    return out


def _actions(case: Case, start, program: str) -> list:
    """(action, phase, cell after) of each step of one arm's program."""
    cell = tuple(start)
    out = []
    for token in _TOKEN.findall(program):
        if token.startswith("("):
            values = tuple(int(v) for v in token.strip("()").split(","))
            cell = values if len(values) == 3 else (*values, 0)
            out.append(("move", 0, cell))
        elif token == "s":
            out.append(("stay", 0, cell))
        elif token in ("P", "D"):
            out += [({"P": "pick", "D": "drop"}[token], phase, cell) for phase in (1, 2, 3)]
        elif re.fullmatch(r"[pd][123]", token):
            out.append(({"p": "pick", "d": "drop"}[token[0]], int(token[1]), cell))
        else:
            raise ValueError(f"{case.name}: unknown token {token!r} in {program!r}")
    return out


# --- steps -> plan.json ---------------------------------------------------------------------------


def plan_json(loaded: Loaded, plan_steps: list[Step]) -> dict:
    """plan.json (schema pickplan.plan/1) of these steps, frame by frame, with no lower bound
    (a broken plan may be shorter than the true one)."""
    case, db = loaded.case, loaded.db
    grid = db.grid

    def mm(cell) -> list[float]:
        return [float(v) for v in grid.cell_mm(cell)]

    def table_mm(ij) -> list[float]:
        return [*mm((*ij, 0))[:2], float(grid.table_z_mm)]

    state = {}

    def advance(arm, action, phase, part):
        """The gripper and the hand after a step (README's plan.json: closed from pick phase 2 until drop
        phase 2 opens it; holding from the end of the pick until the end of the drop)."""
        s = state[arm]
        if (action, phase) == ("pick", 2):
            s["gripper"] = "closed"
        if (action, phase) == ("pick", 3):
            s["holding"] = part
        if (action, phase) == ("drop", 2):
            s["gripper"] = "open"
        if (action, phase) == ("drop", 3):
            s["holding"] = None

    def arm_frame(arm, action, phase, part, cell):
        data = db.arms[arm]
        s = state[arm]
        at_table = action in ("pick", "drop") and phase in (1, 2)
        ij = tuple(cell[:2])
        q = data.table_q[ij] if at_table and data.table_reach[ij] else data.q[tuple(cell)]
        return {
            "cell": [int(c) for c in cell],
            "cell_mm": mm(cell),
            "tcp_mm": table_mm(ij) if at_table else mm(cell),
            "action": action,
            "phase": phase,
            "gripper": s["gripper"],
            "holding": s["holding"],
            "piece": part,
            "q": [float(v) for v in q],
        }

    def start_frame(arm, cell):
        """Frame 0: the part in the arm's hand closes its gripper; a pick or drop under way has its phases done."""
        holding, job = case.arm_start(arm)
        state[arm] = {"gripper": "closed" if holding else "open", "holding": holding}
        if job is None:
            return arm_frame(arm, "start", 0, None, cell)
        kind, done, part = job
        for phase in range(1, done + 1):
            advance(arm, kind, phase, part)
        return arm_frame(arm, kind, done, part, cell)

    frames = [{"t": 0, "arms": {arm: start_frame(arm, cell) for arm, cell in zip(ARMS, case.arms, strict=True)}}]
    for t, step in enumerate(plan_steps, start=1):
        for arm in ARMS:
            advance(arm, *step[arm][:3])
        frames.append({"t": t, "arms": {arm: arm_frame(arm, *step[arm]) for arm in ARMS}})
    makespan = len(plan_steps)
    holders = {held: arm for arm in ARMS if (held := case.arm_start(arm)[0]) is not None}
    return {
        "schema": "pickplan.plan/1",
        "mode": case.mode,
        "makespan": makespan,
        "step_duration_s": STEP_DURATION_S,
        "duration_s": makespan * STEP_DURATION_S,
        "optimal": False,
        "lower_bound": None,
        "planner": {"engine": "hand-made", "config": "tests/conformance", "time_s": 0.0, "stats": {}},
        "arms": [
            {
                "name": arm,
                "joint_names": list(db.arms[arm].joint_names),
                "robot": db.arms[arm].robot,
                "controller": db.arms[arm].controller,
                "limits": {
                    "lower": db.arms[arm].lower.tolist(),
                    "upper": db.arms[arm].upper.tolist(),
                    "velocity": db.arms[arm].velocity.tolist(),
                },
            }
            for arm in ARMS
        ],
        "pieces": [
            {
                "name": name,
                "pick_mm": pick and table_mm(pick),
                "place_mm": table_mm(place),
                "pick_cell": pick and [*pick, 0],
                "place_cell": [*place, 0],
                "held_by": holders.get(name),
            }
            for name, pick, place in case.parts
        ],
        "frames": frames,
        "warnings": [],
        "relays": _relays(frames, {name: (*place, 0) for name, _, place in case.parts}),
    }


def _relays(frames: list[dict], places: dict) -> list[dict]:
    """plan.json's list of the hand-overs its frames show (pickplan.plan.model.relays_of)."""
    shown = relays_of([Frame.model_validate(f) for f in frames], places)
    return [r.model_dump(mode="json", by_alias=True) for r in shown]


def plan_of(loaded: Loaded, plan_steps: list[Step]):
    return pickplan.Plan.model_validate(plan_json(loaded, plan_steps))
