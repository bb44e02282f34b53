"""Many parts, two arms, mode 4: the plan each planner or engine gives within a time limit,
against the admissible lower bound.

    python benchmarks/scale.py --cases published:20 yumi_fine:40 --planners fast anytime --time-limit 30
    python benchmarks/scale.py --cases yumi_fine:40 --engines batches --batch-size 3 --layers 1

A case is DATABASE:PARTS, DATABASE being `published` (the RobotStudio study) or a shipped
cell (`yumi`, `yumi_fine`: 20 x 10 waypoints 50 mm apart, computed). Instances come from
benchmarks/core.py's generator (random picks and places one arm can serve, arms at free
bottom-layer waypoints), solved in mode 4 end to end (scene to validated plan) by every
planner (--planners: what a user chooses) and engine (--engines: a strategy or Fast
Downward / SymK configurations) given, side by side. Per run: makespan, the admissible
lower bound and the gap between them, wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.plan.validate import check
from pickplan.planners.bounds import makespan_lower_bound

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import add_run_arguments, database_spec, random_scene  # noqa: E402

COLUMNS = ("case", "run", "engine", "outcome", "makespan", "lower bound", "gap", "total s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", nargs="+", default=["published:20", "yumi_fine:40"])
    add_run_arguments(parser, planners=["fast", "anytime"])
    parser.add_argument("--time-limit", type=float, default=30)
    parser.add_argument("--memory-limit", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--batch-size", type=int, help="parts per batch of --engines batches (default 8)")
    parser.add_argument(
        "--layers",
        type=int,
        help="travel layers the planner may use (default: all); the plan "
        "is then checked against the scene with all layers, and the gap is to that scene's bound",
    )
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
        for run in args.runs:
            started = time.perf_counter()
            solution = pickplan.solve(
                scene.model_copy(update={"layers": args.layers}),
                database=db,
                time_limit=args.time_limit,
                memory_limit_mb=args.memory_limit,
                batch_size=args.batch_size,
                **run.solve_args,
            )
            plan = solution.plan
            name = f"{run.name} ({args.batch_size} parts)" if run.name == "batches" and args.batch_size else run.name
            row = {
                "case": f"{case} mode 4",
                "run": name,
                "engine": solution.search.engine,
                "outcome": solution.outcome.value,
                "total s": f"{time.perf_counter() - started:.1f}",
            }
            if plan is not None:
                check(plan, scene, db)  # raises unless valid in the scene with all travel layers
                row |= {
                    "makespan": plan.makespan,
                    "lower bound": bound,
                    "gap": f"{plan.makespan / bound:.2f}x" if bound else "-",
                }
            rows.append(row)
            print(" | ".join(str(row.get(c, "-")) for c in COLUMNS), flush=True)
    command = "python benchmarks/scale.py " + " ".join(sys.argv[1:])
    table = [f"command: `{command}`", "", "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    table += ["| " + " | ".join(str(r.get(c, "-")) for c in COLUMNS) + " |" for r in rows]
    if args.markdown:
        args.markdown.write_text("\n".join(table) + "\n")


if __name__ == "__main__":
    main()
