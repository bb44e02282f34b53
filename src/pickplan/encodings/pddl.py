"""Render a task as PDDL from the Jinja templates of an encoding.

The output is deterministic (same task, same bytes) and meant to be read:
every block of facts has a comment naming it. The texts are rendered when first
read (a planner reading pickplan's own grounding never needs them), and the UP
Problem is built on demand (pickplan.encodings.up_build), so researchers can hand it to any UP engine.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from pickplan.encodings import ENCODING_CHOICES, ENCODINGS
from pickplan.errors import InputError
from pickplan.task.step_model import MOVES_BY_MODE, PHASE_STEPS
from pickplan.task.task import Task, TaskArm, TaskPart
from pickplan.templating import environment
from pickplan.version import __version__

# Words a PDDL reader treats specially; user names must not be one of them.
_RESERVED = {
    "and",
    "or",
    "not",
    "either",
    "object",
    "forall",
    "exists",
    "when",
    "imply",
    "define",
    "domain",
    "problem",
    "arm",
    "waypoint",
    "part",
    "substep",
    "number",
    "at",
    "over",
    "start",
    "end",
    "all",
}


def waypoint_name(cell) -> str:
    return "wp-{}-{}-{}".format(*cell)


def parse_waypoint(name: str) -> tuple[int, int, int]:
    _, i, j, k = name.split("-")
    return (int(i), int(j), int(k))


@dataclass(frozen=True)
class PddlFiles:
    """A domain/problem pair, each text rendered on first access (replanning reads neither)."""

    encoding: str
    render_domain: Callable[[], str] = field(repr=False, compare=False)
    render_problem: Callable[[], str] = field(repr=False, compare=False)
    build_up: Callable[[str], object] | None = field(default=None, repr=False, compare=False)  # domain text -> Problem

    @cached_property
    def domain(self) -> str:
        return self.render_domain()

    @cached_property
    def problem(self) -> str:
        return self.render_problem()

    @cached_property
    def up_problem(self):
        """The task as a unified_planning Problem: built with UP's API (pickplan.encodings.up_build),
        or, for the published encoding, read from the rendered texts by UP's reader (slow on big tasks)."""
        if self.build_up is not None:
            return self.build_up(self.domain)
        from unified_planning.io import PDDLReader

        return PDDLReader().parse_problem_string(self.domain, self.problem)


def choose_encoding(task: Task, encoding: str = "auto") -> str:
    """'auto' picks "joint" (fewer search states) where it applies: two arms.
    "published" (the baseline) is never chosen automatically."""
    if encoding not in ENCODING_CHOICES:
        raise InputError(f"encoding: unknown encoding '{encoding}' (known: {', '.join(ENCODING_CHOICES)})")
    joint_ok = len(task.arms) == 2
    if encoding in TWO_ARMS and not joint_ok:
        raise InputError(f"encoding: '{encoding}' needs exactly two arms, the scene has {len(task.arms)}")
    if encoding == "published" and len(task.arms) != 2:
        raise InputError(
            f"encoding: 'published' is the published dual-arm design and needs exactly two arms "
            f"(the scene has {len(task.arms)}); use --encoding substep"
        )
    if encoding == "published" and task.relays:
        relayed = ", ".join(p.name for p in task.parts if p.relayed)
        raise InputError(
            f"--encoding published: the published design has no relays; {relayed} may be handed over between "
            f"the arms (relays: {task.scene.relays}); use --encoding joint or substep"
        )
    if encoding == "published" and any(m.any() for m in task.clear_unless_swap.values()):
        raise InputError(
            "encoding: 'published' has no swap check (neither have the published files); it needs a "
            "cell with no waypoint pair where a swap could end, or swaps: allow"
        )
    if encoding == "auto":
        return "joint" if joint_ok else "substep"
    return encoding


def render(task: Task, encoding: str = "auto") -> PddlFiles:
    """The task in an encoding: the choice and the names are checked at once, the texts rendered when read."""
    encoding = choose_encoding(task, encoding)
    for what, names in (("arms", [a.name for a in task.arms]), ("pieces", [p.name for p in task.parts])):
        for n, name in enumerate(names):
            if name in _RESERVED:
                raise InputError(f"{what}[{n}].name: '{name}' is a reserved PDDL word; choose another name")

    def problem() -> str:
        if encoding == "published":
            context = _published_context(task)
        else:
            context = _problem_context(task, encoding)
        return (
            environment()
            .get_template(f"{encoding}/problem.pddl.j2")
            .render(version=__version__, encoding=encoding, **context)
        )

    from pickplan.encodings.up_build import UP_BUILT, build_up_problem

    build_up = functools.partial(build_up_problem, task, encoding) if encoding in UP_BUILT else None
    domain = functools.partial(render_domain, encoding, task.mode, swap_ends(task))
    return PddlFiles(encoding, domain, problem, build_up)


TWO_ARMS = ("joint", "factored")  # a step as the first arm's action, then the second's

RELAY_KIND = "relay-"  # the joint and substep kinds of a relay: relay-drop-descend, ..., relay-pick-rise


def model_kind(kind: str) -> str:
    """The step model's kind of an encoding's arm kind: a drop at a relay waypoint is a drop, the
    pick there a pick (step_model.KINDS)."""
    return kind.removeprefix(RELAY_KIND)


def arm_decisions(encoding: str, action: str) -> list[tuple[str, str, list[str]]]:
    """(arm, kind, kind arguments) for each arm whose step a ground action decides, in arm order
    (none for a check or a commit). Kinds: move, stay, pick-descend, pick-close, pick-rise,
    drop-descend, drop-open, drop-rise, and those of a relay (model_kind); the arguments are the
    part first (pick/drop) and, last, the waypoint the arm is at when the step ends."""
    name, *args = action.strip("()").split()
    if encoding == "published":
        return _published_decisions(name, args)
    if encoding == "substep":
        if name.startswith(("check", "commit")):
            return []
        return [(args[2], name, args[3:])]  # (?s ?s2 ?arm ...)
    role, kind = name.split("-", 1)
    if encoding == "factored" and role == "second" and kind != "escape":
        return [(args[0], kind, args[1:])]  # (?x ...): checked against the first arm's (at ...)
    if kind in ("move-past", "move-into"):
        return [(args[0], "move", args[2:])]  # (?x ?y ?from ?to)
    if kind == "escape":
        return [(args[3], "move", [args[1], args[4]])]  # (?a ?wa ?wb ?x ?to)
    if role == "first":
        return [(args[0], kind, args[1:])]  # (?x ...)
    return [(args[2], kind, args[3:])]  # (?a ?wa ?x ...)


def swap_ends(task: Task) -> bool:
    """Whether two arms could end a step at a pair of waypoints by a swap the scene forbids: only
    then has a domain the actions that keep them from it (and their negative preconditions)."""
    return any(m.any() for m in task.clear_unless_swap.values())


def render_domain(encoding: str, mode: int | None = None, swaps: bool = True) -> str:
    """The domain alone, as checked in under domains/. It depends on no task but whether swaps
    must be kept from pairs where they could end (swap_ends: domain.pddl, else
    domain_no_swaps.pddl); the published encoding has one domain per navigation mode (its action
    schemas are the mode's moves) and no swap check."""
    template = environment().get_template(f"{encoding}/domain.pddl.j2")
    if encoding != "published":
        return template.render(version=__version__, swaps=swaps)
    if mode not in MOVES_BY_MODE:
        raise InputError(f"mode: the published encoding has a domain per navigation mode 1-4, not {mode}")
    kinds = published_kinds(mode)
    return template.render(
        version=__version__,
        mode=mode,
        kinds=kinds,
        table_z=TABLE_Z,
        pairs=[(k1, k2) for k1 in kinds for k2 in kinds if (k1.kind, k2.kind) != ("stay", "stay")],
    )


def reference_domains() -> dict[str, str]:
    """Relative path under domains/ -> text, for every encoding (`pickplan domains`)."""
    files = {}
    for encoding in ENCODINGS:
        if encoding == "published":
            files.update({f"published/domain_mode{m}.pddl": render_domain(encoding, m) for m in MOVES_BY_MODE})
        else:
            files[f"{encoding}/domain.pddl"] = render_domain(encoding)
            files[f"{encoding}/domain_no_swaps.pddl"] = render_domain(encoding, swaps=False)
    return files


# --- the published encoding ---------------------------------------------------------
# One action schema per pair of per-arm action kinds, positions as x, y, z objects,
# negated static collision and reachability facts (Mateu-Gomez et al. 2024), expressing
# pickplan's step model. A pick or a drop is one kind whose three phases step the arm's
# stage and the part's status objects together (pick-step / drop-step facts).
_WORDS = {(1, 1): "left", (1, -1): "right", (0, 1): "front", (0, -1): "back", (2, 1): "up", (2, -1): "down"}
_WORD_ORDER = (1, 0, 2)  # as published: left-back-up, back-down, right-down
AXES = "xyz"
ARM_STAGES = ("free", "picking-1", "picking-2", "loaded", "dropping-1", "dropping-2")
PART_STATUSES = ("lying", "picked-1", "picked-2", "carried", "dropped-1", "dropped-2", "placed")
_PHASES = ("pick-descend", "pick-close", "pick-rise", "drop-descend", "drop-open", "drop-rise")
TABLE_Z = "ztable"  # the z object of the table plane below the bottom layer (reachability only)


@dataclass(frozen=True)
class PublishedKind:
    """What one arm does in a step: a move in a direction, stay, or a pick or drop phase."""

    name: str
    kind: str  # move | stay | pick | drop
    delta: tuple[int, int, int] = (0, 0, 0)

    @property
    def changes(self) -> list[tuple[str, int]]:
        """(axis letter, +1/-1) for each coordinate a move changes."""
        return [(AXES[a], d) for a, d in enumerate(self.delta) if d]

    def params(self, n: int) -> list[tuple[str, str]]:
        """Arm n's parameters (name, type), in the order of the action's parameter list."""
        out = [(f"?{c}{n}", f"{c}pos") for c in AXES] + [(f"?{c}{n}n", f"{c}pos") for c, _ in self.changes]
        out.append((f"?g{n}", "arm-stage"))
        if self.kind in ("pick", "drop"):
            out += [(f"?g{n}n", "arm-stage"), (f"?p{n}", "part"), (f"?s{n}", "part-status"), (f"?s{n}n", "part-status")]
        return out

    def end(self, n: int) -> list[str]:
        """Arm n's x, y, z variables at the end of the step."""
        changed = {c for c, _ in self.changes}
        return [f"?{c}{n}n" if c in changed else f"?{c}{n}" for c in AXES]


def published_kinds(mode: int) -> list[PublishedKind]:
    moves = [
        PublishedKind("-".join(_WORDS[(a, d[a])] for a in _WORD_ORDER if d[a]), "move", d) for d in MOVES_BY_MODE[mode]
    ]
    return [*moves, PublishedKind("stay", "stay"), PublishedKind("pick", "pick"), PublishedKind("drop", "drop")]


def _published_decisions(name: str, args: list[str]) -> list[tuple[str, str, list[str]]]:
    by_name = {k.name: k for k in published_kinds(4)}  # mode 4 has every mode's directions
    kinds = [by_name[n] for n in name.split("_")]  # "<first arm's kind>_<second arm's kind>"
    arms, rest = args[:2], args[2:]
    decisions = []
    for n, (arm, kind) in enumerate(zip(arms, kinds), start=1):
        values = dict(zip((p for p, _ in kind.params(n)), rest))
        rest = rest[len(kind.params(n)) :]
        cell = tuple(int(values[v][1:]) for v in kind.end(n))  # x3 -> 3
        waypoint = waypoint_name(cell)
        if kind.kind in ("move", "stay"):
            decisions.append((arm, kind.kind, [waypoint]))
        else:
            phase = _PHASES[PART_STATUSES.index(values[f"?s{n}"])]
            decisions.append((arm, phase, [values[f"?p{n}"], waypoint]))
    return decisions


def _published_context(task: Task) -> dict:
    grid = task.grid
    nx, ny, _ = grid.shape
    arm_names = [a.name for a in task.arms]
    coords = {
        "x": [f"x{i}" for i in range(nx)],
        "y": [f"y{j}" for j in range(ny)],
        "z": [f"z{k}" for k in range(task.layers)],
    }
    mm = {"x": grid.xs_mm, "y": grid.ys_mm, "z": grid.zs_mm}
    shape = (nx, ny, task.layers)
    travel = np.zeros(grid.shape, bool)
    travel[:, :, : task.layers] = True

    def position(cell) -> str:
        return " ".join(coords[c][v] for c, v in zip(AXES, cell))

    positions = np.array([position(np.unravel_index(f, shape)) for f in range(int(np.prod(shape)))], dtype=object)
    travel_flat = np.flatnonzero(travel.ravel())  # flat grid cell of each travel position, in order

    unreachable = []
    for a in task.arms:
        usable = a.usable[travel_flat]
        grip = a.grip.reshape(grid.shape)[:, :, 0]
        unreachable.append(
            {
                "arm": a.name,
                "travel": [f"(unreachable {a.name} {p})" for p in positions[~usable]],
                "table": [f"(unreachable {a.name} x{i} y{j} {TABLE_Z})" for i, j in np.argwhere(~grip)],
            }
        )
    ((ia, ib),) = task.arm_pairs()
    a, b = arm_names[ia], arm_names[ib]
    free = (task.clear[(ia, ib)] | task.clear_unless_swap[(ia, ib)])[np.ix_(travel_flat, travel_flat)]
    both = np.outer(task.arms[ia].usable[travel_flat], task.arms[ib].usable[travel_flat])
    rows, cols = np.nonzero(both & ~free)
    collisions = [f"(collision {a} {b} {pa} {pb})" for pa, pb in zip(positions[rows], positions[cols])]

    # Its pick makes the part's cell vacant in every phase, and its drop needs the place vacant in
    # every phase (and never takes it): an arm between two phases has its cell vacant.
    between = {t.start for t in task.arms if t.underway is not None}
    vacant = sorted({*task.initially_vacant_targets(), *between})

    def chain(pred: str, stages, statuses) -> list[str]:
        return [f"({pred} {g} {g2} {s} {s2})" for g, g2, s, s2 in zip(stages, stages[1:], statuses, statuses[1:])]

    return _header_context(task) | {
        "coords": coords,
        "coord_labels": {c: [f"{name} = {v:g}" for name, v in zip(coords[c], mm[c])] for c in AXES},
        "table_z": TABLE_Z,
        "table_z_mm": f"{grid.table_z_mm:g}",
        "increments": {
            c: [f"(inc {u} {v})" for u, v in zip(coords[c], coords[c][1:])]
            + [f"(dec {v} {u})" for u, v in zip(coords[c], coords[c][1:])]
            for c in AXES
        },
        "stages": ARM_STAGES,
        "statuses": PART_STATUSES,
        "pick_steps": chain("pick-step", ARM_STAGES[:4], PART_STATUSES[:4]),
        "drop_steps": chain("drop-step", (*ARM_STAGES[3:], ARM_STAGES[0]), PART_STATUSES[3:]),
        "travelling": [f"(travelling {g})" for g in (ARM_STAGES[0], ARM_STAGES[3])],
        "arm_starts": [
            {"facts": _published_arm_facts(t, position(t.start)), "words": _arm_words(task, t)} for t in task.arms
        ],
        "part_facts": [{"facts": _published_part_facts(task, p), "words": _part_words(task, p)} for p in task.parts],
        "vacant": [f"(vacant x{c[0]} y{c[1]})" for c in vacant],
        "goal_parts": [p.name for p in task.pending],
        "goal_parks": [f"(at {a.name} {position(a.park)})" for a in task.arms if a.park is not None],
        "unreachable": unreachable,
        "pair": {"a": a, "b": b, "collisions": collisions},
    }


def substep_cycle(arm_names: list[str]) -> list[tuple[str, str, tuple[str, ...]]]:
    """The sub-steps of one step, in order: (object name, kind, arms)."""
    cycle = [(f"choose-{a}", "chooser", (a,)) for a in arm_names]
    for i, a in enumerate(arm_names):
        for b in arm_names[i + 1 :]:
            cycle.append((f"check-{a}-{b}", "checker", (a, b)))
    cycle += [(f"commit-{a}", "committer", (a,)) for a in arm_names]
    return cycle


def _header_context(task: Task) -> dict:
    """What every encoding's problem header and objects need."""
    return {
        "name": "pickplan-task",
        "source": task.database.source,
        "mode": task.mode,
        "layers": task.layers,
        "min_distance_mm": f"{task.scene.min_distance_mm:g}",
        "swaps": task.scene.swaps,
        "arms": [a.name for a in task.arms],
        "parts": [p.name for p in task.parts],
    }


# --- the start state ----------------------------------------------------------------
# A part's pick and drop are 2 x PHASE_STEPS phases. At the start an arm and the part it has are
# some of them in: 0 (the arm empty), 1-2 (a pick under way), 3 (the part in its hand), 4-5 (a
# drop under way); a part that lies is 0 in, a part at its place all 6.
BETWEEN_PHASES = {1: "pick-descended", 2: "pick-closed", 4: "drop-descended", 5: "drop-opened"}  # joint, substep


def carried(arm: TaskArm) -> str | None:
    """The part the arm has at the start: the one it picks, holds or drops."""
    return arm.underway.part if arm.underway is not None else arm.holding


def owners(task: Task) -> dict[str, TaskArm]:
    """part -> the arm that has it at the start: in its hand, or picking it (that arm alone carries it)."""
    return {carried(a): a for a in task.arms if carried(a) is not None}


def phases_done(arm: TaskArm) -> int:
    """Phases of its part's pick and drop the arm has done at the start (0: empty)."""
    job = arm.underway
    if job is not None:
        return job.phase + (PHASE_STEPS if job.kind == "drop" else 0)
    return PHASE_STEPS if arm.holding is not None else 0


def part_phases_done(task: Task, part: TaskPart) -> int:
    """Phases of its pick and drop done at the start: its arm's, 0 where it lies, all where it is placed."""
    if part.delivered_at_start:
        return 2 * PHASE_STEPS
    owner = owners(task).get(part.name)
    return 0 if owner is None else phases_done(owner)


def _arm_facts(arm: TaskArm) -> str:
    """An arm at the start, in the joint and substep encodings."""
    done, name, part = phases_done(arm), arm.name, carried(arm)
    # between two phases it is not ready: its next step is the next phase
    facts = [
        f"(at {name} {waypoint_name(arm.start)})",
        f"({BETWEEN_PHASES[done]} {name} {part})" if done in BETWEEN_PHASES else f"(ready {name})",
    ]
    if done == 0:
        facts.append(f"(empty {name})")
    elif done >= PHASE_STEPS:
        facts.append(f"(holding {name} {part})")
    return " ".join(facts)


def _part_facts(task: Task, part: TaskPart) -> str:
    """A part at the start, in the joint and substep encodings: no (lying ...) once its pick has
    begun, no (source ...) once it is in a hand (it is never picked again)."""
    if part.delivered_at_start:
        return f"(delivered {part.name})"
    facts = [f"(lying {part.name})"] if part_phases_done(task, part) == 0 else []
    if part.pick is not None:
        facts.append(f"(source {part.name} {waypoint_name(part.pick)})")
    return " ".join([*facts, f"(target {part.name} {waypoint_name(part.place)})"])


def _published_arm_facts(arm: TaskArm, position: str) -> str:
    """An arm at the start, in the published encoding: its stage, and (holding ...) from the
    pick's first phase on, as the pick's phases leave it."""
    done = phases_done(arm)
    holding = f" (holding {arm.name} {carried(arm)})" if done else ""
    return f"(at {arm.name} {position}) (stage {arm.name} {ARM_STAGES[done]}){holding}"


def _published_part_facts(task: Task, part: TaskPart) -> str:
    source = "" if part.pick is None else f" (source {part.name} x{part.pick[0]} y{part.pick[1]})"
    status = PART_STATUSES[part_phases_done(task, part)]
    return f"(status {part.name} {status}){source} (target {part.name} x{part.place[0]} y{part.place[1]})"


def _arm_words(task: Task, arm: TaskArm) -> str:
    """An arm's start in words, for the comment of its line: where, and what it is doing."""
    where = _fmt_mm(task.grid.cell_mm(arm.start))
    job, words = arm.underway, []
    if job is not None:
        words.append(f"{arm.name}: {job.kind} of {job.part} under way, {job.phase} of {PHASE_STEPS} phases done")
    elif arm.holding is not None:
        words.append(f"{arm.name} holds {arm.holding}")
    if arm.stopped:
        words.append("out of service" + ("" if arm.park is not None else ", it stays"))
    if arm.park is not None:
        words.append(f"ends at its park {_fmt_mm(task.grid.cell_mm(arm.park))}")
    return "; ".join([where, *words])


def _part_words(task: Task, part: TaskPart) -> str:
    """A part's start in words: where it lies (or whose hand it is in) and its place."""
    place = f"place {_fmt_mm(task.grid.cell_mm(part.place)[:2])}"
    if part.delivered_at_start:
        return f"already at its {place}"
    owner = owners(task).get(part.name)
    if part.pick is None:
        return f"in {owner.name}'s hand, {place}{_route_words(part)}"
    picking = "" if owner is None else f", {owner.name} picking it"
    on_place = "".join(f", on {p.name}'s place" for p in task.pending if p.place == part.pick)
    return f"pick {_fmt_mm(task.grid.cell_mm(part.pick)[:2])}{on_place}{picking}, {place}{_route_words(part)}"


def _route_words(part: TaskPart) -> str:
    """The arms that may carry a part handed over, in turn, for its line's comment."""
    if not part.relayed:
        return ""
    return "; carried by " + " or ".join(" then ".join(route) for route in part.routes)


# --- relays --------------------------------------------------------------------------
def hand_overs(task: Task) -> list[tuple[str, str, str]]:
    """(part, giver, taker): two arms one after the other in a route of a part still to deliver."""
    return sorted({(p.name, r[n], r[n + 1]) for p in task.pending for r in p.routes for n in range(len(r) - 1)})


def relay_pairs(task: Task) -> dict[tuple[str, str], np.ndarray]:
    """(giver, taker) of some hand-over -> the flat relay cells where the giver may leave a part for the taker."""
    index = {a.name: n for n, a in enumerate(task.arms)}
    pairs = sorted({(g, t) for _, g, t in hand_overs(task)})
    return {(g, t): task.relays_between(index[g], index[t]) for g, t in pairs}


def _relay_context(task: Task) -> dict:
    pairs = relay_pairs(task)
    cells = sorted({int(c) for relays in pairs.values() for c in relays})
    return {
        "hands_over": [f"(hands-over {p} {g} {t})" for p, g, t in hand_overs(task)],
        "receivers": [f"(may-receive {t} {p})" for t, p in sorted({(t, p) for p, _, t in hand_overs(task)})],
        "relays": [
            {"giver": g, "taker": t, "facts": [f"(relay {g} {t} {waypoint_name(task.grid.cell(c))})" for c in relays]}
            for (g, t), relays in pairs.items()
        ],
        "relay_vacant": [f"(vacant {waypoint_name(task.grid.cell(c))})" for c in cells],
    }


def _fmt_mm(values) -> str:
    return "(" + ", ".join(f"{v:g}" for v in values) + ")"


def _problem_context(task: Task, encoding: str) -> dict:
    grid = task.grid
    with_cycle = encoding == "substep"
    names = np.array([waypoint_name(grid.cell(f)) for f in range(grid.n_cells)], dtype=object)
    used = task.used_cells()
    occupied = np.zeros(grid.n_cells, bool)  # the waypoint objects: a move between others is no fact
    occupied[used] = True
    arm_names = [a.name for a in task.arms]
    cycle = substep_cycle(arm_names)
    cycle_facts = []
    for n, (obj, kind, arms) in enumerate(cycle):
        successor = cycle[(n + 1) % len(cycle)][0]
        cycle_facts.append(f"({kind} {obj} {' '.join(arms)}) (then {obj} {successor})")

    def pair_facts(pred: str, a: str, b: str, matrix: np.ndarray) -> list[str]:
        rows, cols = np.nonzero(matrix)
        return [f"({pred} {a} {wa} {b} {wb})" for wa, wb in zip(names[rows], names[cols])]

    pairs = []
    for ia, ib in task.arm_pairs():
        a, b = arm_names[ia], arm_names[ib]
        if encoding == "factored":  # the colliding pairs, which the second arm's actions exclude
            usable = np.outer(task.arms[ia].usable, task.arms[ib].usable)
            pair = {"a": a, "b": b, "collide": pair_facts("collides", a, b, usable & ~task.free(ia, ib))}
        elif with_cycle:  # substep: the swap rule is checked per pair of arms
            pair = {
                "a": a,
                "b": b,
                "free": pair_facts("clear", a, b, task.clear[(ia, ib)]),
                "swap_ends": pair_facts("clear-unless-swap", a, b, task.clear_unless_swap[(ia, ib)]),
            }
        else:  # joint: by the swap guards below
            pair = {"a": a, "b": b, "free": pair_facts("clear", a, b, task.free(ia, ib))}
        pairs.append(pair)
    guards = []
    if not with_cycle:
        a, b = arm_names
        for frm, to, away in task.swap_guards():
            guards.append(
                {
                    "move": f"(swap-move {a} {names[frm]} {names[to]})",
                    "escapes": [f"(escape {a} {names[to]} {names[frm]} {b} {names[w]})" for w in away],
                }
            )

    return _header_context(task) | {
        "substeps": [c[0] for c in cycle],
        "cycle": cycle_facts,
        "waypoints": [{"name": names[f], "label": f"{names[f]} = {_fmt_mm(grid.cell_mm(grid.cell(f)))}"} for f in used],
        "arm_starts": [{"facts": _arm_facts(a), "words": _arm_words(task, a)} for a in task.arms],
        "part_facts": [{"facts": _part_facts(task, p), "words": _part_words(task, p)} for p in task.parts],
        "vacant": [waypoint_name(c) for c in task.initially_vacant_targets()],
        "goal_parts": [p.name for p in task.pending],
        "goal_parks": [f"(at {a.name} {waypoint_name(a.park)})" for a in task.arms if a.park is not None],
        "neighbours": [f"(neighbour {names[a]} {names[b]})" for a, b in task.moves if occupied[a] and occupied[b]],
        "reach": [
            {
                "arm": a.name,
                "reachable": [f"(reachable {a.name} {names[f]})" for f in np.flatnonzero(a.usable)],
                "grip": [f"(can-grip {a.name} {names[f]})" for f in np.flatnonzero(a.grip & a.usable)],
            }
            for a in task.arms
        ],
        "pairs": pairs,
        "swap_guards": guards,
        **_relay_context(task),
    }
