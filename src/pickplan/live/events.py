"""What changes in a cell while a plan runs, and the scene it leaves.

An event happens between two steps, once the arms have done what the plan says up to then
(pickplan.live.moment.scene_at gives that scene). On the command line each is one word
(`--event removed:p3`); in Python, the same words or the classes below.

- removed:PART            the operator took the part off the table (a part that lies there,
                          delivered or not; not one in an arm's hand or under its gripper);
- moved:PART:X,Y          the part lies elsewhere now (the camera's position, snapped like any part);
- added:PART:X,Y:X,Y      a new part lies at the first position and must go to the second;
- target:PART:X,Y         the part must go elsewhere (not while an arm is dropping it);
- stopped:ARM[:X,Y[,Z]]   the arm is out of service: it carries nothing more, and stays where it
                          is, or goes to the waypoint given (X, Y alone: the bottom layer) and ends
                          the plan there (not while it has a part).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pickplan.database.model import Grid
from pickplan.errors import InputError
from pickplan.scene.scene import Part, Scene

Point = tuple[float, ...]


@dataclass(frozen=True)
class Removed:
    part: str

    def __str__(self) -> str:
        return f"removed:{self.part}"


@dataclass(frozen=True)
class Moved:
    part: str
    to_mm: tuple[float, float]

    def __str__(self) -> str:
        return f"moved:{self.part}:{_point(self.to_mm)}"


@dataclass(frozen=True)
class Added:
    part: str
    pick_mm: tuple[float, float]
    place_mm: tuple[float, float]

    def __str__(self) -> str:
        return f"added:{self.part}:{_point(self.pick_mm)}:{_point(self.place_mm)}"


@dataclass(frozen=True)
class Retargeted:
    part: str
    place_mm: tuple[float, float]

    def __str__(self) -> str:
        return f"target:{self.part}:{_point(self.place_mm)}"


@dataclass(frozen=True)
class Stopped:
    arm: str
    park_mm: Point | None = None  # (x, y) for the bottom layer, or (x, y, z); None: where it is

    def __str__(self) -> str:
        return f"stopped:{self.arm}" + ("" if self.park_mm is None else f":{_point(self.park_mm)}")


Event = Removed | Moved | Added | Retargeted | Stopped

# The words of each event after its kind: what the command line's form says, for messages.
FORMS = {
    "removed": "removed:PART",
    "moved": "moved:PART:X,Y",
    "added": "added:PART:X,Y:X,Y",
    "target": "target:PART:X,Y",
    "stopped": "stopped:ARM or stopped:ARM:X,Y[,Z]",
}
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def parse_event(text: str) -> Event:
    """The event a command-line word names (FORMS); InputError naming it if it is malformed."""
    kind, _, rest = text.partition(":")
    fields = rest.split(":") if rest else []
    if kind not in FORMS:
        raise InputError(f"--event {text}: unknown event '{kind}' (known: {', '.join(FORMS.values())})")
    expected = {"removed": 1, "moved": 2, "added": 3, "target": 2, "stopped": (1, 2)}[kind]
    if len(fields) not in (expected if isinstance(expected, tuple) else (expected,)) or not _NAME.match(fields[0]):
        raise InputError(f"--event {text}: expected {FORMS[kind]} (names: lower case letters, digits, _)")
    name, points = fields[0], [_parse_point(text, kind, f) for f in fields[1:]]
    if kind == "stopped":
        if points and len(points[0]) not in (2, 3):
            raise InputError(f"--event {text}: expected {FORMS[kind]}")
        return Stopped(name, points[0] if points else None)
    if any(len(p) != 2 for p in points):
        raise InputError(f"--event {text}: expected {FORMS[kind]} (table positions are X,Y in mm)")
    if kind == "removed":
        return Removed(name)
    if kind == "moved":
        return Moved(name, points[0])
    if kind == "added":
        return Added(name, points[0], points[1])
    return Retargeted(name, points[0])


def apply_events(scene: Scene, events: list[Event | str], grid: Grid) -> Scene:
    """The scene once the events have happened, in order; InputError naming the first event
    that cannot happen (a part or arm that is not there, a part in a hand, a position off the
    grid or where another part lies or must go)."""
    for event in events:
        event = parse_event(event) if isinstance(event, str) else event
        scene = _apply(scene, event, grid, f"--event {event}")
    return scene


def _apply(scene: Scene, event: Event, grid: Grid, where: str) -> Scene:
    parts = {p.name: p for p in scene.parts}
    if isinstance(event, Stopped):
        arm = next((a for a in scene.arms if a.name == event.arm), None)
        if arm is None:
            raise InputError(f"{where}: no arm is named '{event.arm}' (arms: {', '.join(a.name for a in scene.arms)})")
        if arm.in_hand is not None or arm.underway is not None:
            has = arm.in_hand or arm.underway.piece
            raise InputError(f"{where}: {arm.name} has {has} at this step; stop it once its hand is empty")
        park = None if event.park_mm is None else _waypoint(grid, event.park_mm, where)
        stopped = arm.model_copy(update={"stopped": True, "park_mm": park})
        return scene.model_copy(update={"arms": [stopped if a is arm else a for a in scene.arms]})
    if isinstance(event, Added):
        if event.part in parts or event.part in {a.name for a in scene.arms}:
            raise InputError(f"{where}: the name '{event.part}' is already used")
        part = Part(name=event.part, pick_mm=event.pick_mm, place_mm=event.place_mm)
        _free_to_lie(scene, grid, part.name, event.pick_mm, where)
        _free_to_receive(scene, grid, part.name, event.place_mm, where)
        return scene.model_copy(update={"parts": [*scene.parts, part]})
    part = parts.get(event.part)
    if part is None:
        raise InputError(f"{where}: no piece is named '{event.part}' (pieces: {', '.join(parts)})")
    holder = next((a for a in scene.arms if event.part in (a.in_hand, a.underway and a.underway.piece)), None)
    if isinstance(event, Retargeted):
        if holder is not None and holder.underway is not None and holder.underway.action == "drop":
            raise InputError(f"{where}: {holder.name} is dropping {part.name} at this step")
        _free_to_receive(scene, grid, part.name, event.place_mm, where)
        changed = part.model_copy(update={"place_mm": event.place_mm})
        return scene.model_copy(update={"parts": [changed if p is part else p for p in scene.parts]})
    if holder is not None:
        raise InputError(f"{where}: {part.name} is in {holder.name}'s gripper at this step, not on the table")
    if isinstance(event, Removed):
        return scene.model_copy(update={"parts": [p for p in scene.parts if p is not part]})
    _free_to_lie(scene, grid, part.name, event.to_mm, where)
    moved = part.model_copy(update={"pick_mm": event.to_mm})
    return scene.model_copy(update={"parts": [moved if p is part else p for p in scene.parts]})


def _table_cell(grid: Grid, xy, where: str) -> tuple[int, int]:
    ij = grid.snap_xy(xy)
    if ij is None:
        raise InputError(f"{where}: {_point(xy)} is off the grid (more than half a cell from any waypoint)")
    return ij


def _free_to_lie(scene: Scene, grid: Grid, name: str, xy, where: str) -> None:
    """A part may come to lie at (x, y): on the grid, where no other part lies."""
    ij = _table_cell(grid, xy, where)
    for other in scene.parts:
        if other.name != name and other.pick_mm is not None and grid.snap_xy(other.pick_mm) == ij:
            raise InputError(f"{where}: {other.name} lies at {_point(xy)}")
    for arm in scene.arms:  # (a drop under way puts its part there)
        if arm.underway is not None and arm.underway.action == "drop" and grid.snap_xy(arm.start_mm[:2]) == ij:
            raise InputError(f"{where}: {arm.name} is dropping {arm.underway.piece} at {_point(xy)}")


def _free_to_receive(scene: Scene, grid: Grid, name: str, xy, where: str) -> None:
    """A part may be sent to (x, y): on the grid, where no other part must go."""
    ij = _table_cell(grid, xy, where)
    for other in scene.parts:
        if other.name != name and grid.snap_xy(other.place_mm) == ij:
            raise InputError(f"{where}: {_point(xy)} is {other.name}'s target")


def _waypoint(grid: Grid, point: Point, where: str) -> tuple[float, float, float]:
    xyz = (*point, float(grid.zs_mm[0])) if len(point) == 2 else tuple(point)
    if grid.snap_xyz(xyz) is None:
        raise InputError(f"{where}: {_point(point)} is not within half a cell of a waypoint")
    return xyz


def _parse_point(text: str, kind: str, field: str) -> Point:
    try:
        values = tuple(float(v) for v in field.split(","))
    except ValueError:
        raise InputError(f"--event {text}: '{field}' is not X,Y in mm ({FORMS[kind]})") from None
    if not all(abs(v) < 1e6 for v in values):  # (also refuses nan and inf)
        raise InputError(f"--event {text}: '{field}' is not a position on the table")
    return values


def _point(values) -> str:
    return ",".join(f"{v:g}" for v in values)
