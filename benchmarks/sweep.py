"""Sweep planners and engines over the published sizes, side by side in one run.

Random instances of the published YuMi database (modes 1-4 x 2, 4, 6, 8, 9, 10 parts,
several seeds per size; the instances of benchmarks/core.py), solved end to end from the
scene file to a validated plan by every planner and engine given, each its own column:

    python benchmarks/sweep.py --modes 1 4 --parts 8 10 --seeds 2 --planners optimal fast --engines allocation-fd
    python benchmarks/sweep.py --parts 6 8 --seeds 1 --engines fd:blind symk:bd symk:bd,symk:bd-pre

--planners names what a user chooses (optimal, fast, anytime: the registry picks the engine
per task); --engines names engines: a strategy of pickplan.planners.registry.STRATEGIES
(allocation, allocation-fd, prioritized, batches, ...) or Fast Downward / SymK
configurations of pickplan.planners.fast_downward.configs.CONFIGS (fd:blind, symk:bd, ...),
comma-separated to run side by side as one portfolio. They run in the order given.

Per case: the run (the planner or engine named), the engine that ran (search.engine: the
registry's choice for a planner), outcome, makespan, proven, the admissible lower bound,
total s (pickplan.solve, scene file to validated plan, wall clock), cpu s (the CPU time of
pickplan and of the planner processes that ran to their end: on a shared machine the
steadier measure; a portfolio member that was killed is not counted, as its search process
is no child of pickplan's), peak MB (the largest Fast Downward / SymK process: each reports
its own peak; pickplan's own process is not counted), pickplan MB (the resident memory of
the sweep's own process at its highest so far: no case's own peak is higher; pickplan's
searches in numpy run there), and the winning member of a portfolio; for those that report
ever better plans (anytime) the first plan's makespan and time (first plan, first s).
Proven makespans of the same case must agree: the summary says so, or names the cases
where they do not.
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pickplan
from pickplan.errors import InputError
from pickplan.planners.base import PlanRejected
from pickplan.planners.fast_downward.portfolio import ROUTES

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import Run, add_run_arguments, database_spec, machine_info, peak_mb, random_scene, write_results  # noqa: E402

COLUMNS = (
    "case",
    "run",
    "engine",
    "outcome",
    "makespan",
    "proven",
    "lower bound",
    "total s",
    "cpu s",
    "peak MB",
    "pickplan MB",
    "winner",
    "first plan",
    "first s",
)


def cpu_s() -> float:
    """CPU seconds of this process and of its waited-for descendants (planner processes that ran to their end)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def scene_file(scene: pickplan.Scene, folder: Path, name: str) -> Path:
    path = folder / f"{name}.json"
    path.write_text(scene.model_dump_json(by_alias=True))
    return path


def run_case(case: str, path: Path, run: Run, args) -> dict:
    row = {"case": case, "run": run.name}
    start, cpu_start = time.perf_counter(), cpu_s()
    first = []  # anytime's first plan: (makespan, seconds since the start)

    def on_plan(plan: pickplan.Plan) -> None:
        if not first:
            first.append((plan.makespan, time.perf_counter() - start))

    try:
        sol = pickplan.solve(
            path,
            time_limit=args.time_limit,
            memory_limit_mb=args.memory_limit,
            on_plan=on_plan if run.reports_plans else None,
            via=args.via,
            **run.solve_args,
        )
    except PlanRejected as exc:
        return row | {"outcome": "plan-rejected", "error": str(exc), "total s": time.perf_counter() - start}
    except InputError as exc:  # e.g. an engine that does not plan this task, or a route it reads no input by
        print(f"{case} {run.name}: {exc}", file=sys.stderr)
        return row | {"outcome": "error", "error": str(exc), "total s": time.perf_counter() - start}
    stats = sol.search.stats
    return row | {
        "engine": sol.search.engine,
        "outcome": sol.outcome.value,
        "makespan": sol.plan.makespan if sol.plan else None,
        "proven": bool(sol.plan and sol.plan.optimal),
        "lower bound": sol.prepared.lower_bound,
        "total s": time.perf_counter() - start,
        "cpu s": cpu_s() - cpu_start,
        "peak MB": peak_mb(stats),
        "pickplan MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "winner": stats.get("winner"),
        "members": stats.get("members"),
        "first plan": first[0][0] if first else None,
        "first s": first[0][1] if first else None,
    }


def disagreements(rows: list[dict]) -> list[str]:
    proven: dict[str, set[int]] = {}
    for r in rows:
        if r.get("proven"):
            proven.setdefault(r["case"], set()).add(r["makespan"])
    return [f"{case}: {sorted(values)}" for case, values in proven.items() if len(values) > 1]


def summary(rows: list[dict], names: list[str]) -> list[str]:
    """Per planner or engine: cases proven within the limit, and the largest time and memory."""
    lines = [
        "| run | proven | proven within 10 s (wall) | slowest proven s (wall) | slowest proven cpu s | "
        "peak MB max | pickplan MB max |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in names:
        mine = [r for r in rows if r["run"] == name]
        proven = [r for r in mine if r.get("proven")]
        fast = [r for r in proven if r["total s"] <= 10]
        peaks = [r["peak MB"] for r in mine if r.get("peak MB")]
        lines.append(
            f"| {name} | {len(proven)}/{len(mine)} | {len(fast)}/{len(mine)} | "
            f"{fmt(max((r['total s'] for r in proven), default=None))} | "
            f"{fmt(max((r['cpu s'] for r in proven), default=None))} | {fmt(max(peaks, default=None))} | "
            f"{fmt(max((r['pickplan MB'] for r in mine if 'pickplan MB' in r), default=None))} |"
        )
    return lines


def fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3, 4], choices=[1, 2, 3, 4])
    parser.add_argument("--parts", type=int, nargs="+", default=[2, 4, 6, 8, 9, 10])
    parser.add_argument("--seeds", type=int, default=2, help="random instances per size")
    add_run_arguments(parser, planners=["optimal"])
    parser.add_argument("--time-limit", type=float, default=10, help="seconds per planner run")
    parser.add_argument("--memory-limit", type=int, default=2000, help="MB per planner run (shared by a portfolio)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--database",
        default="published",
        help="published (the RobotStudio study's, default) or a shipped cell's computed database (yumi, ...)",
    )
    parser.add_argument(
        "--crowded",
        action="store_true",
        help="instances where the arms' interference decides the plan: the arms start close together and "
        "half the parts are dropped where another part lies (core.random_scene)",
    )
    parser.add_argument(
        "--via",
        default="auto",
        choices=("auto", *ROUTES),
        help="the route to Fast Downward / SymK (pickplan.solve's via), for every run; engines that run "
        "no planner process (allocation, prioritized, ...) take only auto",
    )
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    machine = machine_info(
        limits=f"{args.time_limit:g} s, {args.memory_limit} MB per planner run",
        runs={r.name: r.description for r in args.runs},
        via=args.via,
    )
    spec = database_spec(args.database)
    db = pickplan.load_database(spec)

    rows = []
    print(" | ".join(COLUMNS), flush=True)
    with tempfile.TemporaryDirectory(prefix="pickplan-sweep-") as tmp:
        for parts in args.parts:
            for seed in range(args.seeds):
                scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, seed]), spec, args.crowded)
                for mode in args.modes:
                    case = f"{mode}/{parts}/{seed}"
                    path = scene_file(scene.model_copy(update={"mode": mode}), Path(tmp), case.replace("/", "-"))
                    for run in args.runs:
                        row = run_case(case, path, run, args)
                        rows.append(row)
                        print(" | ".join(fmt(row.get(c)) for c in COLUMNS), flush=True)

    table = [f"- {k}: `{v}`" for k, v in machine.items()] + [""]
    table += ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    table += ["| " + " | ".join(fmt(r.get(c)) for c in COLUMNS) + " |" for r in rows]
    table += ["", *summary(rows, [r.name for r in args.runs]), ""]
    wrong = disagreements(rows)
    table.append(
        f"Proven makespans disagree: {'; '.join(wrong)}"
        if wrong
        else "Every proven makespan agrees across planners and engines."
    )
    text = "\n".join(table) + "\n"
    print("\n" + text)
    write_results(args, f"# pickplan planner sweep\n\n{text}", machine, rows)


if __name__ == "__main__":
    main()
