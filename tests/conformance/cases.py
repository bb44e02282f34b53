"""The step model's rules, each stated once, as small cases with hand-worked optima.

A case is a scene on a tiny synthetic cell (Bench), the rule of the step model it states
(RULES, the rules src/pickplan/task/step_model.py names), the least makespan worked out by
hand (`why` says how) or None where no plan exists, a hand-made plan of that makespan
(`witness`), and hand-made plans that break the rule (`violations`), each with the rule name
the validator must give (pickplan.ValidationError.rule) and the step where it must give it.

Plans are written per arm as programs, one token a step unless said otherwise:

    (i,j) or (i,j,k)   move to that waypoint (k = 0, the bottom layer, if left out)
    s                  stay
    P / D              a whole pick / drop: its 3 phases in 3 steps (descend, close/open, rise)
    p1 p2 p3 d1 d2 d3  a single phase of a pick / drop (to write broken ones)

A pick takes the part lying below the arm, a drop the part the arm holds. An arm not named
stays where it starts; a shorter program is padded with stays.

A case starts from any moment: `start` gives, per arm, what it has at the start, in the same
words:

    a                  part a is in the arm's hand (its pick is None in `parts`)
    p1 a / p2 a        a pick of a under way, its first 1 / 2 phases done (a lies below the arm)
    d1 a / d2 a        a drop of a under way, its first 1 / 2 phases done (a is in the arm's hand)

and the arm's program goes on from there: an arm with a pick or drop under way writes its
next phases first (p2 p3, d3).

A part may be handed over (`relays`, `relay_cells`, `no_relay_cells`: the scene's fields): a
D where the arm is not over the part's place leaves it there, and a P over it by the other arm
picks it up. `parks` gives an arm's park waypoint, `stopped` the arms out of service.

Grid cells are (i, j, k) as in the database: on a 1 x N bench the arms move along j. In
every bench, each pair of distinct waypoints is 100 mm apart unless `distances` says
otherwise, and min_distance_mm is 50 unless the case says otherwise. Swaps are forbidden
unless the case says otherwise; a case allows them where its optimum is one arm's own tour
(which no swap shortens), so that the published encoding, which has no swap check, applies.
"""

from __future__ import annotations

from dataclasses import dataclass

Cell = tuple[int, ...]  # (i, j) on the table, (i, j, k) for a waypoint
Program = tuple[tuple[str, str], ...]  # (arm, program) pairs

# The step model's rules (src/pickplan/task/step_model.py), in its own words.
RULES = {
    "move": "move: to a neighbouring waypoint the navigation mode allows (MOVES_BY_MODE), one it reaches",
    "phases": "a pick or drop takes PHASE_STEPS consecutive steps over the part's cell; "
    "an arm in the middle of one neither stays nor moves",
    "collision": "two arms never end a step at a waypoint pair whose distance is below min_distance_mm",
    "same waypoint": "two arms never end a step at the same waypoint (distance 0)",
    "swap": "where the scene forbids swaps, two arms never trade waypoints within one step",
    "place after pick": "a part is dropped at its place only once no other part lies there",
    "table reach": "a pick or drop happens at a table point the arm reaches (strict_table_reach)",
    "carrier": "the arm that drops a part is the arm that picked it, or the arm whose hand it is in at the start",
    "start": "a plan starts from the scene's moment: each arm where it starts, with the part in its hand and its "
    "pick or drop under way; each part where it lies, in a hand, or already at its place",
    "relay": "a part is handed over only as its routes allow (relays: needed, any, none): the arm holding it leaves it "
    "at a relay cell, where no part lies, for the next arm of its route, which alone picks it there",
    "park": "an arm with a park ends the plan at its park waypoint",
    "stopped": "a stopped arm picks and drops nothing, and without a park never moves",
}


@dataclass(frozen=True)
class Bench:
    """A synthetic cell (tests/conftest.py SyntheticDb): nx x ny waypoints per layer, nz layers,
    100 mm apart; the table point below each bottom waypoint is reachable where the waypoint is."""

    nx: int
    ny: int
    nz: int = 1
    reach_only: tuple[tuple[str, tuple[Cell, ...]], ...] = ()  # (arm, the only waypoints it reaches)
    table_off: tuple[tuple[str, tuple[Cell, ...]], ...] = ()  # (arm, (i, j) whose table point it cannot reach)
    distances: tuple[tuple[Cell, Cell, int], ...] = ()  # (right's waypoint, left's waypoint, mm)
    same_waypoint_mm: int = 0  # what the database says of two arms at the same waypoint


@dataclass(frozen=True)
class Violation:
    """A plan that breaks a rule: the validator names `rule` at `step` (and `arm`, if given)."""

    name: str
    program: Program
    rule: str
    step: int
    arm: str | None = None
    made_for: str | None = None  # the plan is written from this other case's start (on the same bench)


@dataclass(frozen=True)
class Case:
    name: str
    rule: str  # a key of RULES
    why: str  # how the optimum (or that there is none) follows from the rule
    bench: Bench
    mode: int
    arms: tuple[Cell, Cell]  # start waypoints of the right and the left arm
    parts: tuple[tuple[str, Cell | None, Cell], ...]  # (name, pick (i, j) or None in a hand, place (i, j))
    optimum: int | None  # the least makespan; None: no plan exists
    witness: Program | None = None  # a plan of `optimum` steps
    violations: tuple[Violation, ...] = ()
    rejects: str | None = None  # regular expression: pickplan rejects the scene on its face (InputError)
    swaps: str = "forbid"
    min_distance_mm: float = 50
    strict_table_reach: bool = False
    layers: int | None = None
    start: tuple[tuple[str, str], ...] = ()  # (arm, what it has at the start: see the top)
    relays: str = "needed"
    relay_cells: tuple[Cell, ...] | None = None  # (i, j) table cells
    no_relay_cells: tuple[Cell, ...] = ()
    parks: tuple[tuple[str, Cell], ...] = ()  # (arm, its park waypoint)
    stopped: tuple[str, ...] = ()  # the arms out of service

    def __post_init__(self):
        assert self.rule in RULES, self.rule
        assert (self.witness is None) == (self.optimum is None), f"{self.name}: a witness exactly where a plan exists"
        assert self.rejects is None or self.optimum is None, self.name
        in_hand = {self.arm_start(arm)[0] for arm, _ in self.start} - {None}
        assert in_hand == {name for name, pick, _ in self.parts if pick is None}, (
            f"{self.name}: a part in a hand has no pick"
        )

    def arm_start(self, arm: str) -> tuple[str | None, tuple[str, int, str] | None]:
        """(the part in the arm's hand, (action, phases done, part) of its pick or drop under way) at the start."""
        words = dict(self.start).get(arm, "").split()
        if len(words) == 2:
            kind, phase = {"p": "pick", "d": "drop"}[words[0][0]], int(words[0][1])
            assert phase in (1, 2), f"{self.name}: {words}"
            return (words[1] if kind == "drop" else None), (kind, phase, words[1])
        return (words[0] if words else None), None


def corridor(*js: int) -> tuple[Cell, ...]:
    """Bottom-layer waypoints (0, j, 0) of a 1 x N bench."""
    return tuple((0, j, 0) for j in js)


# ---------------------------------------------------------------------------------------------
# Benches shared by several cases

# 2 x 3, the left arm parked at (1, 2) (the only waypoint it reaches).
FLAT_2X3 = Bench(2, 3, reach_only=(("left", ((1, 2, 0),)),))

# 2 x 3 x 2: the right arm reaches the whole upper layer but, in the bottom layer, only (0, 0)
# and (1, 2), which no bottom-layer move joins; the left arm is parked at (1, 0, 0).
LAYERED = Bench(
    2,
    3,
    2,
    reach_only=(
        ("right", ((0, 0, 0), (1, 2, 0), *((i, j, 1) for i in range(2) for j in range(3)))),
        ("left", ((1, 0, 0),)),
    ),
)
LAYERED_WAY_UP = (("right", "P (0,0,1) (1,1,1) (1,2,1) (1,2,0) D"),)  # up, diagonal, planar, down


def parked_2x4(mm: int) -> Bench:
    """2 x 4, the left arm parked at (1, 3); the right arm above (0, 1) is `mm` from it."""
    return Bench(2, 4, reach_only=(("left", ((1, 3, 0),)),), distances=(((0, 1, 0), (1, 3, 0), mm),))


PARKED_2X4_STRAIGHT = (("right", "P (0,1) (0,2) D"),)
PARKED_2X4_AROUND = (("right", "P (1,0) (1,1) (1,2) (0,2) D"),)

# 1 x 4, the left arm parked at the far end (0, 3).
LONE_1X4 = Bench(1, 4, reach_only=(("left", corridor(3)),))

# 2 x 4, strict_table_reach: only the right arm reaches the table point at (0, 1), only the left
# arm the one at (0, 2).
SPLIT_TABLE_2X4 = Bench(2, 4, table_off=(("right", ((0, 2),)), ("left", ((0, 1),))))
SPLIT_TABLE_HAND_OVER = (("right", "(0,1) P (1,1) D (1,0)"), ("left", "s s s s s s s (1,2) (1,1) P (0,2) D"))

# 2 x 3: the right arm reaches columns j 0-1, the left arm j 1-2; (0, 1) and (1, 1) are the
# cells both grip.
OVERLAP_2X3 = Bench(
    2,
    3,
    reach_only=(
        ("right", ((0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0))),
        ("left", ((0, 1, 0), (0, 2, 0), (1, 1, 0), (1, 2, 0))),
    ),
)
OVERLAP_2X3_NEAR = (("right", "P (0,1) D (0,0)"), ("left", "s s s s s s s (0,1) P (0,2) D"))
OVERLAP_2X3_FAR = (("right", "P (1,0) (1,1) D (1,0)"), ("left", "s s s s s s s (1,2) (1,1) P (1,2) (0,2) D"))

# 2 x 10: the left arm reaches row 0; the right arm only (0, 0), (0, 1) and (1, 0), beside it.
LONG_2X10 = Bench(
    2, 10, reach_only=(("right", ((0, 0, 0), (0, 1, 0), (1, 0, 0))), ("left", tuple((0, j, 0) for j in range(10))))
)
LONG_2X10_HAND_OVER = (
    ("right", "P (0,1) D (0,0)"),
    ("left", "(0,8) (0,7) (0,6) (0,5) (0,4) (0,3) (0,2) (0,1) P (0,2) (0,3) (0,4) (0,5) (0,6) (0,7) (0,8) (0,9) D"),
)

# 1 x 4, the right arm at j 0-2, the left arm between j 2 and 3 (so that a broken plan's step
# where the right arm stays is no idle step).
PHASES_1X4 = Bench(1, 4, reach_only=(("right", corridor(0, 1, 2)), ("left", corridor(2, 3))))

CASES: tuple[Case, ...] = (
    # --- move: the navigation modes ------------------------------------------------------------
    Case(
        "mode-1-no-diagonal",
        "move",
        "pick at the start (3), two N/S/E/W moves to (1,1): mode 1 has no diagonal (2), drop (3)",
        FLAT_2X3,
        mode=1,
        arms=((0, 0, 0), (1, 2, 0)),
        parts=(("a", (0, 0), (1, 1)),),
        optimum=8,
        witness=(("right", "P (0,1) (1,1) D"),),
        violations=(Violation("diagonal", (("right", "P (1,1) D"),), "move", 4, "right"),),
    ),
    Case(
        "mode-2-diagonal",
        "move",
        "pick at the start (3), one diagonal move to (1,1) (1), drop (3)",
        FLAT_2X3,
        mode=2,
        arms=((0, 0, 0), (1, 2, 0)),
        parts=(("a", (0, 0), (1, 1)),),
        optimum=7,
        witness=(("right", "P (1,1) D"),),
        violations=(Violation("two-cell-jump", (("right", "P (0,2) (1,1) D"),), "move", 4, "right"),),
    ),
    Case(
        "mode-1-bottom-layer-only",
        "move",
        "mode 1 moves in the bottom layer only, where no move joins the right arm's start and the place",
        LAYERED,
        mode=1,
        arms=((0, 0, 0), (1, 0, 0)),
        parts=(("a", (0, 0), (1, 2)),),
        optimum=None,
        rejects=r"no arm can place a at",
        violations=(Violation("through-the-upper-layer", LAYERED_WAY_UP, "grid", 4, "right"),),
    ),
    Case(
        "mode-2-bottom-layer-only",
        "move",
        "mode 2 moves in the bottom layer only, where no move joins the right arm's start and the place",
        LAYERED,
        mode=2,
        arms=((0, 0, 0), (1, 0, 0)),
        parts=(("a", (0, 0), (1, 2)),),
        optimum=None,
        rejects=r"no arm can place a at",
        violations=(Violation("through-the-upper-layer", LAYERED_WAY_UP, "grid", 4, "right"),),
    ),
    Case(
        "mode-3-vertical",
        "move",
        "pick (3); straight up (0,0,1), diagonal (1,1,1) and on (1,2,1) in the upper layer, straight "
        "down (4): mode 3 has no move changing layer and column at once; drop (3)",
        LAYERED,
        mode=3,
        arms=((0, 0, 0), (1, 0, 0)),
        parts=(("a", (0, 0), (1, 2)),),
        optimum=10,
        witness=LAYERED_WAY_UP,
        violations=(
            Violation("space-diagonal", (("right", "P (1,1,1) (1,2,0) D"),), "move", 4, "right"),
            Violation("up-and-over", (("right", "P (0,1,1) (0,2,1) (1,2,1) (1,2,0) D"),), "move", 4, "right"),
        ),
    ),
    Case(
        "mode-4-space-diagonal",
        "move",
        "pick (3); (1,1,1) and (1,2,0), two moves along space diagonals (2); drop (3)",
        LAYERED,
        mode=4,
        arms=((0, 0, 0), (1, 0, 0)),
        parts=(("a", (0, 0), (1, 2)),),
        optimum=8,
        witness=(("right", "P (1,1,1) (1,2,0) D"),),
        violations=(Violation("two-cell-jump", (("right", "P (1,2,0) D"),), "move", 4, "right"),),
    ),
    # --- collision at the end of a step --------------------------------------------------------
    Case(
        "collision-at-the-threshold",
        "collision",
        "the right arm above (0,1) is exactly min_distance_mm from the left arm: free; pick (3), "
        "(0,1) (0,2) (2), drop (3)",
        parked_2x4(50),
        mode=1,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        optimum=8,
        witness=PARKED_2X4_STRAIGHT,
    ),
    Case(
        "collision-below-the-threshold",
        "collision",
        "the right arm above (0,1) is 1 mm too close to the left arm: pick (3), around by (1,0) (1,1) "
        "(1,2) (0,2) (4), drop (3)",
        parked_2x4(49),
        mode=1,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        optimum=10,
        witness=PARKED_2X4_AROUND,
        violations=(Violation("through-the-colliding-pair", PARKED_2X4_STRAIGHT, "collision", 4, "right/left"),),
    ),
    Case(
        "collision-at-the-pick",
        "collision",
        "the part lies below (0,1), which collides with the parked left arm: the right arm can never "
        "pick it, although the lower bound (8) knows nothing of that",
        parked_2x4(49),
        mode=1,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=None,
        violations=(Violation("pick-in-collision", (("right", "(0,1) P (0,2) D"),), "collision", 1, "right/left"),),
    ),
    # --- same waypoint, distance 0 -------------------------------------------------------------
    Case(
        "same-waypoint",
        "same waypoint",
        "the place is the parked left arm's waypoint, and two arms never share one, whatever the "
        "database says of the pair (here 100 mm)",
        Bench(1, 3, reach_only=(("left", corridor(2)),), same_waypoint_mm=100),
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        optimum=None,
        violations=(
            Violation("drop-under-the-other-arm", (("right", "P (0,1) (0,2) D"),), "collision", 5, "right/left"),
        ),
    ),
    Case(
        "follow-into-a-vacated-waypoint",
        "same waypoint",
        "right reaches j 0-2, left j 1-3, so only right delivers a (to j 0) and only left b (to j 3), "
        "and right is at j 2 only while left is at j 3. Left picks b (3) and goes to j 3 (2) while "
        "right follows it into each waypoint it leaves, in the same step (2); left drops b while right "
        "picks a (3); right goes to j 0 (2) and drops a (3): 13 (an arm that waited for a waypoint to "
        "be vacated first: 14)",
        Bench(1, 4, reach_only=(("right", corridor(0, 1, 2)), ("left", corridor(1, 2, 3)))),
        mode=1,
        arms=((0, 0, 0), (0, 1, 0)),
        parts=(("a", (0, 2), (0, 0)), ("b", (0, 1), (0, 3))),
        optimum=13,
        witness=(("right", "s s s (0,1) (0,2) P (0,1) (0,0) D"), ("left", "P (0,2) (0,3) D")),
        violations=(
            Violation(
                "onto-the-picking-arm",
                (("right", "s s (0,1) s (0,2) P (0,1) (0,0) D"), ("left", "P (0,2) (0,3) D")),
                "collision",
                3,
                "right/left",
            ),
        ),
    ),
    Case(
        "distance-zero",
        "same waypoint",
        "min_distance_mm 0, but the right arm above (0,1) is at distance 0 from the left arm, which "
        "always collides: pick (3), around (4), drop (3)",
        parked_2x4(0),
        mode=1,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        optimum=10,
        min_distance_mm=0,
        witness=PARKED_2X4_AROUND,
        violations=(Violation("through-distance-zero", PARKED_2X4_STRAIGHT, "collision", 4, "right/left"),),
    ),
    # --- swaps -----------------------------------------------------------------------------------
    Case(
        "swap-forbidden",
        "swap",
        "in a 1 x 4 corridor the arms cannot pass each other, so a (to j 3) is left's and b (to j 0) "
        "right's; left picks a (j 1) only while right is at j 0, right picks b (j 2) only while left "
        "is at j 3, so one pick waits for the other arm's carry. Right steps back as left steps onto "
        "a (1); left picks a (3); both move up twice (2); left drops a while right picks b (3); right "
        "goes down twice (2) and drops b (3): 14, and as many the other way round",
        Bench(1, 4),
        mode=1,
        arms=((0, 1, 0), (0, 2, 0)),
        parts=(("a", (0, 1), (0, 3)), ("b", (0, 2), (0, 0))),
        optimum=14,
        witness=(("right", "(0,0) s s s (0,1) (0,2) P (0,1) (0,0) D"), ("left", "(0,1) P (0,2) (0,3) D")),
        violations=(
            Violation(
                "swap",
                (("right", "P (0,2) (0,3) D"), ("left", "P (0,1) (0,0) D")),
                "swap",
                4,
                "right/left",
            ),
        ),
    ),
    Case(
        "swap-allowed",
        "swap",
        "both pick where they stand (3), trade waypoints in one step and move on (2), drop (3)",
        Bench(1, 4),
        mode=1,
        arms=((0, 1, 0), (0, 2, 0)),
        parts=(("a", (0, 1), (0, 3)), ("b", (0, 2), (0, 0))),
        optimum=8,
        swaps="allow",
        witness=(("right", "P (0,2) (0,3) D"), ("left", "P (0,1) (0,0) D")),
    ),
    Case(
        "swap-forbidden-unsolvable",
        "swap",
        "in a 1 x 3 corridor without swaps the right arm stays below the left one: a (j 0 -> 2) can be "
        "dropped only by left and picked only by right",
        Bench(1, 3),
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)), ("b", (0, 2), (0, 0))),
        optimum=None,
        violations=(
            Violation(
                "swap",
                (("right", "P (0,1) (0,2) D"), ("left", "P s (0,1) (0,0) D")),
                "swap",
                5,
                "right/left",
            ),
        ),
    ),
    # --- pick and drop phases ------------------------------------------------------------------
    Case(
        "pick-and-drop-phases",
        "phases",
        "pick at the start (3 steps, in place), one move (1), drop (3 steps, in place)",
        PHASES_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 0), (0, 1)),),
        optimum=7,
        witness=(("right", "P (0,1) D"),),
        violations=(
            Violation("phase-skipped", (("right", "p1 p3 (0,1) D"),), "phase-order", 2, "right"),
            Violation("phases-reversed", (("right", "p1 p3 p2 (0,1) D"),), "phase-order", 2, "right"),
            Violation(
                "stay-mid-pick", (("right", "p1 s p2 p3 (0,1) D"), ("left", "s (0,2)")), "phase-order", 2, "right"
            ),
            Violation("move-mid-pick", (("right", "p1 (0,1) p2 p3 D"),), "phase-order", 2, "right"),
            Violation(
                "stay-mid-drop",
                (("right", "P (0,1) d1 d2 s d3"), ("left", "s s s s s s (0,2)")),
                "phase-order",
                7,
                "right",
            ),
            Violation("move-mid-drop", (("right", "P (0,1) d1 (0,0) d2 d3"),), "phase-order", 6, "right"),
            Violation("drop-unfinished", (("right", "P (0,1) d1 d2"),), "goal", 6, "right"),
            Violation(
                "plan-for-a-pick-under-way",
                (("right", "p2 p3 (0,1) D"),),
                "start",
                0,
                "right",
                made_for="pick-under-way-finishes-first",
            ),
        ),
    ),
    Case(
        "pick-under-way-finishes-first",
        "phases",
        "the right arm starts with the pick of a under way, its phase 1 done: phases 2 and 3 (2), "
        "one move (1), drop (3)",
        PHASES_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 0), (0, 1)),),
        start=(("right", "p1 a"),),
        optimum=6,
        witness=(("right", "p2 p3 (0,1) D"),),
        violations=(
            Violation("move-before-the-pick-ends", (("right", "(0,1) p2 p3 D"),), "phase-order", 1, "right"),
            Violation(
                "stay-before-the-pick-ends",
                (("right", "s p2 p3 (0,1) D"), ("left", "(0,2)")),
                "phase-order",
                1,
                "right",
            ),
            Violation("pick-begun-again", (("right", "P (0,1) D"),), "phase-order", 1, "right"),
            Violation("pick-phase-skipped", (("right", "p3 (0,1) D"),), "phase-order", 1, "right"),
            Violation(
                "plan-for-empty-hands", (("right", "P (0,1) D"),), "start", 0, "right", made_for="pick-and-drop-phases"
            ),
        ),
    ),
    Case(
        "drop-under-way-finishes",
        "phases",
        "the right arm starts with the drop of a at its place under way, 2 of its 3 phases done: phase 3 (1)",
        LONE_1X4,
        mode=1,
        arms=((0, 1, 0), (0, 3, 0)),
        parts=(("a", None, (0, 1)),),
        start=(("right", "d2 a"),),
        optimum=1,
        witness=(("right", "d3"),),
        violations=(
            Violation("drop-begun-again", (("right", "D"),), "phase-order", 1, "right"),
            Violation("move-before-the-drop-ends", (("right", "(0,0)"),), "phase-order", 1, "right"),
            Violation("drop-left-unfinished", (), "goal", 0, "right"),
        ),
    ),
    Case(
        "drop-under-way-then-out-of-the-way",
        "phases",
        "the right arm finishes its drop of a at (0,1) (2), then steps aside to (1,1) (step 3); the left "
        "arm picks b where it stands (3), goes through (0,1) to (0,2) (2) and drops it (3): 8, its own "
        "tour (around by (1,0) (1,1) (1,2): 10)",
        Bench(2, 3),
        mode=1,
        arms=((0, 1, 0), (0, 0, 0)),
        parts=(("a", None, (0, 1)), ("b", (0, 0), (0, 2))),
        start=(("right", "d1 a"),),
        optimum=8,
        witness=(("right", "d2 d3 (1,1)"), ("left", "P (0,1) (0,2) D")),
        violations=(
            Violation(
                "through-the-dropping-arm",
                (("right", "d2 d3"), ("left", "P (0,1) (0,2) D")),
                "collision",
                4,
                "right/left",
            ),
            Violation(
                "aside-before-the-drop-ends",
                (("right", "d2 (1,1) d3"), ("left", "P (0,1) (0,2) D")),
                "phase-order",
                2,
                "right",
            ),
        ),
    ),
    # --- placing where a part lies -------------------------------------------------------------
    Case(
        "place-where-a-part-lies",
        "place after pick",
        "a goes where b lies, so the right arm (the only one at work) delivers b first: (0,1) (1), "
        "pick b (3), (0,2) (1), drop b (3), back (2), pick a (3), (0,1) (1), drop a (3): 17 (a first, "
        "dropped onto b: 14)",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 0), (0, 1)), ("b", (0, 1), (0, 2))),
        optimum=17,
        witness=(("right", "(0,1) P (0,2) D (0,1) (0,0) P (0,1) D"),),
        violations=(Violation("drop-onto-a-lying-part", (("right", "P (0,1) D P (0,2) D"),), "drop", 5, "right"),),
    ),
    Case(
        "place-where-a-part-lay",
        "place after pick",
        "right reaches j 0-2, left j 2-4; a goes to j 2, where b lies. Left: two moves, pick b (steps "
        "3-5), away (6-7), drop (8-10); right picks a (1-3), moves (4), waits (5), steps onto j 2 as "
        "left leaves it (6), drops a (7-9): 10, left's own tour",
        Bench(1, 5, reach_only=(("right", corridor(0, 1, 2)), ("left", corridor(2, 3, 4)))),
        mode=1,
        arms=((0, 0, 0), (0, 4, 0)),
        parts=(("a", (0, 0), (0, 2)), ("b", (0, 2), (0, 4))),
        optimum=10,
        witness=(("right", "P (0,1) s (0,2) D"), ("left", "(0,3) (0,2) P (0,3) (0,4) D")),
    ),
    Case(
        "place-where-the-other-arms-part-lies",
        "place after pick",
        "right reaches j 0-2, left j 2-5. Right delivers a (j 0 -> 2, where left's b lies), then d (j 1 "
        "-> 0, where a lay): 16 alone. Left alone: e (j 3 -> 4) then b (j 2 -> 5) in 18, b first in "
        "19. With e first, b's pick ends at step 12 at the earliest, and right's drop of a waits for "
        "it: right ends at step 24. So left takes b first: 19 (dropping a onto b before its pick: 18)",
        Bench(1, 6, reach_only=(("right", corridor(0, 1, 2)), ("left", corridor(2, 3, 4, 5)))),
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 0), (0, 2)), ("d", (0, 1), (0, 0)), ("b", (0, 2), (0, 5)), ("e", (0, 3), (0, 4))),
        optimum=19,
        witness=(
            ("right", "P (0,1) (0,2) D (0,1) P (0,0) D"),
            ("left", "(0,2) P (0,3) (0,4) (0,5) D (0,4) (0,3) P (0,4) D"),
        ),
        violations=(
            Violation(
                "drop-onto-the-other-arms-part",
                (("right", "P (0,1) (0,2) D (0,1) P (0,0) D"), ("left", "P (0,4) D (0,3) (0,2) P (0,3) (0,4) (0,5) D")),
                "drop",
                6,
                "right",
            ),
        ),
    ),
    Case(
        "place-of-a-part-in-hand-where-a-part-lies",
        "place after pick",
        "the right arm holds b, whose place (0,1) is where a lies, and only the left arm carries a: it "
        "steps onto a (1), picks it (3), goes on to (0,3) (2) and drops it (3): 9; the right arm steps "
        "onto (0,1) as the left one leaves it (step 5) and drops b (6-8)",
        Bench(1, 4, reach_only=(("right", corridor(0, 1)), ("left", corridor(1, 2, 3)))),
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 1), (0, 3)), ("b", None, (0, 1))),
        start=(("right", "b"),),
        optimum=9,
        witness=(("right", "s s s s (0,1) D"), ("left", "(0,1) P (0,2) (0,3) D")),
        violations=(Violation("drop-before-the-pick", (("right", "(0,1) D"),), "drop", 2, "right"),),
    ),
    Case(
        "place-of-a-part-in-hand-where-its-arms-part-lies",
        "place after pick",
        "the right arm holds a, whose place (0,1) is where b lies, and the left arm is parked: with a in "
        "its hand the right arm can neither pick b nor drop a onto it",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", None, (0, 1)), ("b", (0, 1), (0, 2))),
        start=(("right", "a"),),
        optimum=None,
        violations=(
            Violation("drop-onto-a-lying-part", (("right", "(0,1) D"),), "drop", 2, "right"),
            Violation("pick-with-a-part-in-hand", (("right", "(0,1) P (0,2) D"),), "pick", 2, "right"),
            Violation(
                "plan-for-a-part-lying",
                (("right", "(0,1) P (0,2) D (0,1) (0,0) P (0,1) D"),),
                "start",
                0,
                made_for="place-where-a-part-lies",
            ),
        ),
    ),
    Case(
        "parts-that-trade-places",
        "place after pick",
        "a goes where b lies and b where a lies, and one arm does all the work: neither can be "
        "dropped first (the lower bound already proves it)",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 1), (0, 2)), ("b", (0, 2), (0, 1))),
        optimum=None,
        violations=(Violation("drop-onto-a-lying-part", (("right", "(0,1) P (0,2) D"),), "drop", 6, "right"),),
    ),
    # --- table points an arm cannot reach ------------------------------------------------------
    Case(
        "table-point-unreachable-tolerated",
        "table reach",
        "strict_table_reach false: the right arm picks at (0,1) all the same: (0,1) (1), pick (3), (0,2) (1), drop (3)",
        Bench(2, 4, table_off=(("right", ((0, 1),)),)),
        mode=2,
        swaps="allow",  # the optimum is the carrier's own tour, which no swap shortens (see the top)
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=8,
        witness=(("right", "(0,1) P (0,2) D"),),
    ),
    Case(
        "table-point-unreachable-strict",
        "table reach",
        "strict_table_reach: the right arm may not pick at (0,1), so the left arm carries: (0,2) (0,1) "
        "(2), pick (3), (0,2) (1), drop (3): 9",
        Bench(2, 4, table_off=(("right", ((0, 1),)),)),
        mode=2,
        swaps="allow",  # the optimum is the carrier's own tour, which no swap shortens (see the top)
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=9,
        strict_table_reach=True,
        witness=(("left", "(0,2) (0,1) P (0,2) D"),),
        violations=(Violation("pick-out-of-reach", (("right", "(0,1) P (0,2) D"),), "pick", 2, "right"),),
    ),
    Case(
        "table-point-unreachable-for-both",
        "table reach",
        "strict_table_reach and neither arm reaches the table point below the part",
        Bench(2, 4, table_off=(("right", ((0, 1),)), ("left", ((0, 1),)))),
        mode=2,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=None,
        strict_table_reach=True,
        rejects=r"no arm can pick a at",
        violations=(Violation("pick-out-of-reach", (("left", "(0,2) (0,1) P (0,2) D"),), "pick", 3, "left"),),
    ),
    Case(
        "carrier-reaches-both",
        "carrier",
        "the left arm is one move from the part but cannot reach its place (0,1), so the right arm "
        "carries it: (1,1) (1,2) (2), pick (3), diagonal to (0,1) (1), drop (3): 9 (left alone: 8)",
        Bench(2, 4, reach_only=(("left", tuple((i, j, 0) for i in range(2) for j in range(4) if (i, j) != (0, 1))),)),
        mode=2,
        swaps="allow",  # the optimum is the carrier's own tour, which no swap shortens (see the top)
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (1, 2), (0, 1)),),
        optimum=9,
        witness=(("right", "(1,1) (1,2) P (0,1) D"),),
        violations=(Violation("placed-by-a-non-carrier", (("left", "(1,2) P (0,1) D"),), "reach", 5, "left"),),
    ),
    Case(
        "part-in-hand-dropped-at-its-place",
        "carrier",
        "the right arm starts with a in its hand: two moves to a's place (2), drop (3); the left arm, "
        "which reaches the place, cannot drop a part it does not hold",
        Bench(1, 4, reach_only=(("left", corridor(2, 3)),)),
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", None, (0, 2)),),
        start=(("right", "a"),),
        optimum=5,
        witness=(("right", "(0,1) (0,2) D"),),
        violations=(
            Violation("dropped-by-the-other-arm", (("left", "(0,2) D"),), "drop", 2, "left"),
            Violation("dropped-elsewhere", (("right", "(0,1) D"),), "relay", 2, "right"),
        ),
    ),
    # --- the start: any moment -----------------------------------------------------------------
    Case(
        "part-at-its-place-stays",
        "start",
        "a lies at its place already; the right arm carries b over it: pick (3), two moves (2), drop (3)",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 1), (0, 1)), ("b", (0, 0), (0, 2))),
        optimum=8,
        witness=(("right", "P (0,1) (0,2) D"),),
        violations=(Violation("pick-of-a-delivered-part", (("right", "(0,1) P (0,2) D"),), "pick", 2, "right"),),
    ),
    Case(
        "every-part-at-its-place",
        "start",
        "the only part lies at its place already and both hands are empty: nothing to do (0)",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 1), (0, 1)),),
        optimum=0,
        witness=(),
        violations=(Violation("pick-of-a-delivered-part", (("right", "(0,1) P (0,0) D"),), "pick", 2, "right"),),
    ),
    Case(
        "pick-under-way-where-the-part-does-not-lie",
        "start",
        "the scene has the right arm picking a at (0,0), where a does not lie: no such moment",
        LONE_1X4,
        mode=1,
        arms=((0, 0, 0), (0, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        start=(("right", "p1 a"),),
        optimum=None,
        rejects=r"right picks a at .*, but it lies at",
        violations=(Violation("pick-of-a-part-elsewhere", (("right", "p2 p3 (0,1) (0,2) D"),), "start", 0, "right"),),
    ),
    Case(
        "drop-under-way-onto-a-lying-part",
        "start",
        "the scene has the right arm dropping a at its place (0,1), where b lies: no such moment (a drop "
        "begins only where nothing lies)",
        LONE_1X4,
        mode=1,
        arms=((0, 1, 0), (0, 3, 0)),
        parts=(("a", None, (0, 1)), ("b", (0, 1), (0, 2))),
        start=(("right", "d1 a"),),
        optimum=None,
        rejects=r"right drops a where b lies",
        violations=(Violation("drop-onto-b", (("right", "d2 d3 P (0,2) D"),), "start", 0, "right"),),
    ),
    # --- relays: parts handed over between the arms ---------------------------------------------
    Case(
        "handed-over-through-the-one-relay-cell",
        "relay",
        "right reaches j 0-2, left j 2-4: only j 2, between them, is a relay cell. Right picks a (3), "
        "carries it to j 2 (2) and leaves it there (3); it steps back as left steps in (1); left picks "
        "it (3), carries it on (2) and drops it at its place (3): 17",
        Bench(1, 5, reach_only=(("right", corridor(0, 1, 2)), ("left", corridor(2, 3, 4)))),
        mode=1,
        arms=((0, 0, 0), (0, 4, 0)),
        parts=(("a", (0, 0), (0, 4)),),
        optimum=17,
        witness=(("right", "P (0,1) (0,2) D (0,1)"), ("left", "s s s s s s s (0,3) (0,2) P (0,3) (0,4) D")),
        violations=(
            Violation("drop-at-a-cell-only-one-arm-grips", (("right", "P (0,1) D"),), "relay", 5, "right"),
            Violation("picked-again-by-the-arm-that-left-it", (("right", "P (0,1) (0,2) D P"),), "relay", 9, "right"),
        ),
    ),
    Case(
        "no-single-carrier",
        "relay",
        "strict_table_reach: only the right arm reaches the pick's table point and only the left arm "
        "the place's, and relays: none: no arm may hand the part to the other",
        SPLIT_TABLE_2X4,
        mode=2,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=None,
        strict_table_reach=True,
        relays="none",
        rejects=r"no chain of arms reaches a's target .*relays: none",
        violations=(
            Violation("drop-out-of-reach", (("right", "(0,1) P (0,2) D"),), "drop", 6, "right"),
            Violation("handed-over", SPLIT_TABLE_HAND_OVER, "relay", 6, "right"),
        ),
    ),
    Case(
        "no-single-carrier-handed-over",
        "relay",
        "the same with relays: needed: right steps onto a (1), picks it (3), leaves it at (1,1), next to "
        "both places, (1 + 3), steps back as left steps in (1), left picks it (3), carries it on (1) and "
        "drops it (3): 16",
        SPLIT_TABLE_2X4,
        mode=2,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 1), (0, 2)),),
        optimum=16,
        strict_table_reach=True,
        witness=SPLIT_TABLE_HAND_OVER,
        violations=(
            Violation("picked-again-by-the-arm-that-left-it", (("right", "(0,1) P (1,1) D P"),), "relay", 9, "right"),
        ),
    ),
    Case(
        "two-relay-cells-the-nearer",
        "relay",
        "a goes from (0,0), which only right grips, to (0,2), which only left grips; (0,1) and (1,1) are "
        "relay cells. Through (0,1), on the way: pick (3), move (1), leave it (3), right steps back as "
        "left steps in (1), pick (3), move (1), drop (3): 15 (through (1,1), two moves each way: 17)",
        OVERLAP_2X3,
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        optimum=15,
        witness=OVERLAP_2X3_NEAR,
    ),
    Case(
        "relay-cells-listed",
        "relay",
        "relay_cells lists (1,1) alone: the part goes the long way, through (1,1): 17",
        OVERLAP_2X3,
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        relay_cells=((1, 1),),
        optimum=17,
        witness=OVERLAP_2X3_FAR,
        violations=(Violation("through-a-cell-not-listed", OVERLAP_2X3_NEAR, "relay", 5, "right"),),
    ),
    Case(
        "relay-cell-ruled-out",
        "relay",
        "no_relay_cells rules out (0,1): the part goes the long way, through (1,1): 17",
        OVERLAP_2X3,
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)),),
        no_relay_cells=((0, 1),),
        optimum=17,
        witness=OVERLAP_2X3_FAR,
        violations=(Violation("through-the-ruled-out-cell", OVERLAP_2X3_NEAR, "relay", 5, "right"),),
    ),
    Case(
        "two-parts-through-two-relay-cells",
        "relay",
        "a from (0,0) to (0,2) and b from (1,0) to (1,2), each handed over from right to left. Right's "
        "four picks and drops (12) need 4 moves at least, a through (0,1) and then b through (1,1): its "
        "second drop ends at step 16; left then steps in (1), picks (3), moves (1) and drops (3): 24",
        OVERLAP_2X3,
        mode=1,
        arms=((0, 0, 0), (0, 2, 0)),
        parts=(("a", (0, 0), (0, 2)), ("b", (1, 0), (1, 2))),
        optimum=24,
        witness=(
            ("right", "P (0,1) D (1,1) (1,0) P (1,1) D (1,0)"),
            ("left", "s s s s s s s (0,1) P (0,2) D (1,2) (1,1) P (1,2) D"),
        ),
        violations=(
            Violation(
                "left-where-a-part-waits", (("right", "P (0,1) D (1,1) (1,0) P (1,1) (0,1) D"),), "drop", 15, "right"
            ),
        ),
    ),
    Case(
        "relays-any-hands-over",
        "relay",
        "relays: any. Right picks a where it stands (3), leaves it at (0,1) (1 + 3) and steps back as left, "
        "which has come down row 0, steps in (1); left picks it (3), carries it 8 moves and drops it (3): "
        "22 (left alone: 9 moves to a, pick, 9 back, drop: 24)",
        LONG_2X10,
        mode=1,
        arms=((0, 0, 0), (0, 9, 0)),
        parts=(("a", (0, 0), (0, 9)),),
        relays="any",
        optimum=22,
        witness=LONG_2X10_HAND_OVER,
    ),
    Case(
        "relays-needed-carries-alone",
        "relay",
        "relays: needed, and left carries a alone: right steps aside (1) while left comes down row 0 (9), "
        "picks a (3), carries it back (9) and drops it (3): 24",
        LONG_2X10,
        mode=1,
        arms=((0, 0, 0), (0, 9, 0)),
        parts=(("a", (0, 0), (0, 9)),),
        optimum=24,
        witness=(
            ("right", "(1,0)"),
            (
                "left",
                "(0,8) (0,7) (0,6) (0,5) (0,4) (0,3) (0,2) (0,1) (0,0) P "
                "(0,1) (0,2) (0,3) (0,4) (0,5) (0,6) (0,7) (0,8) (0,9) D",
            ),
        ),
        violations=(Violation("handed-over", LONG_2X10_HAND_OVER, "relay", 5, "right"),),
    ),
    # --- parks -----------------------------------------------------------------------------------
    Case(
        "arms-end-at-their-parks",
        "park",
        "right picks a (3), moves (1), drops it (3) and goes on to its park (0,3) (2); left goes to its "
        "park (1,0) meanwhile (3): 9 (without parks: 7)",
        Bench(2, 4),
        mode=1,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (0, 0), (0, 1)),),
        parks=(("right", (0, 3, 0)), ("left", (1, 0, 0))),
        optimum=9,
        witness=(("right", "P (0,1) D (0,2) (0,3)"), ("left", "(1,2) (1,1) (1,0)")),
        violations=(
            Violation("park-missed", (("right", "P (0,1) D"), ("left", "(1,2) (1,1) (1,0)")), "park", 7, "right"),
            Violation("left-where-it-started", (("right", "P (0,1) D (0,2) (0,3)"),), "park", 9, "left"),
            Violation(
                "on-past-the-park",
                (("right", "P (0,1) D (0,2) (0,3) (0,2)"), ("left", "(1,2) (1,1) (1,0)")),
                "park",
                10,
                "right",
            ),
        ),
    ),
    # --- stopped arms ----------------------------------------------------------------------------
    Case(
        "stopped-arm-stays",
        "stopped",
        "left, one move from a, is out of service and stays; right comes over (2), picks a (3), moves (1) "
        "and drops it (3): 9 (left: 1 + 3 + 1 + 3 = 8)",
        Bench(2, 4),
        mode=2,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (1, 2), (1, 1)),),
        stopped=("left",),
        optimum=9,
        witness=(("right", "(1,1) (1,2) P (1,1) D"),),
        violations=(Violation("stopped-arm-moves", (("left", "(1,2) P (1,1) D"),), "stopped", 1, "left"),),
    ),
    Case(
        "stopped-arm-goes-to-its-park",
        "stopped",
        "left is out of service with a park at (1,0): it goes there by row 0 (3) while right delivers a as "
        "without it (9)",
        Bench(2, 4),
        mode=2,
        arms=((0, 0, 0), (1, 3, 0)),
        parts=(("a", (1, 2), (1, 1)),),
        stopped=("left",),
        parks=(("left", (1, 0, 0)),),
        optimum=9,
        witness=(("right", "(1,1) (1,2) P (1,1) D"), ("left", "(0,2) (0,1) (1,0)")),
        violations=(
            Violation("stopped-arm-picks", (("left", "(1,2) P (1,1) D (1,0)"),), "stopped", 2, "left"),
            Violation("stopped-arm-not-at-its-park", (("right", "(1,1) (1,2) P (1,1) D"),), "park", 9, "left"),
        ),
    ),
)

BY_NAME = {case.name: case for case in CASES}
assert len(BY_NAME) == len(CASES), "case names are unique"
assert all(
    BY_NAME[v.made_for].bench == c.bench and BY_NAME[v.made_for].arms == c.arms
    for c in CASES
    for v in c.violations
    if v.made_for is not None
), "a plan written from another case's start is on the same bench, from the same waypoints"
