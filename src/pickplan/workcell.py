"""A planner to embed in a line controller: the cell and its database loaded once, then plans
and replans in memory, from as many threads as the controller runs.

    cell = pickplan.Workcell("examples/published_10parts.yaml")
    job = cell.plan(parts)                      # today's parts (default: the scene's)
    ... the arms run job.plan; after step 12 the operator takes p3 ...
    job = cell.replan(job, 12, ["removed:p3"])  # from that moment, the rest of the work

Each Solution carries the scene it was made for (solution.prepared.scene), the start of the
next replan. Nothing is written to disk unless asked (Solution.plan.to_json()). The loop a
line controller runs: examples/line_controller.py; docs/live-cell.md.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from pickplan.api import replan, solve
from pickplan.database.load import load_database
from pickplan.database.model import Database
from pickplan.live.events import Event
from pickplan.planners.base import Solution
from pickplan.scene.scene import Part, Scene, load_scene


class Workcell:
    """The cell of a scene (its arms, database, mode, limits) ready to plan any batch of parts.
    Its state never changes after it is made, so any number of threads may plan at once."""

    def __init__(self, scene: Scene | str | Path, database: Database | None = None):
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.database = database if database is not None else load_database(self.scene.database)

    def plan(
        self,
        parts: Iterable[Part | dict] | None = None,
        *,
        planner: str = "fast",
        time_limit: float | None = None,
        **options,
    ) -> Solution:
        """A plan for these parts (Part or its fields as a dict: name, pick_mm, place_mm; default
        the scene's), the arms as the scene starts them. The other options are pickplan.solve()'s."""
        scene = self.scene
        if parts is not None:
            scene = Scene.model_validate(scene.model_dump(by_alias=True) | {"pieces": [_fields(p) for p in parts]})
        return solve(scene, database=self.database, planner=planner, time_limit=time_limit, **options)

    def replan(
        self,
        solution: Solution,
        at: int,
        events: Sequence[Event | str] = (),
        *,
        planner: str = "fast",
        time_limit: float | None = None,
        **options,
    ) -> Solution:
        """A plan from the moment after step `at` of a plan this cell made, once the events have
        happened ("removed:p3", pickplan.Removed("p3"), ...): pickplan.replan()."""
        scene = solution.prepared.scene  # (its plan was checked against it when it was made)
        return replan(
            solution.plan,
            scene,
            at,
            events,
            database=self.database,
            planner=planner,
            time_limit=time_limit,
            checked=True,
            **options,
        )


def _fields(part: Part | dict) -> dict:
    return part.model_dump(by_alias=True) if isinstance(part, Part) else dict(part)
