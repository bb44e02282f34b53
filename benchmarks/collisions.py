"""The collision check of pickplan's own grounding in its forms, side by side, by each engine.

    python benchmarks/collisions.py --cases published:8:4:0 yumi_fine:2:4:0:1 --engines symk:bd fd:blind fd:lama-first

A case is DATABASE:PARTS:MODE:SEED[:LAYERS]: DATABASE `published` (the RobotStudio study)
or a shipped cell (`yumi`, `yumi_fine`), the instance of benchmarks/core.py's generator
drawn with the seed [1, PARTS, SEED] (the sweep's instances), LAYERS the travel layers
(default: all in modes 3-4). Each form of pickplan.encodings.sas.joint_sas ("areas":
second-arm operators per column/pillar of first-arm waypoints; "axioms": one operator per
action and a derived `blocked` variable per waypoint; "flags": the same `blocked` as plain
variables that the first arm's moves set) is handed to each engine, a Fast Downward / SymK
configuration of pickplan.planners.fast_downward.configs.CONFIGS, alone, whatever form it
reads by default. Per run: operators, grounding s, the engine's outcome, makespan, its own
search s, planner wall s (process start to plan), peak MB.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.encodings.decode import steps_from_actions
from pickplan.encodings.sas import joint_sas
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.portfolio import run_planner

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import database_spec, fmt, machine_info, peak_mb, random_scene, write_results  # noqa: E402

COLUMNS = (
    "case",
    "form",
    "engine",
    "operators",
    "ground s",
    "outcome",
    "makespan",
    "search s",
    "planner s",
    "peak MB",
)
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
    parser.add_argument(
        "--engines",
        nargs="+",
        default=["symk:bd", "fd:blind", "fd:lama-first"],
        choices=list(CONFIGS),
        metavar="ENGINE",
        help=f"Fast Downward / SymK configurations, each its own column: {', '.join(CONFIGS)}",
    )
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
            for engine in args.engines:
                config = CONFIGS[engine]
                # the member reads the task under its default form's key: here the form under test
                result = run_planner(
                    prepared.pddl,
                    [config],
                    args.time_limit,
                    args.memory_limit,
                    "sas",
                    {config.sas_collisions: sas},
                )
                makespan = None
                if result.actions is not None:
                    makespan = len(steps_from_actions(prepared.task, "joint", result.actions))
                row = {
                    "case": label,
                    "form": form,
                    "engine": engine,
                    "operators": sas.n_operators,
                    "ground s": ground_s,
                    "outcome": result.outcome.value,
                    "makespan": makespan,
                    "search s": result.stats.get("search_s"),
                    "planner s": result.time_s,
                    "peak MB": peak_mb(result.stats),
                }
                rows.append(row)
                print(" | ".join(fmt(row[c]) for c in COLUMNS), flush=True)
    machine = machine_info(engines={e: CONFIGS[e].label for e in args.engines})
    table = [f"- {k}: `{v}`" for k, v in machine.items()] + [
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    table += ["| " + " | ".join(fmt(r[c]) for c in COLUMNS) + " |" for r in rows]
    write_results(args, "\n".join(table) + "\n", machine, rows)


if __name__ == "__main__":
    main()
