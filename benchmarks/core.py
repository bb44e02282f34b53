"""Benchmark the core pipeline on random instances of the published YuMi database.

For each navigation mode and part count, solve seeded random instances and record the
time of every phase, the ground actions, the peak memory and the outcome, by every route
to Fast Downward / SymK given (--via), side by side:

    python benchmarks/core.py --modes 1 2 --parts 2 --time-limit 60 --markdown out.md
    python benchmarks/core.py --modes 1 4 --parts 2 4 --via sas files --engine fd:blind

--planner names what a user chooses (optimal, fast, anytime), --engine a strategy or Fast
Downward / SymK configurations instead (pickplan.planners.registry); the routes apply to the
engines that read the task by them (Fast Downward / SymK configurations and the strategies
that run them), so route comparisons name such an engine.

A random instance (pickplan.sets.instances.random_scene) puts every arm at a reachable,
collision-free bottom-layer (Z = 180) waypoint and gives each part distinct pick and place
cells that one arm can serve. Instance (parts, n) is the same for every mode, so the modes
compare like with like.
This module also holds what the other benchmarks share: the instances, the machine
description, and the --planners / --engines arguments of the scripts that compare them.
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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pickplan
from pickplan.errors import InputError
from pickplan.planners.base import PlanRejected
from pickplan.planners.fast_downward.configs import portfolio_configs
from pickplan.planners.fast_downward.portfolio import ROUTES
from pickplan.planners.registry import CHOICES, PLANNERS, STRATEGIES
from pickplan.scene.scene import ComputedDatabase, PublishedDatabase
from pickplan.sets.instances import MIN_DISTANCE_MM, random_scene  # noqa: F401  (the benchmarks' instances)

DATABASE = PublishedDatabase(kind="published")  # shipped with pickplan; PICKPLAN_SEED_DB names another folder
ARMS = ("right", "left")
COLUMNS = (
    "case",
    "encoding",
    "route",
    "run",
    "outcome",
    "makespan",
    "ground actions",
    "render s",
    "UP parse s",
    "ground s",
    "translate s",
    "search s",
    "decode s",
    "validate s",
    "total s",
    "peak MB",
)


def peak_mb(stats: dict) -> float | None:
    """The largest peak memory a planner process reported (translator or search)."""
    peaks = [stats[k] for k in ("translator_peak_mb", "search_peak_mb") if k in stats]
    return max(peaks) if peaks else None


def database_spec(name: str):
    """`published` (the RobotStudio study's database) or a shipped cell's computed database."""
    return DATABASE if name == "published" else ComputedDatabase(kind="computed", cell=name)


@dataclass(frozen=True)
class Run:
    """One column of a comparison: what a user chooses (kind "planner": optimal, fast, anytime)
    or an engine (kind "engine": a registry strategy, or Fast Downward / SymK configurations
    side by side), named by that name."""

    kind: str
    name: str

    @property
    def solve_args(self) -> dict:
        """pickplan.solve's keyword for it: planner=NAME or engine=NAME."""
        return {self.kind: self.name}

    @property
    def description(self) -> str:
        if self.kind == "planner":
            engines = " or ".join(dict.fromkeys(c.engine for c in CHOICES if c.planner == self.name))
            return f"--planner {self.name}: the registry's engine for the task ({engines})"
        if self.name in STRATEGIES:
            return f"--engine {self.name}: {STRATEGIES[self.name].description}"
        return f"--engine {self.name}: " + " | ".join(c.label for c in portfolio_configs(self.name))

    @property
    def reports_plans(self) -> bool:
        """Whether it reports ever better plans as it finds them (anytime)."""
        if self.kind == "planner":
            return self.name == "anytime"
        if self.name in STRATEGIES:
            return self.name.startswith("anytime-")
        return any(c.iterated for c in portfolio_configs(self.name))


def engine_name(text: str) -> str:
    """argparse type of an engine: a registry strategy or comma-separated Fast Downward / SymK configurations."""
    if text in PLANNERS:
        raise argparse.ArgumentTypeError(f"'{text}' is a planner (what a user chooses), not an engine")
    if text not in STRATEGIES:
        try:
            portfolio_configs(text)
        except InputError as exc:
            message = str(exc).removeprefix("--engine: ")
            raise argparse.ArgumentTypeError(f"{message}; or a strategy: {', '.join(STRATEGIES)}") from None
    return text


def add_run_arguments(parser: argparse.ArgumentParser, planners=("optimal",), engines=()) -> None:
    """--planners and --engines, gathered in the order given into args.runs (a list of Run; by
    default the planners and engines given here). Each name is its own column."""

    def action(kind: str):
        class AddRuns(argparse.Action):
            def __call__(self, parser, namespace, values, option_string=None):
                if not getattr(namespace, "_runs_given", False):  # the first on the command line replaces the default
                    namespace._runs_given, namespace.runs = True, []
                for name in values:
                    if any(r.name == name for r in namespace.runs):
                        parser.error(f"{option_string}: '{name}' is named twice")
                    namespace.runs.append(Run(kind, name))

        return AddRuns

    default = [Run("planner", p) for p in planners] + [Run("engine", e) for e in engines]
    parser.set_defaults(runs=default)
    parser.add_argument(
        "--planners",
        nargs="+",
        choices=PLANNERS,
        action=action("planner"),
        metavar="PLANNER",
        help=f"what a user chooses, each its own column: {', '.join(PLANNERS)} (default runs: "
        f"{' '.join(r.name for r in default)})",
    )
    parser.add_argument(
        "--engines",
        nargs="+",
        type=engine_name,
        action=action("engine"),
        metavar="ENGINE",
        help=f"engines, each its own column: a strategy ({', '.join(STRATEGIES)}) or Fast Downward / SymK "
        "configurations, comma-separated to run side by side (fd:blind, symk:bd,symk:bd-pre, ...; "
        "pickplan.planners.fast_downward.configs.CONFIGS). --planners and --engines run in the order given",
    )


def write_results(args, markdown_text: str, machine: dict, rows: list[dict]) -> None:
    """--markdown and --json outputs of a benchmark run."""
    if args.markdown:
        args.markdown.write_text(markdown_text)
    if args.json:
        args.json.write_text(json.dumps({"machine": machine, "rows": rows}, indent=2) + "\n")


def machine_info(**extra) -> dict:
    """What a benchmark table needs to be reproduced: the command, the machine, the versions."""
    return {
        "command": shlex.join(["python", *sys.argv]),
        "nproc": len(os.sched_getaffinity(0)),
        "python": platform.python_version(),
        "pickplan": pickplan.__version__,
        "up-fast-downward": importlib.metadata.version("up-fast-downward"),
        **extra,
    }


def run_case(
    case: str, scene: pickplan.Scene, db: pickplan.Database, run: Run, args, via: str, time_up_parse: bool
) -> dict:
    row = {"case": case, "run": run.name, "route": via}
    start = time.perf_counter()
    try:
        sol = pickplan.solve(
            scene,
            database=db,
            time_limit=args.time_limit,
            memory_limit_mb=args.memory_limit,
            via=via,
            **run.solve_args,
        )
    except PlanRejected as exc:
        return row | {"outcome": "plan-rejected", "error": str(exc), "total s": time.perf_counter() - start}
    except InputError as exc:  # e.g. a route the engine reads no input by
        print(f"{case} {run.name} via {via}: {exc}", file=sys.stderr)
        return row | {"outcome": "error", "error": str(exc), "total s": time.perf_counter() - start}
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
        _ = sol.pddl.up_problem  # parsed on first access
        row["UP parse s"] = time.perf_counter() - start
    return row


def fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def markdown(rows: list[dict], machine: dict) -> str:
    lines = [f"- {k}: `{v}`" for k, v in machine.items()]
    lines += [
        "- render s = load + task build + PDDL render; ground s = pickplan's own grounding (route sas); "
        "translate s = Fast Downward's translator (route files); total s = wall time of pickplan.solve "
        "(UP parse excluded: no route but up needs it)",
        "",
    ]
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
    parser.add_argument("--planner", default="optimal", choices=PLANNERS, help="what a user chooses")
    parser.add_argument(
        "--engine",
        type=engine_name,
        help="an engine instead of --planner's choice: a strategy or Fast Downward / SymK configurations "
        "(fd:blind, symk:bd,symk:bd-pre, ...)",
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--via",
        nargs="+",
        default=["auto"],
        choices=["auto", *ROUTES],
        help="routes to run side by side on every case (sas: pickplan's own grounding; "
        "files: Fast Downward's translator)",
    )
    parser.add_argument("--up-cap-kb", type=float, default=400, help="time the UP parse only below this problem size")
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    run = Run("engine", args.engine) if args.engine else Run("planner", args.planner)
    machine = machine_info(
        **{
            "run": run.description,
            "limits": f"{args.time_limit:g} s, {args.memory_limit} MB per planner run",
        }
    )
    db = pickplan.load_database(DATABASE)
    rows = []
    print(" | ".join(COLUMNS), flush=True)
    for parts in args.parts:
        for instance in range(args.instances):
            scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, instance]))
            for mode in args.modes:
                for via in args.via:
                    row = run_case(
                        f"{mode}/{parts}/{instance}",
                        scene.model_copy(update={"mode": mode}),
                        db,
                        run,
                        args,
                        via,
                        time_up_parse=via == args.via[0],
                    )  # the same PDDL for every route: once
                    rows.append(row)
                    print(" | ".join(fmt(row.get(c)) for c in COLUMNS), flush=True)

    table = markdown(rows, machine)
    print("\n" + table)
    write_results(args, f"# pickplan core benchmark\n\n{table}", machine, rows)


if __name__ == "__main__":
    main()
