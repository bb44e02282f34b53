"""Cycle time of the published instances with --timing limits, beside makespan x step duration.

    python benchmarks/export_timing.py            # 2 and 4 parts, modes 1 and 4 (a few seconds)

Solves the first N parts of examples/published_10parts.yaml optimally and exports each plan
with --timing limits (pickplan.programs.export.render_export, nothing written). Which of several
optimal plans the planner returns decides the cycle time, so the numbers describe these
plans, not a bound.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pickplan
from pickplan.programs.export import render_export

EXAMPLE = Path(__file__).resolve().parents[1] / "examples/published_10parts.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 4])
    args = parser.parse_args()
    base = pickplan.load_scene(EXAMPLE)
    print("| instance | makespan x step | cycle time, --timing limits | ratio | export |")
    print("|---|---|---|---|---|")
    for parts in args.parts:
        for mode in args.modes:
            scene = base.model_copy(update={"mode": mode, "pieces": base.parts[:parts]})
            plan = pickplan.solve(scene).plan
            start = time.perf_counter()
            _, motion = render_export(plan, "rapid", timing="limits")
            export_s = time.perf_counter() - start
            print(
                f"| {parts} parts, mode {mode} | {plan.makespan} x {plan.step_duration_s:g} s = "
                f"{motion.nominal_s:g} s | {motion.cycle_time_s:.3f} s | {motion.cycle_time_s / motion.nominal_s:.2f} "
                f"| {export_s * 1000:.0f} ms |",
                flush=True,
            )


if __name__ == "__main__":
    main()
