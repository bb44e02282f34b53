"""The loop a line controller runs with pickplan: camera -> plan -> execute -> event -> replan.

    python examples/line_controller.py

The camera, the robots and the operator are simulated here (the comments say what a real cell
does instead). The cell is prepared once (pickplan.Workcell: database, grid, arms); each batch
is planned in memory, executed step by step, and replanned from the step where something
changed. Every plan is checked against its moment's scene before it is returned.
"""

from __future__ import annotations

from pathlib import Path

import pickplan

HERE = Path(__file__).resolve().parent


def camera() -> list[dict]:
    """Where today's parts lie and where they must go (a real cell: the vision system's positions, mm)."""
    return [
        {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
        {"name": "p2", "pick_mm": [300, 250], "place_mm": [400, -450]},
        {"name": "p3", "pick_mm": [600, -50], "place_mm": [200, 350]},
        {"name": "p4", "pick_mm": [600, 50], "place_mm": [200, -350]},
    ]


def execute(plan: pickplan.Plan, until: int) -> None:
    """Run the plan's steps 1..until (a real cell: send each frame's joint values, or the program
    pickplan export writes, and wait for the controllers to report the step done)."""
    for frame in plan.frames[1 : until + 1]:
        moving = ", ".join(f"{arm} {f.action}{f.phase or ''}" for arm, f in frame.arms.items() if f.action != "stay")
        if frame.t % 10 == 0 or frame.t == until:
            print(f"  step {frame.t:3d}: {moving}")


def main() -> None:
    cell = pickplan.Workcell(HERE / "published_10parts.yaml")  # once: the database and the cell
    job = cell.plan(camera(), planner="optimal")
    print(f"plan: {job.plan.makespan} steps ({job.plan.duration_s:g} s), optimal: {job.plan.optimal}")

    # After step 9 the operator takes a part still waiting on the table: the arms stop after that
    # step, and the rest of the work is planned from there (what each arm holds, what is under way,
    # where the parts lie). A real cell learns which part from the camera.
    execute(job.plan, 9)
    moment = pickplan.replan_scene(job.plan, job.prepared.scene, 9, database=cell.database)[0]
    taken = next(p.name for p in moment.parts if p.pick_mm is not None and p.pick_mm != p.place_mm)
    job = cell.replan(job, 9, [f"removed:{taken}"])
    print(f"replanned after step 9 ({taken} taken): {job.plan.makespan} more steps, {job.search.time_s * 1000:.0f} ms")

    # A late part arrives; the camera sees p4 a little elsewhere.
    execute(job.plan, 6)
    job = cell.replan(job, 6, ["added:p9:500,-350:500,-50", "moved:p4:600,150"], planner="fast")
    print(f"replanned after 6 more steps (p9 added, p4 moved): {job.plan.makespan} more steps")

    execute(job.plan, job.plan.makespan)
    left = [p.name for p in job.prepared.scene.parts]
    print(f"done: {', '.join(left)} delivered")


if __name__ == "__main__":
    main()
