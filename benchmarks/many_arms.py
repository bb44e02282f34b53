"""More than two arms: what each planner gives on random instances of the shipped cells, against
the admissible lower bound, end to end (scene to validated plan).

    python benchmarks/many_arms.py --cells ur5e_trio:8 yumi_pair:8 --planners optimal --seeds 4
    python benchmarks/many_arms.py --cells yumi_pair:40 yumi_quad:80 --planners fast --seeds 3
    python benchmarks/many_arms.py --cells yumi_quad:24 --in-service 2 4 6 8 --planners fast optimal
    python benchmarks/many_arms.py --cells yumi_pair:apart --planners optimal --seeds 1

A case is CELL:PARTS, CELL a shipped cell (pickplan/robots/CELL.cell.yaml; its database ships
with pickplan). Instances come from pickplan.sets.instances.random_scene (arms at pairwise
collision-free bottom-layer waypoints, each part's pick and place reached by one arm), in the
navigation mode --mode. --in-service N plans with the cell's first N arms only: the others are
out of service, at their home postures clear of the table (not in the scene). CELL:apart is
one instance of parts that never interact: each arm's start, pick and place are the first,
middle and last of the table points that arm alone grips. Per run: the
outcome, makespan, lower bound, the gap between them, and the wall time of prepare and solve
together (the database is loaded once per cell, outside the time).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.scene.scene import ComputedDatabase, Scene
from pickplan.sets.instances import random_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import fmt, machine_info  # noqa: E402

COLUMNS = ("case", "arms", "seed", "planner", "outcome", "makespan", "lower bound", "gap", "s", "strategy")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cells", nargs="+", default=["ur5e_trio:8", "yumi_pair:8"], help="CELL:PARTS cases")
    parser.add_argument("--planners", nargs="+", default=["optimal", "fast"])
    parser.add_argument("--in-service", nargs="+", type=int, help="arm counts planned (the cell's first arms)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mode", type=int, default=2)
    parser.add_argument("--time-limit", type=float, default=60)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()

    rows = []
    for case in args.cells:
        cell, parts = case.split(":")
        spec = ComputedDatabase(kind="computed", cell=cell)
        db = pickplan.load_database(spec)
        for count in args.in_service or [len(db.arms)]:
            arms = list(db.arms)[:count]
            for seed in range(args.seeds):
                if parts == "apart":
                    scene = apart_scene(db, spec, arms)
                else:
                    rng = np.random.default_rng([args.seed, int(parts), count, seed])
                    scene = random_scene(db, int(parts), rng, spec, arms=arms)
                scene = scene.model_copy(update={"mode": args.mode})
                for planner in args.planners:
                    rows.append(run(case, scene, db, planner, args.time_limit) | {"arms": count, "seed": seed})
                    print(" | ".join(str(rows[-1].get(c, "")) for c in COLUMNS), flush=True)
    lines = [f"- {k}: `{v}`" for k, v in machine_info().items()] + [""]
    lines += ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(fmt(r.get(c)) for c in COLUMNS) + " |" for r in rows]
    text = "\n".join(lines) + "\n"
    if args.markdown:
        args.markdown.write_text(text)
    print(text)


def apart_scene(db, spec, arms: list[str]) -> Scene:
    """Each arm's start, pick and place among the table points it alone grips (first, middle, last)."""
    grid = db.grid
    grips = np.array([db.arms[a].reach[:, :, 0] & db.arms[a].table_reach for a in arms])
    own_arms, pieces = [], []
    for n, arm in enumerate(arms):
        own = np.argwhere(grips[n] & ~np.delete(grips, n, axis=0).any(axis=0))
        (si, sj), (pi, pj), (qi, qj) = own[0], own[len(own) // 2], own[-1]
        own_arms.append({"name": arm, "start_mm": [float(grid.xs_mm[si]), float(grid.ys_mm[sj]), float(grid.zs_mm[0])]})
        pieces.append(
            {
                "name": f"p{n}",
                "pick_mm": [float(grid.xs_mm[pi]), float(grid.ys_mm[pj])],
                "place_mm": [float(grid.xs_mm[qi]), float(grid.ys_mm[qj])],
            }
        )
    data = {"schema": "pickplan.scene/1", "database": spec.model_dump(), "min_distance_mm": 50, "mode": 2}
    return Scene.model_validate(data | {"arms": own_arms, "pieces": pieces})


def run(case: str, scene, db, planner: str, time_limit: float) -> dict:
    started = time.perf_counter()
    prepared = pickplan.prepare(scene, db)
    solution = pickplan.solve(prepared, planner=planner, time_limit=time_limit)
    elapsed = time.perf_counter() - started
    plan, bound = solution.plan, prepared.lower_bound
    return {
        "case": case,
        "planner": planner,
        "outcome": solution.outcome.value,
        "makespan": plan.makespan if plan else None,
        "lower bound": bound,
        "gap": f"{plan.makespan / bound:.2f}" if plan and bound else None,
        "s": f"{elapsed:.2f}",
        "strategy": plan.planner.strategy if plan else solution.search.engine,
    }


if __name__ == "__main__":
    main()
