"""The scene at a moment of a plan: where the arms are after step t, what each holds or is in the
middle of, and where every part lies, as a scene that plans start from (pickplan.scene)."""

from __future__ import annotations

from pickplan.errors import InputError
from pickplan.plan.model import Plan
from pickplan.scene.scene import Arm, Part, Scene, Underway


def scene_at(scene: Scene, plan: Plan, step: int) -> Scene:
    """The scene as it stands after `step` steps of the plan (0: the plan's start), the plan
    made for `scene` (checked by the caller). Parts keep the scene's positions until they move;
    a part that moved lies at the table point of its waypoint."""
    if not 0 <= step <= plan.makespan:
        raise InputError(f"--at: step {step} is not in the plan (its steps are 0 to {plan.makespan})")
    lies = {p.name: p.pick_mm for p in scene.parts}  # (x, y) where it lies, None while in a hand
    for frame in plan.frames[1 : step + 1]:
        for arm in frame.arms.values():
            if arm.phase == 3 and arm.action == "pick":
                lies[arm.part] = None
            elif arm.phase == 3 and arm.action == "drop":
                lies[arm.part] = tuple(arm.cell_mm[:2])
    frame = plan.frames[step].arms
    places = {p.name: tuple(p.place_cell) for p in plan.parts}
    arms = []
    for spec in scene.arms:
        f = frame[spec.name]
        busy = f.action in ("pick", "drop") and f.phase in (1, 2)
        if busy and f.action == "drop" and tuple(f.cell) != places[f.part]:
            raise InputError(
                f"--at: at step {step} {spec.name} is leaving {f.part} at a relay cell (phase {f.phase} of 3); "
                "plans start from a relay's drop done or not begun: choose a step before or after it"
            )
        underway = Underway(action=f.action, phase=f.phase, piece=f.part) if busy else None
        arms.append(Arm(name=spec.name, start_mm=tuple(f.cell_mm), holding=f.holding, underway=underway))
    parts = [Part(name=p.name, pick_mm=lies[p.name], place_mm=p.place_mm) for p in scene.parts]
    return scene.model_copy(update={"arms": arms, "parts": parts})
