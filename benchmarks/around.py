"""Prioritized planning's plans around a tour: the sweeps of
pickplan.planners.prioritized.around, in the other arm's own order and in any order, against
Fast Downward's A* with the order free (tests/reference/around_astar.py, the reference the
tests hold the sweeps to), on the same tours, side by side.

For every instance of the sweep's sizes (benchmarks/core.py's instances), every one of
prioritized planning's candidate allocations of the parts and both leaders, where a plan can
follow the tour (prioritized.planner._leaves_room): the leader's least tour alone, the other
arm planned around it by the sweep in the order of its own least tour, by the sweep in any
order, and by A*, all three unbounded:

    python benchmarks/around.py --parts 8 9 10 --seeds 4

Per tour: the makespans and times; the summary counts the tours where each sweep gives
A*'s optimum (the sweep in any order must, on every tour), the ratio where the one in
order does not, and the tours where its order admits no plan.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

import pickplan
from pickplan.planners.bounds import candidate_allocations
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.prioritized import planner as prioritized
from pickplan.planners.prioritized.around import around_in_any_order, around_in_order, joint_tour, one_blas_thread

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from core import DATABASE, machine_info, random_scene, write_results  # noqa: E402  (same instances)
from reference.around_astar import reference_around  # noqa: E402  (the tests' reference)

COLUMNS = ("case", "allocation", "leader", "tour", "in order", "in order s", "any order", "any order s", "A*", "A* s")


def tours_of(prepared, allocations: int):
    """(allocation number, leader, the leader's tour, the other arm's tour) where a plan can follow."""
    task = prepared.task
    for n, allocation in enumerate(candidate_allocations(task, allocations, prepared.allocations)):
        parts = [[name for name, arm in allocation.arm_of.items() if arm == a] for a in (0, 1)]
        tours = [prioritized.tour_alone(task, a, parts[a]) for a in (0, 1)]
        if None in tours:
            continue
        for leader in (0, 1):
            if prioritized._leaves_room(task, leader, tours[leader], parts[1 - leader]):
                yield n, leader, tours[leader], tours[1 - leader]


def a_star(task, leader: int, tour, time_limit: float):
    """The reference's plan steps around the tour (None: no plan), its order free."""
    return reference_around(task, leader, tour, time_limit, None)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3, 4], choices=[1, 2, 3, 4])
    parser.add_argument("--parts", type=int, nargs="+", default=[8, 9, 10])
    parser.add_argument("--seeds", type=int, default=4, help="random instances per size")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=60, help="seconds per A* search")
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    machine = machine_info(allocations=prioritized.ALLOCATIONS_TRIED, reference=CONFIGS["fd:arm-pdbs"].label)
    db = pickplan.load_database(DATABASE)

    rows = []
    print(" | ".join(COLUMNS), flush=True)
    with one_blas_thread():  # (as prioritized planning runs the sweeps)
        measure(args, db, rows)
    lines = summary(rows)
    print("\n" + "\n".join(lines))
    table = [f"- {k}: `{v}`" for k, v in machine.items()] + ["", *lines, ""]
    write_results(
        args,
        "# prioritized planning's plans around a tour: the sweeps against A*\n\n" + "\n".join(table),
        machine,
        rows,
    )


def measure(args, db, rows: list[dict]) -> None:
    for parts in args.parts:
        for seed in range(args.seeds):
            scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, seed]))
            for mode in args.modes:
                prepared = pickplan.prepare(scene.model_copy(update={"mode": mode}), database=db)
                task = prepared.task
                for allocation, leader, tour, own in tours_of(prepared, prioritized.ALLOCATIONS_TRIED):
                    row = {
                        "case": f"{mode}/{parts}/{seed}",
                        "allocation": allocation,
                        "leader": leader,
                        "tour": len(tour),
                    }
                    order = prioritized.delivery_order(task, own)
                    joint = joint_tour(task, leader, tour)
                    for name, plan in (
                        ("in order", partial(around_in_order, task, [leader], joint, 1 - leader, order)),
                        ("any order", partial(around_in_any_order, task, [leader], joint, 1 - leader, order)),
                        ("A*", partial(a_star, task, leader, tour, args.time_limit)),
                    ):
                        start = time.perf_counter()
                        steps = plan()
                        row |= {name: None if steps is None else len(steps), f"{name} s": time.perf_counter() - start}
                    rows.append(row)
                    print(" | ".join(str(round(v, 3) if isinstance(v, float) else v) for v in row.values()), flush=True)


def summary(rows: list[dict]) -> list[str]:
    both = [r for r in rows if r["A*"] is not None]
    swept = [r for r in both if r["in order"] is not None]
    ratios = [r["in order"] / r["A*"] for r in swept]
    times = ", ".join(
        f"{name} {statistics.median(r[name + ' s'] for r in rows):.3f} / {max(r[name + ' s'] for r in rows):.3f}"
        for name in ("in order", "any order", "A*")
    )
    return [
        f"- tours: {len(rows)}; with a plan around them (A*): {len(both)}",
        f"- the sweep in any order gives A*'s makespan (or, as A*, none) on "
        f"{sum(r['any order'] == r['A*'] for r in rows)} of {len(rows)} (an error wherever not)",
        f"- the sweep in order gives A*'s optimum on {sum(r['in order'] == r['A*'] for r in swept)}, a longer plan on "
        f"{sum(r['in order'] > r['A*'] for r in swept)} (mean {statistics.mean(ratios):.3f}x, worst "
        f"{max(ratios):.3f}x over all with a plan), none in its order on {len(both) - len(swept)}; shorter than "
        f"A*'s (an error: A* is optimal over every order): {sum(r['in order'] < r['A*'] for r in swept)}",
        f"- seconds per tour, median / max: {times}",
    ]


if __name__ == "__main__":
    main()
