"""The collision check of pickplan's own grounding in its forms, side by side (performance issue).

    python benchmarks/collisions.py --cases published:8:4:0 yumi_fine:2:4:0:1 --planners symk-bd blind lama-first

A case is DATABASE:PARTS:MODE:SEED[:LAYERS]: DATABASE `published` (the RobotStudio study)
or a shipped cell (`yumi`, `yumi_fine`), the instance of benchmarks/core.py's generator
drawn with the seed [1, PARTS, SEED] (the sweep's instances), LAYERS the travel layers
(default: all in modes 3-4). Each form of pickplan.sas.joint_sas ("areas": second-arm
operators per column/pillar of first-arm waypoints; "axioms": one operator per action and
a derived `blocked` variable per waypoint) is handed to each planner configuration
alone, whatever form it reads by default. Per run: operators, grounding s, the planner's
outcome, makespan, its own search s, planner wall s (process start to plan), peak MB.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.planner import CONFIGS, run_planner
from pickplan.plan import steps_from_actions
from pickplan.sas import joint_sas

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import database_spec, fmt, machine_info, peak_mb, random_scene, write_results  # noqa: E402

COLUMNS = ("case", "form", "planner", "operators", "ground s", "outcome", "makespan", "search s", "planner s",
           "peak MB")
FORMS = ("areas", "axioms", "flags")


def prepare_case(case: str) -> tuple[pickplan.Prepared, str]:
    name, parts, mode, seed, *layers = case.split(":")
    spec = database_spec(name)
    db = pickplan.load_database(spec)
    scene = random_scene(db, int(parts), np.random.default_rng([1, int(parts), int(seed)]))
    scene = scene.model_copy(update={"database": spec, "mode": int(mode), "layers": int(layers[0]) if layers else None})
    return pickplan.prepare(scene, database=db, encoding="joint"), case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", nargs="+", default=["published:8:4:0", "yumi_fine:2:4:0:1"])
    parser.add_argument("--planners", nargs="+", default=["symk-bd", "blind", "lama-first"], choices=list(CONFIGS))
    parser.add_argument("--time-limit", type=float, default=60)
    parser.add_argument("--memory-limit", type=int, default=4000)
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    rows = []
    print(" | ".join(COLUMNS), flush=True)
    for case in args.cases:
        prepared, label = prepare_case(case)
        for form in FORMS:
            start = time.perf_counter()
            sas = joint_sas(prepared.task, form)
            ground_s = time.perf_counter() - start
            for planner in args.planners:
                # the member reads the task under its default form's key: here the form under test
                result = run_planner(prepared.pddl, planner, args.time_limit, args.memory_limit, "sas",
                                     {CONFIGS[planner].sas_collisions: sas})
                makespan = None
                if result.actions is not None:
                    makespan = len(steps_from_actions(prepared.task, "joint", result.actions))
                row = {"case": label, "form": form, "planner": planner, "operators": sas.n_operators,
                       "ground s": ground_s, "outcome": result.outcome.value, "makespan": makespan,
                       "search s": result.stats.get("search_s"), "planner s": result.time_s,
                       "peak MB": peak_mb(result.stats)}
                rows.append(row)
                print(" | ".join(fmt(row[c]) for c in COLUMNS), flush=True)
    machine = machine_info()
    table = [f"- {k}: `{v}`" for k, v in machine.items()] + ["", "| " + " | ".join(COLUMNS) + " |",
                                                             "|" + "---|" * len(COLUMNS)]
    table += ["| " + " | ".join(fmt(r[c]) for c in COLUMNS) + " |" for r in rows]
    write_results(args, "\n".join(table) + "\n", machine, rows)


if __name__ == "__main__":
    main()
