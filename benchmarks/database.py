"""Benchmark the database builder and compare the computed YuMi database with the published one.

    python benchmarks/database.py --repeat 3 --scenes 20 --markdown out.md
    python benchmarks/database.py --repeat 1 --cells yumi_quad --scenes 0   # one cell's build only

1. Build time per stage (models, inverse kinematics, distances) of every shipped cell (or --cells),
   median of --repeat builds in this process, wall and CPU time (the process's import of pickplan's
   database builder, Pinocchio and coal, is reported separately), with the machine's load average
   before each cell, its arms, and its arm pairs recorded apart (no table computed) of all pairs.
2. Agreement of the computed YuMi database with the published one at 50 mm (pickplan.database.compare).
3. Cross-validation: random 2-part scenes of the published database (benchmarks/core.py), solved in
   mode 2 on both databases; each plan is checked against the other database with the step-model
   rules only (pickplan.check(..., joints=False)): the first rule it breaks, and where.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import_started = time.perf_counter()
import pickplan  # noqa: E402
from pickplan.database.build import build_database  # noqa: E402
from pickplan.database.compare import compare  # noqa: E402
from pickplan.scene.cell import SHIPPED_CELLS, load_cell  # noqa: E402
from pickplan.scene.scene import ComputedDatabase  # noqa: E402

IMPORT_S = time.perf_counter() - import_started
sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import DATABASE, random_scene  # noqa: E402


def build_times(cell: str, repeat: int) -> dict:
    loaded = load_cell(cell)
    runs, load = [], os.getloadavg()[0]
    for _ in range(repeat):
        started, cpu = time.perf_counter(), time.process_time()
        db, report = build_database(loaded)
        runs.append(report.seconds | {"total": time.perf_counter() - started, "cpu": time.process_time() - cpu})
    pairs = len(db.arms) * (len(db.arms) - 1) // 2
    times = {stage: statistics.median(r[stage] for r in runs) for stage in runs[0]}
    return times | {"load": load, "arms": len(db.arms), "apart": f"{len(db.apart)} of {pairs}"}


def cross_validate(n_scenes: int, seed: int) -> list[dict]:
    seed_db = pickplan.load_database(DATABASE)
    computed_spec = ComputedDatabase(kind="computed", cell="yumi")
    computed_db = pickplan.load_database(computed_spec)
    rng = np.random.default_rng(seed)
    rows = []
    for n in range(n_scenes):
        base = random_scene(seed_db, 2, rng).model_copy(update={"mode": 2})
        scenes = {"published": base, "computed": base.model_copy(update={"database": computed_spec})}
        dbs = {"published": seed_db, "computed": computed_db}
        row = {"case": f"s{n}"}
        plans = {}
        for name, scene in scenes.items():
            try:
                plans[name] = pickplan.solve(scene, database=dbs[name], time_limit=120).plan
                row[f"{name} makespan"] = plans[name].makespan if plans[name] else None
            except pickplan.InputError as exc:
                row[f"{name} makespan"] = f"rejected: {str(exc).split(':')[0]}"
        for made, other in (("computed", "published"), ("published", "computed")):
            if plans.get(made) is None:
                continue
            try:
                pickplan.check(plans[made], scenes[other], dbs[other], joints=False)
                row[f"{made} plan on {other}"] = "valid"
            except pickplan.ValidationError as exc:
                where = exc.detail.split(" unreachable")[0].removeprefix("waypoint ") if exc.rule == "reach" else ""
                row[f"{made} plan on {other}"] = f"step {exc.step} {exc.arm}: {exc.rule} {where}".strip()
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--cells", nargs="+", choices=SHIPPED_CELLS, default=list(SHIPPED_CELLS))
    args = parser.parse_args()

    out = [
        f"command: `python benchmarks/database.py --repeat {args.repeat} --scenes {args.scenes} --seed {args.seed} "
        f"--cells {' '.join(args.cells)}`",
        f"import pickplan and its database builder (Pinocchio, coal): {IMPORT_S:.2f} s",
        "",
        "| cell | arms | pairs apart | load | models s | inverse kinematics s | distances s | total s | total CPU s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cell in args.cells:
        t = build_times(cell, args.repeat)
        out.append(
            f"| {cell} | {t['arms']} | {t['apart']} | {t['load']:.1f} | {t['models']:.2f} | "
            f"{t['inverse kinematics']:.2f} | {t['distances']:.2f} | {t['total']:.2f} | {t['cpu']:.2f} |"
        )
    if args.scenes:
        out += _agreement_and_cross_validation(args.scenes, args.seed)
    text = "\n".join(out) + "\n"
    print(text)
    if args.markdown:
        args.markdown.write_text(text)


def _agreement_and_cross_validation(scenes: int, seed: int) -> list[str]:
    seed_db = pickplan.load_database(DATABASE)
    agreement = compare(seed_db, pickplan.load_database(ComputedDatabase(kind="computed", cell="yumi")), 50)
    out = [
        "",
        "agreement, published (A) vs computed (B), counts both / only A / only B / neither:",
        "",
        "| what | agree | counts |",
        "|---|---|---|",
    ]
    for arm, planes in agreement.reach.items():
        for n, counts in enumerate(planes):
            plane = "table plane" if n == 0 else f"layer {n}"
            out.append(f"| reach {arm}, {plane} | {agreement.rate(counts):.1%} | {' / '.join(map(str, counts))} |")
    c = agreement.collision
    out.append(f"| collision at 50 mm | {agreement.rate(c):.1%} | {' / '.join(map(str, c))} |")

    rows = cross_validate(scenes, seed)
    columns = [
        "case",
        "published makespan",
        "computed makespan",
        "computed plan on published",
        "published plan on computed",
    ]
    out += ["", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(str(r.get(c, "-")) for c in columns) + " |" for r in rows]
    for made, other in (("computed", "published"), ("published", "computed")):
        verdicts = Counter(r.get(f"{made} plan on {other}", "-").split(":")[-1].split()[0] for r in rows)
        out.append(
            f"\n{made} plans on the {other} database: " + ", ".join(f"{k} {v}" for k, v in verdicts.most_common())
        )
    return out


if __name__ == "__main__":
    main()
