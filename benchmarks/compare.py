"""Encodings, routes, planners and engines side by side, in one run, as ratios to the published encoding.

For the same scenes (seeded random instances of the given modes x part counts on the
published YuMi database, as in core.py, and optionally the published instance), run every
configuration ENCODING:ROUTE:RUN with the same per-run time and memory limits, on the
same machine and planner build, and print one table:

    python benchmarks/compare.py --modes 1 2 3 4 --parts 2 4 --published-instance \\
        --configs published:files:optimal joint:auto:optimal joint:sas:allocation-fd --json out.json
    python benchmarks/compare.py --modes 1 2 --parts 2 \\
        --configs published:files:fd:blind joint:files:fd:blind joint:sas:fd:blind

ENCODING is one of pickplan.encodings.pddl.ENCODINGS; ROUTE how Fast Downward / SymK read
the task (sas, files, up; auto: sas for the joint encoding, else files); RUN a planner (what
a user chooses: optimal, fast, anytime) or an engine (a strategy of
pickplan.planners.registry.STRATEGIES, or Fast Downward / SymK configurations, comma-separated
to run side by side: fd:blind, symk:bd,symk:bd-pre). A route other than auto applies only
to engines that read the task by it: the strategies that run no planner process (allocation,
prioritized, ...) take auto, and a planner that picks one of them on the case is an error
row there.

"time x" and "memory x" are how many times less total time and peak memory a row needs than
the published encoding on the same case (published rows: 1.00). Where the published run hit
a limit, its true cost is unknown but at least the limit: the ratio is then shown as ">x".
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

import pickplan
from pickplan.encodings.pddl import ENCODINGS
from pickplan.planners.base import PlanRejected
from pickplan.planners.fast_downward.portfolio import ROUTES
from pickplan.planners.registry import PLANNERS

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import DATABASE, Run, engine_name, machine_info, peak_mb, random_scene, write_results  # noqa: E402

BASELINE = "published"
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
COLUMNS = (
    "case",
    "encoding",
    "route",
    "run",
    "engine",
    "outcome",
    "makespan",
    "proven optimal",
    "ground actions",
    "translate s",
    "translate CPU s",
    "search s",
    "total s",
    "peak MB",
    "time x",
    "memory x",
)
LIMITED = {pickplan.Outcome.TIMEOUT.value, pickplan.Outcome.OUT_OF_MEMORY.value}


@dataclass(frozen=True)
class Config:
    encoding: str
    route: str
    run: Run

    @classmethod
    def parse(cls, text: str) -> Config:
        parts = text.split(":", 2)  # an engine may hold colons itself: fd:blind, symk:bd,symk:bd-pre
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"'{text}': expected ENCODING:ROUTE:RUN, e.g. joint:auto:optimal")
        encoding, route, name = parts
        for value, known, what in ((encoding, ENCODINGS, "encoding"), (route, ("auto", *ROUTES), "route")):
            if value not in known:
                raise argparse.ArgumentTypeError(f"'{text}': unknown {what} '{value}' (known: {', '.join(known)})")
        if name in PLANNERS:
            return cls(encoding, route, Run("planner", name))
        try:
            return cls(encoding, route, Run("engine", engine_name(name)))
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"'{text}': {exc}; or a planner: {', '.join(PLANNERS)}") from None


def published_instance(parts: int, mode: int) -> pickplan.Scene:
    """The authors' instance: arm starts and the first `parts` of their ten parts."""
    data = yaml.safe_load((EXAMPLES / "published_10parts.yaml").read_text())
    data |= {"database": DATABASE.model_dump(), "mode": mode, "pieces": data["pieces"][:parts]}
    return pickplan.Scene.model_validate(data)


def run(case: str, scene: pickplan.Scene, db: pickplan.Database, config: Config, args) -> dict:
    row = {"case": case, "encoding": config.encoding, "route": config.route, "run": config.run.name}
    start = time.perf_counter()
    try:
        sol = pickplan.solve(
            scene,
            database=db,
            time_limit=args.time_limit,
            memory_limit_mb=args.memory_limit,
            encoding=config.encoding,
            via=config.route,
            **config.run.solve_args,
        )
    except (PlanRejected, pickplan.InputError) as exc:
        print(f"{case} {config.encoding}:{config.route}:{config.run.name}: {exc}", file=sys.stderr)
        return row | {"outcome": "error", "error": str(exc), "total s": time.perf_counter() - start}
    stats = sol.search.stats
    return row | {
        "engine": sol.search.engine,
        "outcome": sol.outcome.value,
        "makespan": sol.plan.makespan if sol.plan else None,
        "proven optimal": "yes" if sol.plan and sol.plan.optimal else ("no" if sol.plan else None),
        "ground actions": stats.get("ground_actions"),
        "translate s": stats.get("translate_s"),
        "translate CPU s": stats.get("translate_cpu_s"),
        "ground s": sol.timings.get("ground_s"),
        "search s": stats.get("search_s"),
        "total s": time.perf_counter() - start,
        "peak MB": peak_mb(stats),
        "expanded": stats.get("expanded"),
    }


def add_ratios(rows: list[dict], memory_limit: int) -> None:
    """time x / memory x of every row against the published row of its case."""
    for row in rows:
        base = next((r for r in rows if r["case"] == row["case"] and r["encoding"] == BASELINE), None)
        if base is None or "error" in (row["outcome"], base["outcome"]):
            continue
        limited = base["outcome"] in LIMITED
        base_time = base["total s"]
        # A killed run's peak is not reported: out of memory means at least the limit.
        base_peak = memory_limit if base["outcome"] == pickplan.Outcome.OUT_OF_MEMORY.value else base.get("peak MB")
        for key, base_value, value in (
            ("time x", base_time, row.get("total s")),
            ("memory x", base_peak, row.get("peak MB")),
        ):
            if base_value is None or not value:
                row[key] = None
            elif row is base and not limited:
                row[key] = "1.00"
            elif row is base:
                row[key] = None
            else:
                row[key] = (">" if limited else "") + f"{base_value / value:.2f}"


def fmt(value) -> str:
    if value is None:
        return "-"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def table(rows: list[dict]) -> str:
    cells = [list(COLUMNS)] + [[fmt(r.get(c)) for c in COLUMNS] for r in rows]
    widths = [max(len(line[n]) for line in cells) for n in range(len(COLUMNS))]
    return "\n".join(
        "  ".join(v.rjust(w) if n > 5 else v.ljust(w) for n, (v, w) in enumerate(zip(line, widths, strict=True)))
        for line in cells
    )


def markdown(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(fmt(r.get(c)) for c in COLUMNS) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3, 4], choices=[1, 2, 3, 4])
    parser.add_argument("--parts", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--instances", type=int, default=1, help="random instances per part count")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--published-instance",
        action="store_true",
        help="also the authors' instance (examples/published_10parts.yaml, first N parts)",
    )
    parser.add_argument(
        "--configs",
        type=Config.parse,
        nargs="+",
        default=[Config.parse(c) for c in ("published:files:optimal", "joint:auto:optimal", "joint:sas:allocation-fd")],
        help="ENCODING:ROUTE:RUN runs per case (RUN: a planner or an engine)",
    )
    parser.add_argument("--time-limit", type=float, default=300, help="seconds of planning per run")
    parser.add_argument(
        "--memory-limit", type=int, default=4000, help="MB per run (planner processes and pickplan's own searches)"
    )
    parser.add_argument("--json", type=Path, help="write the machine description and all rows here")
    parser.add_argument("--markdown", type=Path, help="write the table as Markdown here")
    args = parser.parse_args()
    if not any(c.encoding == BASELINE for c in args.configs):
        parser.error(f"--configs: include a {BASELINE}:files:RUN run, the baseline of the ratios")

    machine = machine_info(
        runs={c.run.name: c.run.description for c in args.configs},
        limits=f"{args.time_limit:g} s, {args.memory_limit} MB per run",
    )
    db = pickplan.load_database(DATABASE)
    cases = []
    for parts in args.parts:
        if args.published_instance:
            cases += [(f"published {m}/{parts}", published_instance(parts, m)) for m in args.modes]
        for instance in range(args.instances):
            scene = random_scene(db, parts, np.random.default_rng([args.seed, parts, instance]))
            cases += [(f"random {m}/{parts}/{instance}", scene.model_copy(update={"mode": m})) for m in args.modes]

    rows = []
    for case, scene in cases:
        for config in args.configs:
            rows.append(run(case, scene, db, config, args))
            print(" | ".join(fmt(rows[-1].get(c)) for c in COLUMNS[:-2]), file=sys.stderr, flush=True)
    add_ratios(rows, args.memory_limit)
    print("\n".join(f"{k}: {v}" for k, v in machine.items()))
    print(table(rows))
    write_results(args, markdown(rows), machine, rows)


if __name__ == "__main__":
    main()
