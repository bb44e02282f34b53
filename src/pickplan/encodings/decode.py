"""From a planner's ground actions back to the steps of the step model."""

from __future__ import annotations

from pickplan.encodings.pddl import arm_decisions, model_kind, parse_waypoint
from pickplan.errors import PickplanError
from pickplan.task.step_model import KINDS
from pickplan.task.task import Task


class DecodeError(PickplanError):
    """The planner's plan does not follow the encoding's step structure (a bug, not bad input)."""

    exit_code = 1


def steps_from_actions(task: Task, encoding: str, actions: list[str]):
    """Group ground actions into steps: per arm (action, phase, part, waypoint after the step)."""
    arm_names = [a.name for a in task.arms]
    steps: list[dict] = []
    for text in actions:
        for arm, pddl_kind, args in arm_decisions(encoding, text):  # none for checks and commits
            kind, phase = KINDS[model_kind(pddl_kind)]
            if arm == arm_names[0]:
                steps.append({})
            if not steps or arm in steps[-1]:
                raise DecodeError(f"plan does not follow the step structure at '{text}'")
            part = args[0] if kind in ("pick", "drop") else None
            steps[-1][arm] = (kind, phase, part, parse_waypoint(args[-1]))
    if steps and len(steps[-1]) != len(arm_names):
        raise DecodeError("plan ends in the middle of a step")
    # An all-stay step changes nothing and is not a step of the model.
    return [s for s in steps if any(kind != "stay" for kind, *_ in s.values())]
