"""Reliability: random valid scenes through every planner choice, bad input files, tampered plans
and kill -9 during a solve, counted:

    python benchmarks/reliability.py            # 320 scenes (~1,280 solves), 141 bad inputs, 29 plans, 22 kills
    python benchmarks/reliability.py --quick    # 1-2 minutes
    python benchmarks/reliability.py --scenes 100 --bad-inputs 40 --plans 10 --kills 5 --seed 2

The inputs are those of tests/test_fuzz.py, from its generators (tests/fuzz_inputs.py), drawn
here from a seeded random generator (--seed) instead of hypothesis:

- scenes: random valid scenes on small synthetic cells (two arms, one in ten with three; 1-4
  parts, and one scene in four on a larger cell with up to 6 parts), each solved by optimal,
  fast and anytime through pickplan.solve and once more by `pickplan solve` in its own process
  (a planner drawn at random) on the scene file and its database file. Every plan reported or
  written goes through the validator (pickplan.check) and, where its state space is small
  enough, against the exhaustive reference (tests/reference/exhaustive.py): optimal's makespan
  is the optimum, no plan is shorter, a plan marked optimal is the optimum, the lower bound never
  exceeds it, and "unsolvable" or a rejection on its face agrees with the reference;
- bad inputs: mutated scene (YAML and JSON), cell and CSV database files, and files that are
  no regular files, each through `pickplan` in its own process: exit 2 with one line on stderr
  and nothing written (or, where the mutation kept the file valid, a valid outcome);
- tampered plans: pickplan's own plan changed (its steps, joint values, arms, header, or the file
  as the scene files are mutated), through `pickplan validate`: exit 2 with one line, or exit 0
  where the change kept it valid;
- kills: `pickplan solve` on the task of tests/test_processes.py, which keeps Fast Downward and
  SymK busy for minutes, sent SIGKILL at a random moment of its first seconds or of its
  planners' search; then, within 10 s, no process of the run may be left (found by an
  environment variable every child inherits) nor a pickplan-* folder in its TMPDIR, and a
  plan.json it wrote must validate.

A crash is an exception out of pickplan.solve other than InputError, or exit 1 / a traceback
from the command line. Every failure is printed with its input as it happens.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import fuzz_inputs as fi  # noqa: E402  (the tests' generators and judges)
import test_processes as processes  # noqa: E402  (the tests' run of the CLI killed, and its checks)
import yaml  # noqa: E402
from core import machine_info, write_results  # noqa: E402

import pickplan  # noqa: E402

FULL = {"scenes": 320, "bad_inputs": 141, "plans": 29, "kills": 22}
QUICK = {"scenes": 30, "bad_inputs": 30, "plans": 10, "kills": 3}
MEMORY_CAP_MB = 3000  # per command-line run: a reader that takes /dev/zero for a file fails, not the machine


class Tally:
    """Counts, and every failure with what caused it."""

    def __init__(self) -> None:
        self.counts: Counter = Counter()
        self.failures: list[str] = []

    def fail(self, kind: str, what: str) -> None:
        self.counts[kind] += 1
        self.failures.append(f"{kind}: {what}")
        print(f"FAILURE {kind}: {what}", flush=True)


def scenes(args, tally: Tally, work: Path) -> None:
    for n in range(args.scenes):
        draw = fi.RandomDraw(f"{args.seed}/scene/{n}")
        large = fi.chance(draw, 25)
        rs = fi.random_scene(draw, max_cells=60 if large else 12, max_parts=6 if large else 4, three_arms_percent=10)
        reference = fi.reference_optimum(rs) if not large else fi.UNKNOWN
        tally.counts["scenes"] += 1
        tally.counts["scenes with the reference's answer"] += reference != fi.UNKNOWN
        records = [fi.solve_and_judge(rs, p, reference, fi.TIME_LIMITS_S[p]) for p in fi.PLANNER_CHOICES]
        planner = draw.choice(fi.PLANNER_CHOICES)
        folder = Path(tempfile.mkdtemp(dir=work))
        records.append(fi.cli_solve_and_judge(rs, planner, reference, fi.TIME_LIMITS_S[planner], folder))
        shutil.rmtree(folder)
        for record in records:
            tally.counts["solves"] += 1
            tally.counts[f"outcome {record.outcome}"] += 1
            tally.counts["plans checked"] += record.plans_checked
            tally.counts["invalid plans"] += record.invalid_plans
            if record.failure:
                kind = "crashes" if record.crashed else "wrong answers"
                if record.invalid_plans:
                    kind = "solves with an invalid plan"
                tally.fail(kind, f"{record.planner} on {rs!r}: {record.failure}")
        print(
            f"scene {n}: {rs.cell.arms} arms, {rs.cell.shape}, {len(rs.fields['pieces'])} parts, mode "
            f"{rs.fields['mode']}, reference {reference}: "
            + ", ".join(f"{r.planner} {r.outcome} {r.makespan if r.makespan is not None else '-'}" for r in records),
            flush=True,
        )


def bad_inputs(args, tally: Tally, work: Path) -> None:
    rows = fi.published_rows()
    synthetic = work / "synthetic"
    special = [(role, kind) for role in fi.NON_REGULAR_ROLES for kind in fi.NON_REGULAR_KINDS]
    for n in range(args.bad_inputs):
        draw = fi.RandomDraw(f"{args.seed}/bad/{n}")
        folder = Path(tempfile.mkdtemp(dir=work))
        out = folder / "out"
        scene = None
        if n < len(special):  # files that are no regular files first: there are few of them
            role, kind = special[n]
            path, argv, out = fi.non_regular_case(role, kind, folder)
            what, must = f"{role} is {path} ({kind})", True
        else:
            target = draw.choice(("scene yaml", "scene json", "scene yaml", "scene json", "cell", "csv database"))
            if target.startswith("scene"):
                fmt = target.split()[1]
                fields = fi.synthetic_scene_fields(synthetic)
                text = json.dumps(fields, indent=1) if fmt == "json" else yaml.safe_dump(fields, sort_keys=False)
                mutated = fi.mutate_document(draw, text, fmt)
                scene = folder / f"scene.{fmt}"
                scene.write_bytes(mutated.data)
                argv = ["solve", str(scene), "-o", str(out), "--planner", "fast", "--time-limit", "10"]
            elif target == "cell":
                mutated = fi.mutate_document(draw, fi.small_cell_text(draw.choice(fi.SHIPPED_CELLS)), "yaml")
                (folder / "cell.yaml").write_bytes(mutated.data)
                argv = ["db", "build", str(folder / "cell.yaml"), "-o", str(out / "db.npz")]
            else:
                field = draw.choice(tuple(fi.CSV_FIELDS))
                mutated = fi.mutate_csv(draw, *rows, field, draw.choice(fi.CSV_MUTATIONS))
                shutil.copytree(fi.PUBLISHED_DB, folder / "db")
                fi.apply_csv(folder / "db", mutated)
                scene = fi.seed_csv_scene(folder / "scene.yaml", folder / "db")
                argv = ["solve", str(scene), "-o", str(out), "--planner", "fast", "--time-limit", "10"]
            what, must = f"{target}: {mutated.what}", mutated.must_reject
        env = os.environ | {"XDG_CACHE_HOME": str(work / "cache")}
        result = fi.run_cli(argv, in_process=False, timeout=20, env=env, memory_limit_mb=MEMORY_CAP_MB)
        failure = fi.judge_cli(result, out, must, scene)
        tally.counts["bad inputs"] += 1
        if failure is None:
            tally.counts["bad inputs: exit 2, one line" if result.code == 2 else "bad inputs kept valid"] += 1
        else:
            crash = result.code == 1 or result.traceback
            tally.fail("bad-input crashes" if crash else "bad inputs mishandled", f"{what}: {failure}")
        shutil.rmtree(folder, ignore_errors=True)
    print(f"bad inputs: {args.bad_inputs} run", flush=True)


def tampered_plans(args, tally: Tally, work: Path) -> None:
    folder = work / "solved"
    scene = folder / "scene.json"
    scene.write_text(json.dumps(fi.solved_scene_fields(folder / "db")))
    result = fi.run_cli(["solve", str(scene), "-o", str(folder / "out")])
    if result.code != 0:
        tally.fail("crashes", f"the plan to tamper with was not made: {result.stderr[-500:]}")
        return
    plan = json.loads((folder / "out" / "plan.json").read_text())
    for n in range(args.plans):
        draw = fi.RandomDraw(f"{args.seed}/plan/{n}")
        if fi.chance(draw, 50):
            mutated = fi.tamper_plan(draw, plan)
        else:
            mutated = fi.mutate_document(draw, json.dumps(plan, indent=1), "json", free=fi.PLAN_FREE)
        path = folder / f"tampered-{n}.json"
        path.write_bytes(mutated.data)
        result = fi.run_cli(["validate", str(path), "--scene", str(scene)], in_process=False, timeout=120)
        failure = fi.judge_cli(result, None, mutated.must_reject)
        tally.counts["tampered plans"] += 1
        if failure is None:
            tally.counts["tampered plans refused" if result.code == 2 else "tampered plans still valid"] += 1
        else:
            crash = result.code == 1 or result.traceback
            tally.fail("bad-input crashes" if crash else "tampered plans accepted", f"{mutated.what}: {failure}")
    print(f"tampered plans: {args.plans} run", flush=True)


def kills(args, tally: Tally, work: Path) -> None:
    for n in range(args.kills):
        draw = fi.RandomDraw(f"{args.seed}/kill/{n}")
        planner = draw.choice(("optimal", "anytime"))  # (fast may end before the kill)
        # a moment from the start (imports, loading, grounding), or once the planners search
        after_planners = fi.chance(draw, 50)
        delay = draw.integer(0, 30) / 10 if after_planners else draw.integer(1, 40) / 10
        moment = f"{delay} s after the {'first planner process' if after_planners else 'start'}"
        folder = work / f"kill-{n}"
        folder.mkdir()
        run = processes.Run(folder, planner, time_limit=600)
        try:
            left = kill_once(run, delay, after_planners)
        finally:
            run.end()  # (whatever is left, once counted)
        shutil.rmtree(folder, ignore_errors=True)
        tally.counts["kills"] += 1
        if left == ENDED:
            tally.counts["kills: the solve ended first"] += 1
        elif left:
            tally.fail("kills not survived", f"{planner}, SIGKILL {moment}: {left}")
        else:
            tally.counts["kills survived"] += 1
    print(f"kills: {args.kills} run", flush=True)


ENDED = "ended before the kill"


def kill_once(run, delay: float, after_planners: bool, grace_s: float = 10) -> str | None:
    """SIGKILL to `pickplan solve` (tests/test_processes.py's Run) `delay` seconds after its start or
    its first planner process; what it left behind once `grace_s` seconds have passed (None: nothing)."""
    if after_planners and not processes.until(run.planners, 60):
        return "no planner process started within 60 s"
    time.sleep(delay)
    if run.process.poll() is not None:
        return ENDED
    run.process.kill()
    run.process.wait()
    left = []
    processes.until(lambda: not run.processes(), grace_s)
    if alive := run.processes():
        left.append(f"processes {sorted(alive)}")
    if folders := run.leftover_folders():
        left.append(f"temporary folders {folders}")
    plan = run.out / "plan.json"
    if plan.exists():
        check = fi.run_cli(["validate", str(plan), "--scene", str(run.out.parent / "scene.json")])
        if check.code != 0:
            left.append(f"a plan.json that does not validate: {check.stderr.strip()[-300:]}")
    return "; ".join(left) or None


ROWS = (
    ("scenes tried", "scenes"),
    ("scenes the exhaustive reference decided", "scenes with the reference's answer"),
    ("solves (optimal, fast, anytime; one more by the command line)", "solves"),
    ("plans checked by the validator", "plans checked"),
    ("invalid plans", "invalid plans"),
    ("wrong answers (against the reference)", "wrong answers"),
    ("crashes (exception, exit 1, traceback)", "crashes"),
    ("bad inputs", "bad inputs"),
    ("bad inputs handled: exit 2, one line, nothing written", "bad inputs: exit 2, one line"),
    ("bad inputs the mutation kept valid (exit 0/3/4/6, checked)", "bad inputs kept valid"),
    ("bad inputs mishandled (other exit, more lines, files written)", "bad inputs mishandled"),
    ("bad-input crashes (exit 1, traceback)", "bad-input crashes"),
    ("tampered plans", "tampered plans"),
    ("tampered plans refused (exit 2, one line)", "tampered plans refused"),
    ("tampered plans still valid (a change the file allows)", "tampered plans still valid"),
    ("tampered plans accepted though invalid", "tampered plans accepted"),
    ("kill -9 during a solve", "kills"),
    ("kills survived: no process, no temporary folder left", "kills survived"),
    ("kills where the solve ended first", "kills: the solve ended first"),
)


def table(tally: Tally) -> list[str]:
    lines = ["| | count |", "|---|---|"]
    lines += [f"| {label} | {tally.counts[key]:,} |" for label, key in ROWS]
    outcomes = sorted((k.removeprefix("outcome "), v) for k, v in tally.counts.items() if k.startswith("outcome "))
    return [*lines, "", "solve outcomes: " + ", ".join(f"{k} {v}" for k, v in outcomes)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help=f"the quick size: {QUICK}")
    for name, default in FULL.items():
        parser.add_argument(f"--{name.replace('_', '-')}", type=int, help=f"how many (default {default})")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--markdown", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    for name, default in (QUICK if args.quick else FULL).items():
        if getattr(args, name) is None:
            setattr(args, name, default)
    machine = machine_info(sizes={name: getattr(args, name) for name in FULL})
    tally = Tally()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="reliability-") as folder:
        work = Path(folder)
        for part in (scenes, bad_inputs, tampered_plans, kills):
            part(args, tally, work)
    elapsed = time.perf_counter() - start
    lines = table(tally) + [f"wall time {elapsed:.0f} s; pickplan {pickplan.__version__}"]
    if tally.failures:
        lines += ["", f"{len(tally.failures)} failures:", *(f"- {f}" for f in tally.failures)]
    print("\n" + "\n".join(lines))
    text = "\n".join([f"- {k}: `{v}`" for k, v in machine.items()] + ["", *lines, ""])
    write_results(args, "# pickplan reliability\n\n" + text, machine, [dict(tally.counts)])
    sys.exit(1 if tally.failures else 0)


if __name__ == "__main__":
    main()
