"""Planners and engines side by side where the arms' interference dominates: a 2 x 9 corridor
(a synthetic database: both arms reach every waypoint, and two waypoints collide unless they
are 150 mm apart, i.e. two cells), the arms starting at its two ends, random parts. Up to 6
parts a plan exists; with 7 and 8, none does (every allocation's task must be searched to
its end), the case the allocation searches in numpy do worst.

    python benchmarks/interference.py --parts 6 7 8 --planners optimal --engines allocation-fd

--planners names what a user chooses (optimal, fast, anytime), --engines a strategy or Fast
Downward / SymK configurations (allocation, allocation-fd, prioritized, symk:bd, ...); each
is a row per part count, in the order given.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pickplan

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import open_db, write_scene  # noqa: E402  (the tests' synthetic databases)
from core import add_run_arguments  # noqa: E402


def corridor_scene(folder: Path, parts: int, seed: int) -> Path:
    db = open_db(nx=2, ny=9)
    ij = np.array([(i, j) for i in range(2) for j in range(9)])
    db.dist = (100 * np.abs(ij[:, None, :] - ij[None, :, :]).max(axis=2)).astype(int)
    rng = np.random.default_rng(seed)
    cells = [(i, j) for i in range(2) for j in range(9)]
    picks, places = rng.choice(len(cells), parts, replace=False), rng.choice(len(cells), parts, replace=False)
    return write_scene(
        folder / "scene.yaml",
        db.write(folder / "db"),
        mode=2,
        min_distance_mm=150,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 8, 0)}],
        pieces=[
            {"name": f"p{n}", "pick_mm": db.xy(*cells[a]), "place_mm": db.xy(*cells[b])}
            for n, (a, b) in enumerate(zip(picks, places, strict=True))
        ],
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--parts", type=int, nargs="+", default=[6, 7, 8])
    add_run_arguments(parser, planners=["optimal"], engines=["allocation-fd"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=300)
    args = parser.parse_args()
    print(
        "| parts | run | engine | outcome | makespan | lower bound | allocations searched | passes | s |\n"
        "|---|---|---|---|---|---|---|---|---|"
    )
    for parts in args.parts:
        with tempfile.TemporaryDirectory(prefix="pickplan-interference-") as tmp:
            path = corridor_scene(Path(tmp), parts, args.seed)
            for run in args.runs:
                start = time.perf_counter()
                solution = pickplan.solve(path, time_limit=args.time_limit, memory_limit_mb=2000, **run.solve_args)
                stats = solution.search.stats
                print(
                    f"| {parts} | {run.name} | {solution.search.engine} | {solution.outcome.value} | "
                    f"{solution.plan.makespan if solution.plan else '-'} | {solution.prepared.lower_bound} | "
                    f"{stats.get('searched', '-')} of {stats.get('allocations', '-')} | {stats.get('passes', '-')} | "
                    f"{time.perf_counter() - start:.1f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
