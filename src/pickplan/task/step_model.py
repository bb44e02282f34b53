"""The step model: its vocabulary and its rules, named once.

Time is discrete. In one step every arm does exactly one thing, and all arms step together:

- move: to a neighbouring waypoint the navigation mode allows (MOVES_BY_MODE), one it reaches;
- stay: where it is (not in the middle of a pick or drop: after BUSY_KINDS);
- a phase of a pick or drop (PHASE_STEPS of them: descend to the table, close or open the
  gripper, rise), over the part's cell of the bottom layer, at a table point the arm
  reaches. A pick or drop, once begun, runs its phases in consecutive steps.

Rules that bind the arms together, checked at every step end:

- collision: two arms never end a step at a waypoint pair whose body distance is below the
  scene's min_distance_mm (the database's pair table; an arm at the table point counts as at
  the waypoint above it);
- same waypoint: two arms never end a step at the same waypoint (distance 0);
- swap: where the scene forbids swaps, two arms never trade waypoints within one step
  (a moves a -> b while b moves b -> a), as the linear interpolations would pass through
  each other;
- place after pick: a part is dropped at its place only once no other part lies there (a
  part lying at another part's place is picked first);
- a part is picked only by an arm that also reaches its place: the arm that drops a part is
  the arm that picked it.

The makespan is the number of steps until every part is at its place. Every implementation
of these rules (the PDDL templates, pickplan's own SAS grounding, the own searches, the
validator, and the exhaustive reference search in the tests) is held to the same cases by
tests/conformance.
"""

from __future__ import annotations

import itertools

# Navigation modes: the directions (di, dj, dk) an arm may move in one step.
PLANAR_4 = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]  # mode 1, bottom layer only
DIAGONALS = [(1, 1, 0), (1, -1, 0), (-1, 1, 0), (-1, -1, 0)]  # mode 2 adds the planar diagonals
VERTICAL = [(0, 0, 1), (0, 0, -1)]  # mode 3 adds straight up and down through the layers
ALL_26 = [d for d in itertools.product((-1, 0, 1), repeat=3) if d != (0, 0, 0)]  # mode 4: every neighbour
MOVES_BY_MODE = {1: PLANAR_4, 2: PLANAR_4 + DIAGONALS, 3: PLANAR_4 + DIAGONALS + VERTICAL, 4: ALL_26}

# A pick or a drop takes this many steps: descend to the table, close/open the gripper, rise.
PHASE_STEPS = 3

# Plan actions (plan.json) and the PDDL action kinds of the encodings, one to one.
KINDS = {
    # PDDL action kind -> (plan action, phase)
    "move": ("move", 0),
    "stay": ("stay", 0),
    "pick-descend": ("pick", 1),
    "pick-close": ("pick", 2),
    "pick-rise": ("pick", 3),
    "drop-descend": ("drop", 1),
    "drop-open": ("drop", 2),
    "drop-rise": ("drop", 3),
}
PDDL_KINDS = {step: pddl_kind for pddl_kind, step in KINDS.items()}  # (plan action, phase) -> PDDL action kind

# After these an arm is between the phases of a pick or drop: its next step is the next phase.
BUSY_KINDS = ("pick-descend", "pick-close", "drop-descend", "drop-open")
