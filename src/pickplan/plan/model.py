"""plan.json (schema pickplan.plan/1), and building it from a task and its steps.

Frame t is the state after step t; frame 0 is the start, as the scene gives it: action
start, or the pick or drop under way and its phases done. Per arm and frame:
- action: start | move | stay | pick | drop, and phase 1..3 inside a pick/drop
  (1 descend to the table, 2 close/open the gripper, 3 rise); phase 0 otherwise;
- cell / cell_mm: the travel waypoint (the one above the table during a pick/drop);
- tcp_mm: the real gripper point, on the table plane after phases 1 and 2;
- gripper: physical state; closed from pick phase 2 until drop phase 2 opens it;
- holding: the part the arm is responsible for in the step model, from the end
  of its pick (phase 3) until the end of its drop (phase 3);
- piece: the part being picked or dropped during a pick/drop, else null;
- q: joint angles (radians) in the arm's joint_names order, from the database.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from pickplan.files import FromList
from pickplan.task.task import CellIndex, Task, TaskArm

PLAN_SCHEMA = "pickplan.plan/1"


Vec3 = Annotated[tuple[float, float, float], FromList]
Waypoint = Annotated[CellIndex, FromList]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False)


class ArmFrame(_Model):
    cell: Waypoint
    cell_mm: Vec3
    tcp_mm: Vec3
    action: Literal["start", "move", "stay", "pick", "drop"]
    phase: int = Field(ge=0, le=3)
    gripper: Literal["open", "closed"]
    holding: str | None
    part: str | None = Field(None, alias="piece")
    q: list[float]


class Frame(_Model):
    t: int
    arms: dict[str, ArmFrame]


class _Counts(_Model):
    """The counts planners are compared by (docs/encodings.md says what each search's states and actions are)."""

    ground_actions: int | None = Field(
        None,
        ge=0,
        description="ground actions of the task as the search read it: the translator's operators (--via files, "
        "up), pickplan's own grounding's (--via sas), the arm steps pickplan's own searches pair into joint steps "
        "(one arm's step from one of its states to another: moves, stays, phases of picks and drops)",
    )
    expanded: int | None = Field(
        None,
        ge=0,
        description="states whose successors the search generated (null: symbolic search, by sets of states)",
    )
    generated: int | None = Field(None, ge=0, description="successor states generated (those met before included)")
    search_s: float | None = Field(
        None, ge=0, description="seconds of search (Fast Downward's and SymK's own figure; pickplan's: wall clock)"
    )


class SearchStatistics(_Counts):
    """One search a strategy ran."""

    search: str = Field(description="which: the engine (and route) or stage of the strategy")


class PlannerStats(_Counts):
    """plan.planner.stats: the totals over the searches that ran (ground actions: the largest task's;
    the rest summed), each search, and any further counts of the route (allocations, passes, states)."""

    model_config = ConfigDict(extra="allow", populate_by_name=True, allow_inf_nan=False)
    searches: list[SearchStatistics] = Field(default_factory=list, description="each search, in the order run")

    @model_validator(mode="after")
    def _totals(self) -> PlannerStats:
        for name, total in (("ground_actions", max), ("expanded", sum), ("generated", sum), ("search_s", sum)):
            known = [getattr(s, name) for s in self.searches if getattr(s, name) is not None]
            if getattr(self, name) is None and known:
                setattr(self, name, round(total(known), 6) if name == "search_s" else total(known))
        return self


class PlannerInfo(_Model):
    strategy: str | None = Field(None, description="what ran: the registry's choice for the planner, or --engine")
    engine: str = Field(description="the engine whose plan this is (within the strategy), and its route")
    config: str
    time_s: float
    stats: PlannerStats = Field(default_factory=PlannerStats)


class JointLimits(_Model):
    """From the robot model (URDF), in joint_names order: positions in rad (m for prismatic joints)."""

    lower: list[float]
    upper: list[float]
    velocity: list[float]


class PlanArm(_Model):
    name: str
    joint_names: list[str]
    robot: str = Field(description="robot model name, e.g. abb_yumi")
    controller: Literal["abb", "ur", "none"] = Field(description="the robot language that runs this arm")
    limits: JointLimits


class PlanPart(_Model):
    name: str
    pick_mm: Vec3 | None = Field(description="where the part lies at the start (null: in an arm's hand)")
    place_mm: Vec3
    pick_cell: Waypoint | None
    place_cell: Waypoint
    held_by: str | None = Field(None, description="the arm whose hand it is in at the start")


class Replanned(_Model):
    """Where a plan made from a moment of another plan starts (pickplan replan)."""

    after_step: int = Field(ge=0, description="the step of the other plan after which this one starts")
    events: list[str] = Field(default_factory=list, description="what changed then (pickplan.live.events)")


class Relay(_Model):
    """A part handed over: left at a relay cell by one arm, picked up there by the next."""

    part: str = Field(alias="piece")
    giver: str
    taker: str
    cell: Waypoint
    cell_mm: Vec3
    left_at: int = Field(description="the step whose end sees the giver's drop done")
    taken_at: int = Field(description="the step in which the taker's pick there begins")


class Plan(_Model):
    schema_: Literal["pickplan.plan/1"] = Field(PLAN_SCHEMA, alias="schema")
    mode: int = Field(ge=1, le=4)
    makespan: int = Field(ge=0)
    step_duration_s: float = Field(gt=0)
    duration_s: float
    optimal: bool
    lower_bound: int | None = Field(
        None, ge=0, description="admissible lower bound on the makespan (pickplan.planners.bounds)"
    )
    planner: PlannerInfo
    arms: list[PlanArm]
    parts: list[PlanPart] = Field(alias="pieces")
    frames: list[Frame] = Field(min_length=1)
    warnings: list[str] = Field(default_factory=list)
    replanned: Replanned | None = Field(None, description="made from a moment of another plan: which, and why")
    relays: list[Relay] = Field(default_factory=list, description="each part handed over, as the frames show it")

    def to_json(self) -> str:
        return self.model_dump_json(by_alias=True, indent=1) + "\n"


def steps_of(plan: Plan) -> list[dict]:
    """The plan's steps as plan_from_steps takes them (its inverse)."""
    return [
        {arm: (f.action, f.phase, f.part, tuple(f.cell)) for arm, f in frame.arms.items()} for frame in plan.frames[1:]
    ]


def plan_from_steps(task: Task, steps: list[dict], optimal: bool, planner: PlannerInfo, lower_bound: int) -> Plan:
    """The plan of a sequence of steps (steps_from_actions) from the task's start."""
    grid, db = task.grid, task.database
    warnings = list(task.warnings)

    def arm_frame(arm: str, cell: CellIndex, kind: str, phase: int, gripper: str, holding, part) -> ArmFrame:
        data = db.arms[arm]
        cell_mm = grid.cell_mm(cell)
        at_table = kind in ("pick", "drop") and phase in (1, 2)
        tcp = (cell_mm[0], cell_mm[1], grid.table_z_mm) if at_table else cell_mm
        if at_table and data.table_reach[cell[:2]]:
            q = data.table_q[cell[:2]]
        else:
            q = data.q[cell]  # no table configuration known: the waypoint's (see warnings)
        return ArmFrame(
            cell=cell,
            cell_mm=cell_mm,
            tcp_mm=tcp,
            action=kind,
            phase=phase,
            gripper=gripper,
            holding=holding,
            part=part,
            q=[float(v) for v in q],
        )

    state = {a.name: start_state(a) for a in task.arms}
    frames = [Frame(t=0, arms={a: arm_frame(a, **s) for a, s in state.items()})]
    for t, step in enumerate(steps, start=1):
        arms = {}
        for arm, (kind, phase, part, cell) in step.items():
            s = state[arm]
            if phase == 3:  # the end of a pick puts the part in the arm's hand, the end of a drop takes it out
                s["holding"] = part if kind == "pick" else None
            s.update(cell=cell, kind=kind, phase=phase, part=part, gripper=GRIPPER.get((kind, phase), s["gripper"]))
            arms[arm] = arm_frame(arm, **s)
        frames.append(Frame(t=t, arms=arms))

    makespan = len(steps)
    return Plan(
        mode=task.mode,
        makespan=makespan,
        step_duration_s=task.scene.step_duration_s,
        duration_s=round(makespan * task.scene.step_duration_s, 6),
        optimal=optimal,
        lower_bound=lower_bound,
        planner=planner,
        arms=[plan_arm(db.arms[a.name]) for a in task.arms],
        parts=[
            PlanPart(
                name=p.name,
                pick_mm=None if p.pick is None else (*grid.cell_mm(p.pick)[:2], grid.table_z_mm),
                place_mm=(*grid.cell_mm(p.place)[:2], grid.table_z_mm),
                pick_cell=p.pick,
                place_cell=p.place,
                held_by=p.held_by,
            )
            for p in task.parts
        ],
        frames=frames,
        warnings=warnings,
        relays=relays_of(frames, {p.name: p.place for p in task.parts}),
    )


# The gripper after each phase of a pick or drop: closed from pick phase 2 until drop phase 2 opens it.
GRIPPER = {("pick", 1): "open", ("pick", 2): "closed", ("pick", 3): "closed"}
GRIPPER |= {("drop", 1): "closed", ("drop", 2): "open", ("drop", 3): "open"}


def start_state(arm: TaskArm) -> dict:
    """An arm's frame 0 as arm_frame's arguments: where it starts, what it holds, what is under way."""
    job = arm.underway
    if job is None:
        gripper = "open" if arm.holding is None else "closed"
        return dict(cell=arm.start, kind="start", phase=0, gripper=gripper, holding=arm.holding, part=None)
    return dict(
        cell=arm.start,
        kind=job.kind,
        phase=job.phase,
        gripper=GRIPPER[(job.kind, job.phase)],
        holding=arm.holding,
        part=job.part,
    )


def relays_of(frames: list[Frame], places: dict[str, tuple]) -> list[Relay]:
    """The hand-overs the frames show: a drop that ends elsewhere than the part's place (its
    cell in `places`), then the next pick of that part there, by another arm."""
    relays, open_ = [], {}
    for frame in frames[1:]:
        for arm, f in frame.arms.items():
            if f.action == "drop" and f.phase == 3 and tuple(f.cell) != places[f.part]:
                open_[f.part] = (arm, tuple(f.cell), f.cell_mm, frame.t)
            elif f.action == "pick" and f.phase == 1 and f.part in open_:
                giver, cell, cell_mm, left = open_.pop(f.part)
                relays.append(
                    Relay(
                        part=f.part, giver=giver, taker=arm, cell=cell, cell_mm=cell_mm, left_at=left, taken_at=frame.t
                    )
                )
    return relays


def plan_arm(arm) -> PlanArm:
    """The plan's header for a database arm: its joints, robot, controller and limits."""
    limits = JointLimits(lower=arm.lower.tolist(), upper=arm.upper.tolist(), velocity=arm.velocity.tolist())
    return PlanArm(
        name=arm.name, joint_names=list(arm.joint_names), robot=arm.robot, controller=arm.controller, limits=limits
    )
