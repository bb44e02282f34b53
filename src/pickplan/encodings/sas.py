"""pickplan's own grounding of the "joint" encoding, written as a Fast Downward
finite-domain (SAS) task so that the planner skips its Python translator.

pickplan knows the reachable ground actions exactly (every move, every
collision-free pair) and numpy enumerates them in milliseconds, where the
translator needs tens of seconds in modes 3-4. The task is the same as the
rendered PDDL (templates/joint/domain.pddl.j2): the same states and plans, its
facts grouped into finite-domain variables the way the translator groups mutex
facts, and facts that others imply folded into them:

    turn            first | second              (first-turn) / (second-turn)
    pos[arm]        one value per usable cell   (at arm w); the first arm's value
                                                 during a step is its (next arm w)
    hand[arm]       empty | busy | holding p    (empty arm) / (holding arm p), p among the
                                                 parts this arm may pick, take over at a relay
                                                 cell, or has at the start
    stage[arm]      none | pick-descended | pick-closed | drop-descended | drop-opened
                    (ready arm) is stage none, and the part is implied: the arm stays at
                    the part's pick waypoint while picking (picks are distinct; at a relay
                    cell, the part left there for it) and holds it while dropping (at its
                    place or a relay cell). Two variables fewer per arm and a 5-valued stage
                    instead of 1 + 4 x parts values (SymK's time on one task swings about
                    3x either way with the variable order, which such choices change:
                    docs/performance.md).
    lying[part], delivered[part], vacant[target or relay waypoint]   yes | no
    left[part]      none | (may-pick arm part w)   a part that may be handed over: left at relay
                                                 waypoint w for that arm to pick
    carried[arm, part]   yes | no               an arm that may take a part over has had it in hand
    into            none | from w               (next-into first w' w): only when a swap is possible
    column, pillar  the first arm's X column and (X, Y) pillar (redundant with its pos; see
                    joint_sas: they let one operator stand for many)   collisions="areas" only
    blocked[w]      yes | no: the first arm's pos collides with second-arm waypoint w; derived
                    by rules (collisions="axioms") or set by the first arm's moves ("flags")
    progress        0 .. n: steps of its tour the second arm has done   with follow= only,
                    in place of the second arm's pos

Operator names are the PDDL ground actions (with grouped cells, a second-arm
operator names the first arm's column or pillar where the PDDL names a waypoint),
so plans decode the same way, and tests check that both routes give the same
optimal makespans. With collisions="axioms" the task is, operator for operator, the one Fast
Downward's translator makes of the "factored" encoding's PDDL (its second-arm operators name no
first-arm waypoint there; tests/test_factored.py). Both start from the scene's start state
(pickplan.encodings.pddl, "the start state"): the values of a part in a hand, a pick or drop under
way, parts already placed; an arm with a park ends there (its pos in the goal).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pickplan.encodings.pddl import BETWEEN_PHASES, carried, hand_overs, owners, phases_done, relay_pairs, waypoint_name
from pickplan.task.step_model import BUSY_KINDS, KINDS, PHASE_STEPS
from pickplan.task.task import Task, arm_moves


@dataclass
class _Var:
    name: str
    values: list[str]
    layer: int = -1


class _Builder:
    """Collects variables and operators and prints the SAS text (format version 3)."""

    def __init__(self):
        self.vars: list[_Var] = []
        self.ops: list[str] = []
        self.rules: list[str] = []

    def var(self, name: str, values: list[str], layer: int = -1) -> int:
        """layer >= 0: a derived variable (its value comes from the rules, its default is its init value)."""
        self.vars.append(_Var(name, values, layer))
        return len(self.vars) - 1

    def rule(self, conditions: list[tuple[int, int]], var: int, default: int, value: int) -> None:
        """The derived variable takes `value` (instead of `default`) in every state meeting the conditions."""
        self.rules.append(
            "\n".join(
                [
                    "begin_rule",
                    str(len(conditions)),
                    *(f"{v} {x}" for v, x in conditions),
                    f"{var} {default} {value}",
                    "end_rule",
                ]
            )
        )

    def op(self, name: str, prevail: list[tuple[int, int]], effects: list[tuple[int, int, int]]) -> None:
        """effects: (var, value before or -1 for any, value after)."""
        lines = ["begin_operator", name, str(len(prevail))]
        lines += [f"{v} {x}" for v, x in prevail]
        lines.append(str(len(effects)))
        lines += [f"0 {v} {pre} {post}" for v, pre, post in effects]
        lines += ["1", "end_operator"]
        self.ops.append("\n".join(lines))

    def text(self, init: list[int], goal: list[tuple[int, int]], mutexes: list[list[tuple[int, int]]]) -> str:
        out = ["begin_version", "3", "end_version", "begin_metric", "0", "end_metric", str(len(self.vars))]
        for v in self.vars:
            out += ["begin_variable", v.name, str(v.layer), str(len(v.values)), *v.values, "end_variable"]
        out.append(str(len(mutexes)))
        for group in mutexes:
            out += ["begin_mutex_group", str(len(group)), *(f"{v} {x}" for v, x in group), "end_mutex_group"]
        out += ["begin_state", *map(str, init), "end_state"]
        out += ["begin_goal", str(len(goal)), *(f"{v} {x}" for v, x in goal), "end_goal"]
        out += [str(len(self.ops)), *self.ops, str(len(self.rules)), *self.rules]
        return "\n".join(out) + "\n"


@dataclass(frozen=True)
class SasTask:
    text: str  # Fast Downward's SAS format, version 3
    n_operators: int
    # Per arm, the variables of its own work, a pattern whose database gives the steps that arm
    # needs at least, whatever the other does (configuration fd:arm-pdbs): turn, its position,
    # hand, stage and delivered of the parts only it delivers (arms without such parts: none);
    # an arm tied to a tour: turn and its progress.
    arm_patterns: tuple[tuple[int, ...], ...] = ()


COLLISION_FORMS = ("axioms", "areas", "waypoints", "flags")


COST_PER_STEP = 2  # every operator costs 1, and a step is one operator per arm: a plan of s steps costs 2s


PATTERN_MAX_SIZE = 1_000_000  # abstract states of one arm pattern: built in well under a second


STAGES = tuple(BETWEEN_PHASES.values())
PHASE_KINDS = tuple(kind for kind in KINDS if kind not in ("move", "stay"))  # a pick's phases, then a drop's


FollowStep = tuple[str, "str | None", int]  # (PDDL action kind, part or None, flat cell after the step)


def joint_sas(
    task: Task,
    collisions: str = "axioms",
    follow: list[FollowStep] | None = None,
    pickers: dict[str, int] | None = None,
) -> SasTask:
    """The SAS task equivalent to the joint encoding's rendered PDDL for this task.
    `collisions` says how a second-arm operator knows that it ends clear of the first arm:
    - "waypoints": one operator per first-arm waypoint it may end beside, as the PDDL
      declares it: the translator's ground actions plus the few it proves unreachable
      (tests compare them on the published database, which has no swap guards; the
      guards' (not (at ...)) is split per value here as there);
    - "areas": those operators merged per column or pillar of the grid (names give the
      area instead of a waypoint: plans decode the same way, as decoding reads only the
      acting arm's arguments);
    - "axioms": one operator, whose precondition is a derived variable (blocked t) that
      rules set from the first arm's waypoint (names say "clear"). Symbolic search
      (SymK) and the FF/landmark heuristics handle axioms well; explicit-state search
      pays an axiom evaluation per state, and pattern databases do not take axioms;
    - "flags": the same (blocked t) as plain variables, which every first-arm move sets
      where it changes them: as few operators as with axioms, no axioms, a few bytes more
      per state.
    `follow`, if given, ties the second arm to those steps, in order, with waits where it
    may wait (not between the phases of a pick or drop): its position variable becomes the
    number of steps done, and the first arm plans around it (tests/reference/around_astar.py:
    the reference for prioritized planning's searches around a tour). Not with swap guards.
    The second arm's tour starts from its start state: with the phases left of a pick or drop
    under way, if it has one.
    `pickers`, if given, names for every part the only arm (index) that may pick it: the
    task of one allocation of the parts to the arms (allocation-fd,
    pickplan.planners.allocation.fast_downward). Not with `follow`.
    The task starts from the scene's start state: a part in an arm's hand, or being picked, is
    that arm's alone (`pickers` giving it to the other arm leaves the task without a plan), and
    only the phases left of a pick or drop under way are ground, as the translator leaves them."""
    assert len(task.arms) == 2, "the joint encoding has two arms"
    assert follow is None or pickers is None, "follow and pickers together"
    if collisions not in COLLISION_FORMS:
        raise ValueError(f"collisions: '{collisions}' is none of {', '.join(COLLISION_FORMS)}")
    if task.relays and (follow is not None or pickers is not None):
        raise ValueError("follow, pickers: an arm's tour or an allocation takes no part handed over between the arms")
    grid = task.grid
    first, second = task.arms
    part_names = [p.name for p in task.parts]
    b = _Builder()
    # Value names follow the translator's "Atom pred(args)" form: FD's landmark code parses them.
    turn = b.var("turn", ["Atom first-turn()", "Atom second-turn()"])
    names = [waypoint_name(cell) for cell in zip(*np.unravel_index(np.arange(grid.n_cells), grid.shape))]
    followed = frozenset(part for _, part, _ in follow or [] if part is not None)
    others = [frozenset(p for p, n in (pickers or {}).items() if n != own) for own in range(2)]
    skips = {first.name: followed | others[0], second.name: others[1]}  # parts the arm never picks

    owner = {p: arm.name for p, arm in owners(task).items()}

    def may_pick(arm, part) -> bool:  # as in the PDDL: any arm that can grip at the part, or the arm that has it
        if part.name in owner:
            return owner[part.name] == arm.name
        pick = grid.flat(part.pick)
        return not part.delivered_at_start and arm.grip[pick] and arm.usable[pick] and part.name not in skips[arm.name]

    # Relays: per arm, the parts it may take over (part -> relay cells) and leave for the other arm
    # (part -> (taker, relay cells)), from the hand-overs of the parts' routes.
    pairs = relay_pairs(task)
    takes = {arm.name: {p: pairs[(g, t)] for p, g, t in hand_overs(task) if t == arm.name} for arm in task.arms}
    leaves = {arm.name: {p: (t, pairs[(g, t)]) for p, g, t in hand_overs(task) if g == arm.name} for arm in task.arms}

    def delivers(arm, part) -> bool:  # as in the PDDL: it may pick the part (or take it over) and grip at its place
        place = grid.flat(part.place)
        holds = may_pick(arm, part) or part.name in takes[arm.name]
        return holds and arm.grip[place] and arm.usable[place] and part.name not in skips[arm.name]

    held = {
        arm.name: [p.name for p in task.parts if may_pick(arm, p) or p.name in takes[arm.name]] for arm in task.arms
    }
    cells, pos, hand, stage = {}, {}, {}, {}
    for arm in task.arms:
        cells[arm.name] = np.flatnonzero(arm.usable)
        pos[arm.name] = (
            b.var(f"pos-{arm.name}", [f"Atom at({arm.name}, {names[c]})" for c in cells[arm.name]])
            if arm is first or follow is None
            else b.var(f"progress-{arm.name}", [f"Atom done-steps({arm.name}, {n})" for n in range(len(follow) + 1)])
        )
        hand[arm.name] = b.var(
            f"hand-{arm.name}",
            [f"Atom empty({arm.name})", "<none of those>", *(f"Atom holding({arm.name}, {p})" for p in held[arm.name])],
        )
        stage[arm.name] = b.var(f"stage-{arm.name}", ["<none of those>", *(f"Atom {s}({arm.name})" for s in STAGES)])
    lying = {p: b.var(f"lying-{p}", [f"Atom lying({p})", f"NegatedAtom lying({p})"]) for p in part_names}
    delivered = {
        p: b.var(f"delivered-{p}", [f"Atom delivered({p})", f"NegatedAtom delivered({p})"]) for p in part_names
    }
    targets = sorted({grid.flat(p.place) for p in task.pending})
    relay_cells = sorted({int(c) for relays in pairs.values() for c in relays})
    vacant = {
        w: b.var(f"vacant-{w}", [f"Atom vacant({names[w]})", f"NegatedAtom vacant({names[w]})"])
        for w in targets + relay_cells
    }
    # A part left at a relay cell: for whom, where (may-pick); an arm that may take a part over: whether it
    # has had it in hand (carried), which keeps it from being left for that arm again.
    left_at: dict[str, list[tuple[str, int]]] = {}
    for by_part in leaves.values():
        for p, (t, relays) in by_part.items():
            left_at.setdefault(p, []).extend((t, int(w)) for w in relays)
    left = {
        p: b.var(f"left-{p}", [*(f"Atom may-pick({t}, {p}, {names[w]})" for t, w in where), "<none of those>"])
        for p, where in left_at.items()
    }
    taken = [(t, p) for t in takes for p in takes[t]]
    carried_var = {
        (t, p): b.var(f"carried-{t}-{p}", [f"Atom carried({t}, {p})", f"NegatedAtom carried({t}, {p})"])
        for t, p in taken
    }
    YES, NO = 0, 1

    def left_value(part: str, taker: str, cell: int) -> int:
        return left_at[part].index((taker, cell))

    pos_value = {name: np.full(grid.n_cells, -1) for name in cells}  # flat cell -> the arm's pos value
    for name, usable in cells.items():
        pos_value[name][usable] = np.arange(len(usable))

    def cell_value(arm: str, flat: int) -> int:
        value = int(pos_value[arm][flat])
        assert value >= 0, "a cell the arm cannot use"
        return value

    def stage_value(done: int) -> int:  # the stage after `done` phases of a pick and drop
        return 1 + STAGES.index(BETWEEN_PHASES[done])

    def hold(arm: str, part: str) -> int:
        return 2 + held[arm].index(part)

    # Per arm, every way to spend a step: (pddl kind, pddl arguments, from cell, to cell, prevail, effects).
    def options(arm):
        name = arm.name
        for f, t in arm_moves(task.moves, arm):
            yield "move", [names[f], names[t]], f, t, [(stage[name], 0)], []
        for c in cells[name]:
            yield "stay", [names[c]], c, c, [(stage[name], 0)], []
        for part in task.parts:
            if may_pick(arm, part) or part.name in takes[name]:  # only an arm that could pick a part can drop it
                yield from phases(arm, part)
                yield from relay_phases(arm, part.name)

    descended, closed, dropping, opened = (stage_value(done) for done in BETWEEN_PHASES)

    def had(arm: str, part: str) -> list[tuple[int, int, int]]:
        """The effect of the arm's pick of the part on its carried value, where it has one."""
        return [(carried_var[(arm, part)], -1, YES)] if (arm, part) in carried_var else []

    def phases(arm, part):
        """The pick and drop phases of the part, in order, as options(): none the arm has done at the
        start (they never come again), no pick of a part in its hand, no drop where it cannot grip."""
        name, p = arm.name, part.name
        steps = {}  # kind -> (arguments, cell, prevail, effects)
        if part.pick is not None and may_pick(arm, part):
            pick, at = grid.flat(part.pick), [p, waypoint_name(part.pick)]
            # the pick frees the part's source waypoint, which may be another part's target
            freed = [(vacant[pick], -1, YES)] if pick in vacant else []
            steps["pick-descend"] = at, pick, [], [(hand[name], 0, 1), (lying[p], YES, NO), (stage[name], 0, descended)]
            steps["pick-close"] = at, pick, [], [(stage[name], descended, closed)]
            rise = [(stage[name], closed, 0), (hand[name], 1, hold(name, p)), *freed, *had(name, p)]
            steps["pick-rise"] = at, pick, [], rise
        if delivers(arm, part):
            place, at, holds = grid.flat(part.place), [p, waypoint_name(part.place)], [(hand[name], hold(name, p))]
            steps["drop-descend"] = at, place, holds, [(vacant[place], YES, NO), (stage[name], 0, dropping)]
            steps["drop-open"] = at, place, holds, [(stage[name], dropping, opened)]
            delivering = [(stage[name], opened, 0), (hand[name], hold(name, p), 0), (delivered[p], NO, YES)]
            steps["drop-rise"] = at, place, [], delivering
        done = phases_done(arm) if owner.get(p) == name else 0
        for kind in PHASE_KINDS[done:]:
            if kind in steps:
                args, cell, prevail, effects = steps[kind]
                yield kind, args, cell, cell, prevail, effects

    def relay_phases(arm, p: str):
        """The phases of leaving the part at a relay cell for the other arm and of taking it over there
        (never under way at the start: a pick or drop under way is at the part's own cells)."""
        name, holds = arm.name, [(hand[arm.name], hold(arm.name, p))]
        steps = []  # (kind, arguments, cell, prevail, effects)
        if p in leaves[name]:
            taker, relays = leaves[name][p]
            fresh = [(carried_var[(taker, p)], NO)]  # not left for an arm that has had it in hand
            for w in relays:
                args = [p, taker, names[w]]
                leaving = [
                    (stage[name], opened, 0),
                    (hand[name], hold(name, p), 0),
                    (left[p], -1, left_value(p, taker, w)),
                ]
                steps += [
                    ("relay-drop-descend", args, w, holds + fresh, [(vacant[w], YES, NO), (stage[name], 0, dropping)]),
                    ("relay-drop-open", args, w, holds, [(stage[name], dropping, opened)]),
                    ("relay-drop-rise", args, w, fresh, leaving),
                ]
        for w in takes[name].get(p, ()):
            args, here = [p, names[w]], left_value(p, name, w)
            taken = [(left[p], here, len(left_at[p])), (vacant[w], -1, YES), *had(name, p)]
            steps += [
                ("relay-pick-descend", args, w, [(left[p], here)], [(hand[name], 0, 1), (stage[name], 0, descended)]),
                ("relay-pick-close", args, w, [(left[p], here)], [(stage[name], descended, closed)]),
                ("relay-pick-rise", args, w, [], [(stage[name], closed, 0), (hand[name], 1, hold(name, p)), *taken]),
            ]
        for kind, args, cell, prevail, effects in steps:
            yield kind, args, cell, cell, prevail, effects

    a, x = first.name, second.name
    guards = task.swap_guards()
    if follow is not None and guards:
        raise ValueError("follow: the task has swap guards (swaps forbidden where the arms could swap)")
    swap_moves = {(f, t) for f, t, _ in guards}
    # After first-move-into, (next-into a w from) replaces (next a w): into = the move's origin.
    into = (
        b.var(f"into-{a}", ["<none of those>", *(f"Atom next-into({a}, {names[t]}, {names[f]})" for f, t, _ in guards)])
        if guards
        else None
    )
    plain = [(into, 0)] if guards else []
    # With grouped cells, two more variables follow the first arm's waypoint: its X column and
    # its (X, Y) pillar. A second-arm action that is clear of every cell of a column (or pillar)
    # the first arm can use then needs one operator with that column as its precondition
    # instead of one per waypoint: 3.4x fewer operators in mode 4 on the published database,
    # the same states and plans (operators that differ only in the declared waypoint, merged).
    areas = {}
    if collisions == "areas":
        ijk = np.array([grid.cell(c) for c in cells[a]])
        for kind, key in (("column", ijk[:, :1]), ("pillar", ijk[:, :2])):
            labels = sorted({tuple(k) for k in key})
            value_of = {k: n for n, k in enumerate(labels)}
            var = b.var(f"{kind}-{a}", [f"Atom in-{kind}({a}, {kind}-{'-'.join(map(str, k))})" for k in labels])
            areas[kind] = (var, np.array([value_of[tuple(k)] for k in key]), labels)

    free = task.free(0, 1)
    # With axioms, one derived variable per second-arm waypoint t says whether the first
    # arm's waypoint collides with t (a rule per colliding pair; colliding pairs are few),
    # and every second-arm action needs one operator: 10-40x fewer operators than areas.
    # With flags, the same variables are plain ones that the first arm's moves set.
    BLOCKED, CLEAR = 0, 1
    blocked = {}
    hits = {}  # second-arm waypoint -> the first arm's pos values that collide with it
    if collisions in ("axioms", "flags"):
        for t in cells[x]:
            hit = ~free[cells[a], t]
            if hit.any():
                name = names[t]
                blocked[t] = b.var(
                    f"blocked-{name}",
                    [f"Atom blocked({name})", f"NegatedAtom blocked({name})"],
                    layer=0 if collisions == "axioms" else -1,
                )
                hits[t] = hit
                if collisions == "axioms":
                    for c in np.flatnonzero(hit):
                        b.rule([(pos[a], int(c))], blocked[t], CLEAR, BLOCKED)
    flagged = list(blocked) if collisions == "flags" else []
    flag_hits = np.array([hits[t] for t in flagged]).reshape(len(flagged), len(cells[a]))

    def first_moved(f: int, t: int) -> list[tuple[int, int, int]]:
        """Effects of the first arm moving from f to t: its waypoint and the areas and flags it changes."""
        changed = [(pos[a], cell_value(a, f), cell_value(a, t))]
        for var, value, _ in areas.values():
            before, after = int(value[cell_value(a, f)]), int(value[cell_value(a, t)])
            if before != after:
                changed.append((var, before, after))
        before, after = flag_hits[:, cell_value(a, f)], flag_hits[:, cell_value(a, t)]
        for n in np.flatnonzero(before != after):
            changed.append((blocked[flagged[n]], BLOCKED if before[n] else CLEAR, BLOCKED if after[n] else CLEAR))
        return changed

    for kind, args, f, t, prevail, effects in options(first):
        if (f, t) in swap_moves:
            continue  # declared by first-move-past / first-move-into below
        moved = first_moved(f, t) if f != t else []
        stays = [] if f != t else [(pos[a], cell_value(a, f))]
        b.op(f"first-{kind} {a} {' '.join(args)}", stays + prevail, [(turn, 0, 1), *moved, *effects])
    for n, (f, t, away) in enumerate(guards):
        guarded = f"{a} {x} {names[f]} {names[t]}"
        moved = first_moved(f, t)
        for elsewhere in cells[x][cells[x] != t]:  # (not (at x to)): one operator per other value
            b.op(
                f"first-move-past {guarded}",
                [(pos[x], cell_value(x, elsewhere)), (stage[a], 0)],
                [(turn, 0, 1), *moved],
            )
        if task.arms[1].usable[t]:
            b.op(
                f"first-move-into {guarded}",
                [(pos[x], cell_value(x, t)), (stage[a], 0)],
                [(turn, 0, 1), *moved, (into, 0, 1 + n)],
            )
            for w in away:
                b.op(
                    f"second-escape {a} {names[t]} {names[f]} {x} {names[w]}",
                    [(pos[a], cell_value(a, t)), (stage[x], 0)],
                    [(turn, 1, 0), (into, 1 + n, 0), (pos[x], cell_value(x, t), cell_value(x, w))],
                )

    def free_areas(t: int):
        """(name, preconditions) covering the first-arm cells free beside second-arm cell t:
        whole columns, else whole pillars, else single waypoints."""
        ok = free[cells[a], t]
        left = ok.copy()
        for kind in areas:
            var, value, labels = areas[kind]
            for v in np.unique(value[left]):
                members = value == v
                if ok[members].all():
                    yield f"{kind}-{'-'.join(map(str, labels[v]))}", [(var, int(v))]
                    left &= ~members
        for c in np.flatnonzero(left):
            yield names[cells[a][c]], [(pos[a], int(c))]

    def free_waypoints(t: int):
        for wa in np.flatnonzero(free[:, t]):  # every first-arm waypoint this step may end beside
            yield names[wa], [(pos[a], cell_value(a, wa))]

    def clear_of_first(t: int):
        yield "clear", [(blocked[t], CLEAR)] if t in blocked else []  # no rule: t never collides

    def free_second():
        """The second arm's steps: (kind, arguments, cell after, preconditions, effects)."""
        for kind, args, f, t, prevail, effects in options(second):
            moved = [(pos[x], cell_value(x, f), cell_value(x, t))] if f != t else []
            stays = [] if f != t else [(pos[x], cell_value(x, f))]
            yield kind, args, t, [*stays, *prevail], [*moved, *effects]

    def following_second():
        """The same, along `follow`: step n needs n steps done; a wait after any step but a busy one
        (and at the start, unless a pick or drop is under way there)."""
        step_of = {
            (kind, f, t, args[0] if kind not in ("move", "stay") else None): (args, prevail, effects)
            for kind, args, f, t, prevail, effects in options(second)
        }
        along = [grid.flat(second.start), *(cell for _, _, cell in follow)]
        for n, (kind, part, _) in enumerate(follow):
            args, prevail, effects = step_of[(kind, along[n], along[n + 1], part)]
            yield kind, args, along[n + 1], prevail, [(pos[x], n, n + 1), *effects]
        busy = [phases_done(second) in BETWEEN_PHASES, *(kind in BUSY_KINDS for kind, _, _ in follow)]
        for n, cell in enumerate(along):  # busy[n]: between two phases after n steps
            if not busy[n]:
                args, prevail, effects = step_of[("stay", cell, cell, None)]
                yield "stay", args, cell, [(pos[x], n), *prevail], effects

    form = {"waypoints": free_waypoints, "areas": free_areas, "axioms": clear_of_first, "flags": clear_of_first}[
        collisions
    ]
    beside = functools.cache(lambda t: list(form(t)))  # many second-arm steps end at each waypoint
    for kind, args, t, prevail, effects in free_second() if follow is None else following_second():
        for where, clear in beside(t):
            b.op(
                f"second-{kind} {a} {where} {x} {' '.join(args)}", [*clear, *plain, *prevail], [(turn, 1, 0), *effects]
            )

    parked = [arm for arm in task.arms if arm.park is not None and (arm is first or follow is None)]
    vacant_at_start = {grid.flat(c) for c in task.initially_vacant_targets()}
    init = [0]
    for arm in task.arms:
        done, name = phases_done(arm), arm.name
        hand_value = 0 if done == 0 else 1 if done < PHASE_STEPS else hold(name, carried(arm))
        init += [
            cell_value(name, grid.flat(arm.start)) if arm is first or follow is None else 0,
            hand_value,
            stage_value(done) if done in BETWEEN_PHASES else 0,
        ]
    init += [NO if p.delivered_at_start or p.name in owner else YES for p in task.parts]
    init += [YES if p.delivered_at_start else NO for p in task.parts]
    init += [YES if w in vacant_at_start else NO for w in targets] + [YES] * len(relay_cells)
    init += [len(where) for where in left_at.values()]  # nothing left at a relay cell
    init += [NO] * len(carried_var)
    init += [0] if guards else []
    if areas:
        init += [int(value[cell_value(a, grid.flat(first.start))]) for _, value, _ in areas.values()]
    start = cell_value(a, grid.flat(first.start))
    init += [BLOCKED if collisions == "flags" and hits[t][start] else CLEAR for t in blocked]
    goal = [(turn, 0), *((delivered[p], YES) for p in part_names), *((hand[arm.name], 0) for arm in task.arms)]
    goal += [(pos[arm.name], cell_value(arm.name, grid.flat(arm.park))) for arm in parked]
    if follow is not None:  # implied by the parts delivered; said outright, it informs heuristics
        goal.append((pos[x], len(follow)))  # (a park of the tied arm is its tour's end)
    delivered_by = [{p.name for p in task.parts if delivers(arm, p)} for arm in task.arms]
    if follow is not None:
        delivered_by[1] = followed
    patterns = []
    for n, arm in enumerate(task.arms):
        if arm is second and follow is not None:
            patterns.append((turn, pos[x]))  # its tour's remaining steps
            continue
        pattern = [turn, pos[arm.name], hand[arm.name], stage[arm.name]]
        for p in part_names:
            size = np.prod([len(b.vars[v].values) for v in pattern], dtype=float)
            if p in delivered_by[n] - delivered_by[1 - n] and size * 2 <= PATTERN_MAX_SIZE:
                pattern.append(delivered[p])
        if len(pattern) > 4:
            patterns.append(tuple(pattern))

    # Facts of which at most one holds in any reachable state (the translator would find these
    # by invariant synthesis; SymK's backward search uses them to skip impossible states):
    # a part is lying, being picked, held (also while being dropped), left at a relay cell (until
    # the pick there ends) or delivered; a target is vacant, or the part that lay there is still
    # lying, or its own part is delivered; a relay cell is vacant or has a part left there.
    def left_values(p: str, at=None) -> list[tuple[int, int]]:
        return [(left[p], n) for n, (_, w) in enumerate(left_at.get(p, ())) if at in (None, w)]

    mutexes = [
        [
            (lying[p], YES),
            (delivered[p], YES),
            *((hand[arm], hold(arm, p)) for arm in hand if p in held[arm]),
            *left_values(p),
        ]
        for p in part_names
    ]
    mutexes += [[(vacant[w], YES), *(v for p in left_at for v in left_values(p, w))] for w in relay_cells]
    for w in targets:
        mutexes.append(
            [
                (vacant[w], YES),
                *((lying[p.name], YES) for p in task.parts if p.pick is not None and grid.flat(p.pick) == w),
                *((delivered[p.name], YES) for p in task.parts if grid.flat(p.place) == w),
            ]
        )
    return SasTask(b.text(init, goal, mutexes), len(b.ops), tuple(patterns))
