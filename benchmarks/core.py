"""Benchmark the core pipeline on random instances of the published YuMi database.

For each navigation mode and part count, solve seeded random instances and record the
time of every phase, the ground actions, the peak memory and the outcome:

    python benchmarks/core.py --modes 1 2 --parts 2 --time-limit 60 --markdown out.md

A random instance puts both arms at reachable, collision-free bottom-layer (Z = 180)
waypoints and gives each part distinct pick and place cells that one arm can serve.
Instance (parts, n) is the same for every mode, so the modes compare like with like.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.pipeline import PlanRejected
from pickplan.scene import ComputedDatabase, SeedCsvDatabase

SEED_DB = Path(os.environ.get("PICKPLAN_SEED_DB", Path(__file__).resolve().parents[2] / "shared/reference/seed-db"))
DATABASE = SeedCsvDatabase(kind="seed-csv", joints=SEED_DB / "db_joint_cfg.csv", collision=SEED_DB / "db_collision.csv")
ARMS = ("right", "left")
MIN_DISTANCE_MM = 50.0
COLUMNS = ("case", "encoding", "route", "planner", "outcome", "makespan", "ground actions", "render s", "UP parse s", "ground s", "translate s",
           "search s", "decode s", "validate s", "total s", "peak MB")


def random_scene(db: pickplan.Database, parts: int, rng: np.random.Generator) -> pickplan.Scene:
    """A mode-1 scene that pickplan.build_task accepts in every mode (drawn again until it does)."""
    grid = db.grid
    ii, jj = np.indices(grid.shape[:2]).reshape(2, -1)  # the bottom-layer cells
    flat = np.ravel_multi_index((ii, jj, np.zeros_like(ii)), grid.shape)
    reach = [db.arms[a].reach[ii, jj, 0] for a in ARMS]
    free = (db.distance(*ARMS)[np.ix_(flat, flat)] >= MIN_DISTANCE_MM) & np.outer(*reach)
    starts = np.argwhere(free)  # (right cell, left cell) start pairs
    table = np.flatnonzero(reach[0] | reach[1])

    def xy(c):
        return [float(grid.xs_mm[ii[c]]), float(grid.ys_mm[jj[c]])]

    while True:
        picks, places = rng.choice(table, parts, replace=False), rng.choice(table, parts, replace=False)
        if np.any(picks == places):
            continue
        data = {
            "schema": "pickplan.scene/1",
            "database": DATABASE.model_dump(),
            "min_distance_mm": MIN_DISTANCE_MM,
            "mode": 1,
            "arms": [{"name": a, "start_mm": xy(c) + [float(grid.zs_mm[0])]}
                     for a, c in zip(ARMS, starts[rng.integers(len(starts))])],
            "pieces": [{"name": f"p{n}", "pick_mm": xy(p), "place_mm": xy(q)}
                       for n, (p, q) in enumerate(zip(picks, places))],
        }
        try:
            for mode in (1, 2, 3, 4):
                pickplan.build_task(pickplan.Scene.model_validate(data | {"mode": mode}), db)
        except pickplan.InputError:
            continue
        return pickplan.Scene.model_validate(data)


def peak_mb(stats: dict) -> float | None:
    """The largest peak memory a planner process reported (translator or search)."""
    peaks = [stats[k] for k in ("translator_peak_mb", "search_peak_mb") if k in stats]
    return max(peaks) if peaks else None


def database_spec(name: str):
    """`published` (the RobotStudio study's database) or a shipped cell's computed database."""
    return DATABASE if name == "published" else ComputedDatabase(kind="computed", cell=name)


def write_results(args, markdown_text: str, machine: dict, rows: list[dict]) -> None:
    """--markdown and --json outputs of a benchmark run."""
    if args.markdown:
        args.markdown.write_text(markdown_text)
    if args.json:
        args.json.write_text(json.dumps({"machine": machine, "rows": rows}, indent=2) + "\n")


def machine_info(**extra) -> dict:
    """What a benchmark table needs to be reproduced: the command, the machine, the versions."""
    return {"command": shlex.join(["python", *sys.argv]), "nproc": len(os.sched_getaffinity(0)),
            "python": platform.python_version(), "pickplan": pickplan.__version__,
            "up-fast-downward": importlib.metadata.version("up-fast-downward"), **extra}


def run_case(case: str, scene: pickplan.Scene, db: pickplan.Database, args, via: str, time_up_parse: bool) -> dict:
    row = {"case": case, "planner": args.planner, "route": via}
    start = time.perf_counter()
    try:
        sol = pickplan.solve(scene, database=db, planner=args.planner, time_limit=args.time_limit,
                             memory_limit_mb=args.memory_limit, via=via)
    except PlanRejected as exc:
        return row | {"outcome": "plan-rejected", "error": str(exc), "total s": time.perf_counter() - start}
    total = time.perf_counter() - start
    stats, t = sol.search.stats, sol.timings
    row |= {
        "outcome": sol.outcome.value,
        "encoding": sol.pddl.encoding,
        "makespan": sol.plan.makespan if sol.plan else None,
        "ground actions": stats.get("ground_actions"),
        "render s": t["load_s"] + t["task_s"] + t["render_s"],
        "ground s": t.get("ground_s"),
        "translate s": stats.get("translate_s"),
        "search s": stats.get("search_s"),
        "decode s": t.get("decode_s"),
        "validate s": t.get("validate_s"),
        "total s": total,
        "peak MB": peak_mb(stats),
        "problem KB": round(len(sol.pddl.problem) / 1024, 1),
        "UP parse s": "skipped",
    }
    if time_up_parse and row["problem KB"] <= args.up_cap_kb:
        start = time.perf_counter()
        sol.pddl.up_problem
        row["UP parse s"] = time.perf_counter() - start
    return row


def fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def markdown(rows: list[dict], machine: dict) -> str:
    lines = [f"- {k}: `{v}`" for k, v in machine.items()]
    lines += ["- render s = load + task build + PDDL render; ground s = pickplan's own grounding (route sas); "
              "translate s = Fast Downward's translator (route files); total s = wall time of pickplan.solve "
              "(UP parse excluded: no route but up needs it)", ""]
    lines += ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(fmt(r.get(c)) for c in COLUMNS) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3, 4], choices=[1, 2, 3, 4])
    parser.add_argument("--parts", type=int, nargs="+", default=[2, 4, 6])
    parser.add_argument("--instances", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=120, help="seconds per planner run")
    parser.add_argument("--memory-limit", type=int, default=4000, help="MB per planner run")
    parser.add_argument("--planner", default="optimal", choices=sorted(pickplan.PLANNERS))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--via", nargs="+", default=["auto"], choices=["auto", *pickplan.planner.ROUTES],
                        help="routes to run side by side on every case (sas: pickplan's own grounding; "
                             "files: Fast Downward's translator)")
    parser.add_argument("--up-cap-kb", type=float, default=400, help="time the UP parse only below this problem size")
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    machine = machine_info(**{"search config": pickplan.PLANNERS[args.planner].label,
                              "limits": f"{args.time_limit:g} s, {args.memory_limit} MB per planner run"})
    db = pickplan.load_database(DATABASE)
    rows = []
    print(" | ".join(COLUMNS), flush=True)
    for parts in args.parts:
        for instance in range(args.instances):
            scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, instance]))
            for mode in args.modes:
                for via in args.via:
                    row = run_case(f"{mode}/{parts}/{instance}", scene.model_copy(update={"mode": mode}), db, args, via,
                                   time_up_parse=via == args.via[0])  # the same PDDL for every route: once
                    rows.append(row)
                    print(" | ".join(fmt(row.get(c)) for c in COLUMNS), flush=True)

    table = markdown(rows, machine)
    print("\n" + table)
    write_results(args, f"# pickplan core benchmark\n\n{table}", machine, rows)


if __name__ == "__main__":
    main()
