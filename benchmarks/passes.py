"""Where the allocation proof's time goes (--engine allocation, what optimal runs on two arms)
on one instance of the sweep: its phases, and each pass of the searches over the allocations
of the parts to the arms (pickplan.planners.allocation.prove) with the allocations and
states it searched.

    python benchmarks/passes.py MODE/PARTS/SEED

The case is mode/parts/seed of benchmarks/sweep.py's instances (--seed as there), e.g. the
sweep's slowest case for the proof, mode 3 with 10 parts and seed 2. Each pass
runs one search per core side by side: a row per search, its bound (plans shorter than it),
its allocations, its states and its wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.planners.allocation.joint_search import AllocationSearch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import DATABASE, random_scene  # noqa: E402  (the sweep's instances)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case", help="mode/parts/seed, as benchmarks/sweep.py names its cases")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    mode, parts, seed = map(int, args.case.split("/"))
    db = pickplan.load_database(DATABASE)
    scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, seed])).model_copy(update={"mode": mode})

    searches = []
    run = AllocationSearch.run

    def timed(search, shorter_than, deadline=None):  # each search of a pass, as it ends
        start, bound = time.perf_counter(), shorter_than()
        try:
            return run(search, shorter_than, deadline)
        finally:
            searches.append((bound, len(search.allocations), search.states, time.perf_counter() - start))

    AllocationSearch.run = timed
    start = time.perf_counter()
    prepared = pickplan.prepare(scene, db)
    prepare_s = time.perf_counter() - start
    solution = pickplan.solve(prepared, engine="allocation")
    total_s = time.perf_counter() - start
    print(
        f"{args.case}: {solution.outcome.value}, makespan {solution.plan.makespan if solution.plan else None}, "
        f"lower bound {prepared.lower_bound}; prepare {prepare_s:.2f} s, solve {total_s - prepare_s:.2f} s "
        f"(timings {', '.join(f'{k} {v:.2f}' for k, v in solution.timings.items())})"
    )
    print(f"stats: {solution.search.stats}")
    print("| pass: shorter than | allocations | states | s |\n|---|---|---|---|")
    for row in searches:
        print("| " + " | ".join(str(round(x, 3)) for x in row) + " |")


if __name__ == "__main__":
    main()
