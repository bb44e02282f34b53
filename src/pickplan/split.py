"""One arm at a time (`--planner split`): each arm's tour planned optimally alone, then the
two tours coordinated.

1. Every part goes to one arm: a part only one arm can carry to that arm, the others to
   the arm whose load (its parts' pick-to-place moves, plus the six pick and drop steps
   each) stays the smaller.
2. Each arm's tour over its parts is solved optimally (--planner optimal) on the task of
   that arm alone (pickplan.task.alone: the other arm parked, no collisions). These
   tasks are small: a state has one arm's position and parts.
3. The tours are coordinated: the shortest schedule in which, step by step, both arms
   advance along their tours or one waits (only between pick and drop phases, as a
   stay), every step ending collision-free, without swaps where the scene forbids them,
   and no drop onto a waypoint where the other arm's part still lies. A breadth-first
   search over the pairs (steps done by the first arm, by the second) finds it exactly.

The plan is checked against the full scene like every other plan. It is not optimal:
the tours are each optimal alone but chosen blind to each other, so the arms may wait
where other tours would not have to (the published 10-part instance, mode 4: 85 steps
against the optimum 73). It comes with the full task's lower bound.
"""

from __future__ import annotations

import time
from collections import deque

from .errors import InputError
from .plan import PlannerInfo, steps_from_actions
from .planner import Outcome, SearchResult
from .task import Task, alone, move_distances

Step = tuple  # (kind, phase, piece, cell after the step), as pickplan.plan.steps_from_actions gives them


def assign(task: Task) -> list[list[str]]:
    """Per arm, the names of the parts it carries."""
    load = [0.0, 0.0]
    parts: list[list[str]] = [[], []]
    index = {arm.name: n for n, arm in enumerate(task.arms)}
    for piece in sorted((p for p in task.pieces if not p.delivered_at_start), key=lambda p: len(p.carriers)):
        def cost(n: int) -> float:
            arm = task.arms[n]
            return move_distances(task.grid, task.moves, arm, task.grid.flat(piece.pick))[task.grid.flat(piece.place)] + 6

        n = min((index[name] for name in piece.carriers), key=lambda n: load[n] + cost(n))
        load[n] += cost(n)
        parts[n].append(piece.name)
    return parts


def coordinate(task: Task, tours: list[list[Step]]) -> list[dict] | None:
    """The shortest joint schedule of the two tours (see the module text), as steps of the
    plan (arm name -> step); None if the tours cannot be coordinated (one blocks the other
    for good)."""
    names = [arm.name for arm in task.arms]
    grid, free = task.grid, task.free(0, 1)
    starts = [arm.start for arm in task.arms]
    lengths = [len(t) for t in tours]
    forbid_swaps = task.scene.swaps == "forbid"
    # a drop onto the pick waypoint of a part the other arm carries waits for that pick's end
    picked_at = [{s[2]: i + 1 for i, s in enumerate(tour) if s[0] == "pick" and s[1] == 3} for tour in tours]
    lies = {p.pick: p.name for p in task.pieces if not p.delivered_at_start}

    def cell(n: int, done: int):
        return starts[n] if done == 0 else tours[n][done - 1][3]

    def busy(n: int, done: int) -> bool:  # between the phases of a pick or drop: it cannot wait
        return done > 0 and tours[n][done - 1][0] in ("pick", "drop") and tours[n][done - 1][1] in (1, 2)

    def may_take(n: int, done: int, other_done: int) -> bool:
        kind, phase, _, where = tours[n][done]
        part = lies.get(where)
        if kind != "drop" or phase != 1 or part is None or part not in picked_at[1 - n]:
            return True
        return other_done >= picked_at[1 - n][part]

    came_from = {(0, 0): None}
    queue = deque([(0, 0)])
    goal = tuple(lengths)
    while queue and goal not in came_from:
        done = queue.popleft()
        for advance in ((1, 1), (1, 0), (0, 1)):
            nxt = tuple(min(d + a, L) for d, a, L in zip(done, advance, lengths))
            if nxt == done or nxt in came_from:
                continue
            if any(nxt[n] == done[n] and busy(n, done[n]) for n in (0, 1)):
                continue
            if any(nxt[n] > done[n] and not may_take(n, done[n], done[1 - n]) for n in (0, 1)):
                continue
            ends = [cell(n, nxt[n]) for n in (0, 1)]
            if not free[grid.flat(ends[0]), grid.flat(ends[1])]:
                continue
            if forbid_swaps and ends[0] == cell(1, done[1]) and ends[1] == cell(0, done[0]):
                continue
            came_from[nxt] = done
            queue.append(nxt)
    if goal not in came_from:
        return None
    path = [goal]
    while came_from[path[-1]] is not None:
        path.append(came_from[path[-1]])
    path.reverse()
    steps = []
    for before, after in zip(path, path[1:]):
        steps.append({names[n]: tours[n][after[n] - 1] if after[n] > before[n] else ("stay", 0, None, cell(n, before[n]))
                      for n in (0, 1)})
    return steps


def solve_split(prepared, time_limit: float | None = None, memory_limit_mb: int | None = None, via: str = "auto"):
    from .pipeline import Solution, _checked_steps, ground_forms  # pipeline dispatches here
    from .pddl import render
    from .planner import run_planner

    task = prepared.task
    if len(task.arms) != 2 or prepared.pddl.encoding != "joint":
        raise InputError("--planner split plans two arms in the joint encoding (--encoding joint)")
    via = "sas" if via == "auto" else via
    started = time.perf_counter()
    tours, makespans = [], []
    for n, parts in enumerate(assign(task)):
        if not parts:
            tours.append([])
            makespans.append(0)
            continue
        sub = alone(task, n, parts)
        left = None if time_limit is None else max(time_limit - (time.perf_counter() - started), 0.1)
        grounded = ground_forms(sub, "optimal") if via == "sas" else {}
        result = run_planner(render(sub, "joint"), "optimal", left, memory_limit_mb, via,
                             {form: g.text for form, g in grounded.items()} or None)
        if result.actions is None:
            search = SearchResult(result.outcome, None, "split", result.config, time.perf_counter() - started,
                                  {"tours": makespans}, result.log)
            return Solution(result.outcome, None, prepared, search, dict(prepared.timings))
        tours.append([step[task.arms[n].name] for step in steps_from_actions(sub, "joint", result.actions)])
        makespans.append(len(tours[-1]))
    steps = coordinate(task, tours)
    elapsed = time.perf_counter() - started
    config = "each arm's parts solved alone by --planner optimal, the two tours coordinated"
    stats = {"tours": makespans}
    if steps is None:
        search = SearchResult(Outcome.NO_PLAN, None, "split", config, elapsed, stats)
        return Solution(Outcome.NO_PLAN, None, prepared, search, dict(prepared.timings))
    info = PlannerInfo(engine="split", config=config, time_s=round(elapsed, 3), stats=stats)
    timings = dict(prepared.timings) | {"planner_s": elapsed}
    plan = _checked_steps(prepared, steps, info, timings)
    return Solution(Outcome.SOLVED, plan, prepared, SearchResult(Outcome.SOLVED, None, "split", config, elapsed,
                                                                 stats), timings)
