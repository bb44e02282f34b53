"""Scale runs (goal 4 of the performance issue): many parts, two arms, mode 4, a valid plan within a time limit.

    python benchmarks/scale.py --cases published:20 yumi_fine:40 --planners fast anytime --time-limit 30
    python benchmarks/scale.py --cases yumi_fine:40 --planners batched --batch-size 3 --layers 1

A case is DATABASE:PARTS, DATABASE being `published` (the RobotStudio study) or a shipped
cell (`yumi`, `yumi_fine`: 20 x 10 waypoints 50 mm apart, computed). Instances come from
benchmarks/core.py's generator (random picks and places one arm can serve, arms at free
bottom-layer waypoints), solved in mode 4 end to end (scene to validated plan). Per run:
makespan, the admissible lower bound and the gap between them, wall and planner time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
import pickplan.split
from pickplan.bounds import makespan_lower_bound
from pickplan.validate import check

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import database_spec, random_scene  # noqa: E402

COLUMNS = ("case", "planner", "outcome", "makespan", "lower bound", "gap", "total s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", nargs="+", default=["published:20", "yumi_fine:40"])
    parser.add_argument("--planners", nargs="+", default=["fast", "anytime"])
    parser.add_argument("--time-limit", type=float, default=30)
    parser.add_argument("--memory-limit", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--batch-size", type=int, default=2, help="parts per batch of --planner batched")
    parser.add_argument("--batch-planner", default="optimal", choices=["optimal", "split"],
                        help="how --planner batched solves each batch")
    parser.add_argument("--layers", type=int, help="travel layers the planner may use (default: all); the plan "
                        "is then checked against the scene with all layers, and the gap is to that scene's bound")
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()

    rows = []
    for case in args.cases:
        db_name, parts = case.split(":")
        spec = database_spec(db_name)
        db = pickplan.load_database(spec)
        base = random_scene(db, int(parts), np.random.default_rng(args.seed))
        scene = base.model_copy(update={"database": spec, "mode": 4})
        bound = makespan_lower_bound(pickplan.build_task(scene, db))  # of all layers: --layers only narrows
        for planner in args.planners:
            started = time.perf_counter()
            solution = pickplan.solve(scene.model_copy(update={"layers": args.layers}), database=db,
                                      planner=planner, time_limit=args.time_limit, memory_limit_mb=args.memory_limit,
                                      batch_size=args.batch_size, batch_planner=args.batch_planner)
            plan = solution.plan
            name = f"{planner} ({args.batch_size} x {args.batch_planner})" if planner == "batched" else planner
            row = {"case": f"{case} mode 4", "planner": name, "outcome": solution.outcome.value,
                   "total s": f"{time.perf_counter() - started:.1f}"}
            if plan is not None:
                check(plan, scene, db)  # raises unless valid in the scene with all travel layers
                row |= {"makespan": plan.makespan, "lower bound": bound,
                        "gap": f"{plan.makespan / bound:.2f}x" if bound else "-"}
            rows.append(row)
            print(" | ".join(str(row.get(c, "-")) for c in COLUMNS), flush=True)
    command = "python benchmarks/scale.py " + " ".join(sys.argv[1:])
    table = [f"command: `{command}`", "", "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    table += ["| " + " | ".join(str(r.get(c, "-")) for c in COLUMNS) + " |" for r in rows]
    if args.markdown:
        args.markdown.write_text("\n".join(table) + "\n")


if __name__ == "__main__":
    main()
