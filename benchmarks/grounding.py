"""What a researcher's planner pays for the rendered PDDL, encodings side by side in one run.

Three measurements, each for every encoding asked for (default: joint and factored):

1. translate: Fast Downward's own translator on the rendered files of the published instance's
   parts (examples/published_10parts.yaml) on the computed YuMi cell (min distance 50 mm, swaps
   forbidden, as examples/yumi_2parts.yaml): its CPU time, peak memory and ground operators;
2. up: the task's unified-planning Problem (pickplan.encodings.up_build; UP's own reader with
   --reader, minutes on the joint encoding here);
3. sizes: the published instance's sizes (modes 1-4 x the first 2, 4, 6, 8, 9, 10 parts, on the
   published database) solved through the rendered files by one Fast Downward / SymK
   configuration within a time limit each, against the published optima (docs/performance.md).

    python benchmarks/grounding.py                                   # all three, mode 4, 10 parts
    python benchmarks/grounding.py --only translate up --parts 6
    python benchmarks/grounding.py --only sizes --encodings factored --engine symk:bd --time-limit 30
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

import pickplan
from pickplan.encodings.pddl import ENCODINGS

REPO = Path(__file__).resolve().parents[1]
PUBLISHED = yaml.safe_load((REPO / "examples" / "published_10parts.yaml").read_text())
YUMI = {"database": {"kind": "computed", "cell": "yumi"}, "min_distance_mm": 50, "swaps": "forbid"}
SIZES = (2, 4, 6, 8, 9, 10)
# The published instance's proven optima (docs/performance.md, "The published instance"); mode 3
# beyond 6 parts: not published.
OPTIMA = {
    1: (28, 46, 55, 68, 78, 88),
    2: (25, 37, 46, 56, 67, 74),
    3: (25, 37, 46, None, None, None),
    4: (24, 35, 44, 56, 66, 73),
}


def scene(folder: Path, mode: int, parts: int, yumi: bool) -> Path:
    fields = PUBLISHED | {"mode": mode, "pieces": PUBLISHED["pieces"][:parts]} | (YUMI if yumi else {})
    path = folder / f"{'yumi' if yumi else 'published'}-mode{mode}-{parts}.yaml"
    path.write_text(yaml.safe_dump(fields))
    return path


def translate(prepared, folder: Path, limit_s: float) -> dict:
    """Fast Downward's translator on the rendered files, in a process of its own."""
    (folder / "domain.pddl").write_text(prepared.pddl.domain)
    (folder / "problem.pddl").write_text(prepared.pddl.problem)
    command = [sys.executable, "-m", "fast_downward.translate", "domain.pddl", "problem.pddl", "--sas-file", "out.sas"]
    try:
        proc = subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=limit_s)
    except subprocess.TimeoutExpired:
        return {"outcome": f"over {limit_s:g} s"}
    found = {
        key: re.search(pattern, proc.stdout)
        for key, pattern in (
            ("cpu_s", r"Done! \[([\d.]+)s CPU"),
            ("peak_mb", r"Translator peak memory: (\d+) KB"),
            ("operators", r"Translator operators: (\d+)"),
            ("axioms", r"Translator axioms: (\d+)"),
        )
    }
    if proc.returncode != 0 or not all(found.values()):
        return {"outcome": f"translator failed ({proc.returncode}): {proc.stderr[-300:]}"}
    return {
        "outcome": "ok",
        "cpu_s": float(found["cpu_s"].group(1)),
        "peak_mb": int(found["peak_mb"].group(1)) / 1024,
        "operators": int(found["operators"].group(1)),
        "axioms": int(found["axioms"].group(1)),
    }


def up_problem(prepared, reader: bool) -> dict:
    import unified_planning.shortcuts  # noqa: F401  (its import, 2-5 s, is not the Problem's)

    started = time.perf_counter()
    problem = prepared.pddl.up_problem
    built = time.perf_counter() - started
    row = {"build_s": built, "facts": len(problem.explicit_initial_values)}
    if reader:
        from unified_planning.io import PDDLReader

        started = time.perf_counter()
        PDDLReader().parse_problem_string(prepared.pddl.domain, prepared.pddl.problem)
        row["reader_s"] = time.perf_counter() - started
    return row


def sizes(folder: Path, encoding: str, engine: str, limit_s: float, modes: list[int], counts: list[int]) -> list[dict]:
    rows = []
    for mode in modes:
        for n, parts in enumerate(SIZES):
            if parts not in counts:
                continue
            prepared = pickplan.prepare(scene(folder, mode, parts, yumi=False), encoding=encoding)
            started = time.perf_counter()
            solution = pickplan.solve(prepared, engine=engine, via="files", time_limit=limit_s)
            stats = solution.search.stats or {}
            rows.append(
                {
                    "case": f"{mode}/{parts}",
                    "outcome": solution.outcome.value,
                    "makespan": None if solution.plan is None else solution.plan.makespan,
                    "published": OPTIMA[mode][n],
                    "total_s": time.perf_counter() - started,
                    "translate_s": stats.get("translate_s"),
                }
            )
            print(f"  {encoding} {rows[-1]}", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--encodings", nargs="+", default=["joint", "factored"], choices=ENCODINGS)
    parser.add_argument("--only", nargs="+", default=["translate", "up", "sizes"], choices=["translate", "up", "sizes"])
    parser.add_argument("--mode", type=int, default=4, help="navigation mode of translate and up (default 4)")
    parser.add_argument("--parts", type=int, default=10, help="parts of translate and up (default 10)")
    parser.add_argument("--translate-limit", type=float, default=600, help="seconds per translator run")
    parser.add_argument("--reader", action="store_true", help="also time UP's PDDL reader on the texts")
    parser.add_argument("--engine", default="symk:bd", help="configuration of sizes (default symk:bd)")
    parser.add_argument("--time-limit", type=float, default=30, help="seconds per size (default 30)")
    parser.add_argument("--modes", nargs="+", type=int, default=[1, 2, 3, 4], help="modes of sizes")
    parser.add_argument("--sizes", nargs="+", type=int, default=list(SIZES), help="part counts of sizes")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        yumi = scene(folder, args.mode, args.parts, yumi=True)
        for encoding in args.encodings:
            if "translate" in args.only or "up" in args.only:
                prepared = pickplan.prepare(yumi, encoding=encoding)
                where = f"mode {args.mode}, {args.parts} parts, computed YuMi"
            if "translate" in args.only:
                work = folder / f"translate-{encoding}"
                work.mkdir()
                print(f"translate {encoding} ({where}): {translate(prepared, work, args.translate_limit)}", flush=True)
            if "up" in args.only:
                print(f"up {encoding} ({where}): {up_problem(prepared, args.reader)}", flush=True)
        if "sizes" in args.only:
            for encoding in args.encodings:
                rows = sizes(folder, encoding, args.engine, args.time_limit, args.modes, args.sizes)
                proven = [r for r in rows if r["outcome"] == pickplan.Outcome.SOLVED_OPTIMALLY.value]
                agree = all(r["published"] in (None, r["makespan"]) for r in proven)
                slowest = max((r["total_s"] for r in proven), default=0)
                print(
                    f"sizes {encoding} ({args.engine}, files, {args.time_limit:g} s each): {len(proven)} of "
                    f"{len(rows)} proven, the slowest in {slowest:.1f} s, {'all' if agree else 'NOT all'} the "
                    f"published optima; load average {os.getloadavg()[0]:.2f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
