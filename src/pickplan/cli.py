"""pickplan solve | replan | pddl | import | benchmark | batch | validate | export | show | db | domains | schema.

Exit codes: 0 done; 1 internal error; 2 bad input (scene, database or plan file,
a plan that fails validation, a task unsolvable on its face); 3 proven
unsolvable; 4 time limit reached without a plan; 5 out of memory; 6 the
(incomplete) planner found no plan; 128 + N stopped by signal N (SIGINT, SIGTERM, SIGHUP).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from pickplan.encodings import ENCODING_CHOICES
from pickplan.errors import InputError, PickplanError
from pickplan.plan import TIMINGS
from pickplan.planners import PLANNERS, RENAMED_PLANNERS, ROUTES
from pickplan.planners.outcome import Outcome
from pickplan.programs import FORMATS as EXPORT_FORMATS
from pickplan.show import FORMATS as SHOW_FORMATS
from pickplan.show import MAX_STRIP

_IMPORTED = time.perf_counter()

EXIT_BY_OUTCOME = {
    Outcome.SOLVED_OPTIMALLY: 0,
    Outcome.SOLVED: 0,
    Outcome.UNSOLVABLE: 3,
    Outcome.TIMEOUT: 4,
    Outcome.OUT_OF_MEMORY: 5,
    Outcome.NO_PLAN: 6,
    Outcome.ERROR: 1,
}
OUTCOME_TEXT = {
    Outcome.UNSOLVABLE: "proven unsolvable: no plan exists for this scene",
    Outcome.TIMEOUT: "time limit reached before a plan was found",
    Outcome.OUT_OF_MEMORY: "out of memory before a plan was found",
    Outcome.NO_PLAN: "the planner stopped without a plan (not a proof that none exists)",
    Outcome.ERROR: "the planner failed",
}


def _planner(text: str) -> str:
    """--planner: what the user wants; an earlier planner name or an engine's says what to call now."""
    if text in PLANNERS:
        return text
    if text in RENAMED_PLANNERS:
        raise argparse.ArgumentTypeError(f"'{text}' is now --engine {RENAMED_PLANNERS[text]}")
    from pickplan.planners.fast_downward.configs import CONFIGS  # (only to name the engine meant)

    engine = next((c for c in CONFIGS if text in (c, c.split(":")[1], c.replace(":", "-"))), None)
    hint = f"; the configuration is --engine {engine}" if engine else "; a strategy or configuration: --engine NAME"
    raise argparse.ArgumentTypeError(f"'{text}' is none of {', '.join(PLANNERS)}{hint}")


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line (the usage is in --help), exit code 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive(kind):
    def parse(text: str):
        value = kind(text)
        if not 0 < value < float("inf"):
            raise argparse.ArgumentTypeError(f"must be greater than 0 and finite, got {text}")
        return value

    return parse


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pickplan", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    solve = sub.add_parser("solve", help="plan, validate and write plan.json, domain.pddl, problem.pddl")
    solve.add_argument("scene")
    _planning_options(solve, "optimal", "output folder")
    solve.add_argument(
        "--encoding",
        choices=ENCODING_CHOICES,
        default="auto",
        help="PDDL encoding (domains/README.md); auto: joint where it applies, else substep; "
        "published: the published design, the benchmark baseline (slow to ground)",
    )

    replan = sub.add_parser(
        "replan", help="plan again from a step of a plan, after parts were taken, moved or added (docs/live-cell.md)"
    )
    replan.add_argument("plan", help="the plan.json running now")
    replan.add_argument("--scene", required=True, help="the scene that plan was made for")
    replan.add_argument(
        "--at", required=True, type=int, metavar="STEP", help="the step after which the cell changed (0: the start)"
    )
    replan.add_argument(
        "--event",
        action="append",
        default=[],
        metavar="EVENT",
        help="what changed, any number of times: removed:P, moved:P:X,Y, added:P:X,Y:X,Y (from, to), "
        "target:P:X,Y, stopped:ARM or stopped:ARM:X,Y[,Z] (where it parks)",
    )
    _planning_options(replan, "fast", "output folder: plan.json, and scene.yaml, the scene it starts from")
    replan.add_argument(
        "--pddl", action="store_true", help="also write that moment's domain.pddl and problem.pddl (as solve does)"
    )

    pddl = sub.add_parser("pddl", help="write domain.pddl and problem.pddl only")
    pddl.add_argument("scene")
    pddl.add_argument("-o", "--out", required=True)
    pddl.add_argument("--encoding", choices=ENCODING_CHOICES, default="auto")
    pddl.add_argument("--json", action="store_true")

    imp = sub.add_parser(
        "import", help="another planner's plan of the rendered PDDL (Fast Downward / VAL format) as a checked plan.json"
    )
    imp.add_argument("plan", help="one ground action a line, '(name arg ...)', ';' comments (docs/researchers.md)")
    imp.add_argument("--scene", required=True, help="the scene whose rendered PDDL the plan solves")
    imp.add_argument("--encoding", choices=ENCODING_CHOICES, default="auto", help="the encoding it was rendered in")
    imp.add_argument("-o", "--out", required=True, help="output folder for plan.json")
    imp.add_argument("--json", action="store_true")

    bench = sub.add_parser("benchmark", help="benchmark sets for planners and Downward Lab (docs/researchers.md)")
    gen = bench.add_subparsers(dest="benchmark_command", required=True).add_parser(
        "generate", help="write a set: per instance its problem, domain and scene; manifest.json (sizes, sha256)"
    )
    gen.add_argument(
        "--cell", help="random instances of: published (the database), a shipped cell, a cell or database file"
    )
    gen.add_argument(
        "--published", action="store_true", help="the published instance's first N parts (default: its 24 sizes)"
    )
    gen.add_argument("--modes", type=int, nargs="+", choices=(1, 2, 3, 4), default=[1, 2, 3, 4], metavar="M")
    gen.add_argument("--parts", type=_positive(int), nargs="+", default=[2, 4, 6, 8, 9, 10], metavar="N")
    gen.add_argument("--seeds", type=_positive(int), metavar="N", help="random instances per size (default 1)")
    gen.add_argument("--seed", type=int, metavar="S", help="the draws' first key (default 1, as benchmarks/core.py)")
    gen.add_argument("--encoding", choices=ENCODING_CHOICES, default="auto")
    gen.add_argument("--optimum", action="store_true", help="also prove each instance's optimum (--planner optimal)")
    gen.add_argument("--time-limit", type=_positive(float), metavar="S", help="with --optimum: per instance (60)")
    gen.add_argument("-o", "--out", required=True, metavar="DIR")
    gen.add_argument("--json", action="store_true")

    batch = sub.add_parser(
        "batch", help="solve many scenes (or build databases), each case a process; resumable; one results table"
    )
    batch.add_argument("inputs", nargs="+", metavar="SCENES_OR_DIR", help="scene files, folders, benchmark sets")
    batch.add_argument("--build", action="store_true", help="the inputs are cells: build their databases")
    _planning_options(batch, "optimal", "results folder: results.csv, results.json, summary.png, cases/")
    batch.add_argument("--encoding", choices=ENCODING_CHOICES, default="auto")
    batch.add_argument("--jobs", type=_positive(int), metavar="N", help="cases at once here (default: one per CPU)")
    batch.add_argument(
        "--scheduler", metavar="ADDRESS", help="run the cases on a Dask cluster: tcp://HOST:8786 (pickplan[cluster])"
    )

    val = sub.add_parser("validate", help="check a plan.json against a scene, independently of the planner")
    val.add_argument("plan")
    val.add_argument("--scene", required=True)
    val.add_argument(
        "--ignore-joints",
        action="store_true",
        help="check moves, reach, collisions and parts only, not the joint values (for a plan made "
        "on another database of the same cell, e.g. computed vs published)",
    )
    val.add_argument(
        "--swept",
        action="store_true",
        help="also check the clearance between the arms all along every step, on the cell's robot models "
        "(docs/clearance.md)",
    )
    val.add_argument(
        "--substeps",
        type=_positive(int),
        metavar="N",
        help="with --swept: N samples per step (default: per step, enough that no point of an arm moves "
        "more than 2 mm between two)",
    )
    val.add_argument("--json", action="store_true")

    db = sub.add_parser("db", help="databases from robot models: build, export, compare, show")
    dbsub = db.add_subparsers(dest="db_command", required=True)
    build = dbsub.add_parser("build", help="compute a cell's database (IK with Pinocchio, distances with coal)")
    build.add_argument("cell", help="a shipped cell (yumi, ur5e_pair) or a cell file")
    build.add_argument("-o", "--out", required=True, metavar="DB", help="database file to write (.npz)")
    build.add_argument("--force", action="store_true", help="rebuild even when DB is up to date")
    build.add_argument("--json", action="store_true")
    export = dbsub.add_parser("export", help="write a database in another layout")
    export.add_argument("db", help="a .npz database, a published-layout folder or a cell")
    export.add_argument(
        "--format",
        choices=("seed-csv",),
        required=True,
        help="seed-csv: db_joint_cfg.csv + db_collision.csv, the published RobotStudio layout",
    )
    export.add_argument("-o", "--out", required=True, metavar="DIR")
    compare = dbsub.add_parser("compare", help="reachability and collision agreement of two databases")
    compare.add_argument("a", help="a .npz database, a published-layout folder or a cell")
    compare.add_argument("b")
    compare.add_argument(
        "--min-distance",
        type=float,
        default=50.0,
        metavar="MM",
        help="collision threshold (default 50, the published one)",
    )
    compare.add_argument("--json", action="store_true")
    dbshow = dbsub.add_parser(
        "show", help="pictures of a database: reach per arm and layer, joint jumps, collisions (docs/database.md)"
    )
    dbshow.add_argument("db", help="a .npz database, a published-layout folder, a cell or published")
    dbshow.add_argument("-o", "--out", required=True, metavar="DIR", help="folder for the PNG files and README.txt")
    dbshow.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="ARM:X,Y,Z",
        help="draw which waypoints of the other arms collide with ARM at this waypoint (any number of times)",
    )
    dbshow.add_argument(
        "--min-distance-mm", type=_positive(float), default=50.0, metavar="MM", help="collision threshold (default 50)"
    )

    exp = sub.add_parser("export", help="robot programs or trajectories from a plan.json (docs/export.md)")
    exp.add_argument("plan")
    exp.add_argument(
        "--format",
        required=True,
        choices=EXPORT_FORMATS,
        help="rapid: ABB RAPID for the YuMi (T_ROB_R.mod, T_ROB_L.mod); urscript: one script per UR arm; "
        "robotstudio: the published plan text; csv, json: timed joint trajectories; joint-trajectory: "
        "trajectory_msgs/JointTrajectory per arm (YAML and JSON)",
    )
    exp.add_argument("-o", "--out", required=True, help="output folder")
    exp.add_argument(
        "--scene",
        help="validate the plan fully against this scene first (without it: the checks "
        "plan.json alone allows, and the joint limits)",
    )
    exp.add_argument(
        "--timing",
        choices=TIMINGS,
        default="scene",
        help="scene (default): every step lasts the plan's step duration; limits: each step as short as "
        "the joint velocity and acceleration limits allow (rest to rest)",
    )
    exp.add_argument(
        "--gripper-s",
        type=_positive(float),
        metavar="S",
        help="the gripper's time (with --timing limits): in a rapid/urscript step it comes before the move; "
        "in a trajectory a gripper step lasts at least this (default: the plan's step duration)",
    )
    exp.add_argument(
        "--settings",
        metavar="FILE",
        help="program settings (YAML/JSON, schema pickplan.program/1): tool and part loads, gripper "
        "checks, start tolerance, the UR arms' gate and handshakes, acceleration limits (docs/export.md)",
    )
    exp.add_argument("--json", action="store_true", help="print a machine-readable summary")

    show = sub.add_parser(
        "show",
        help="pictures of a plan: the interactive 3D page, the schedule chart, the cell at chosen steps, the "
        "animation (docs/show.md)",
    )
    show.add_argument("plan", help="a plan.json")
    show.add_argument("--scene", required=True, help="the scene the plan was made for (the plan is checked against it)")
    show.add_argument(
        "--format",
        choices=SHOW_FORMATS,
        help="html: the interactive 3D page of the whole plan, one file that opens offline (.html); gantt: the "
        "schedule chart (.png or .svg); png: the top and side views of --step N, or of --steps A:B side by side; "
        "gif, mp4: the animation of the whole plan, one frame per step; default: by the suffix of -o (.html: "
        "html; .svg: gantt; .png: gantt, or png with --step/--steps; .gif; .mp4)",
    )
    show.add_argument("-o", "--out", required=True, metavar="FILE", help="the picture to write")
    steps = show.add_mutually_exclusive_group()
    steps.add_argument("--step", type=int, metavar="N", help="the cell after step N (0: the start)")
    steps.add_argument(
        "--steps",
        type=_step_range,
        metavar="A:B",
        help=f"the cell after each step from A to B, side by side (at most {MAX_STRIP})",
    )

    domains = sub.add_parser("domains", help="regenerate the reference domain files (domains/ in the repository)")
    domains.add_argument("-o", "--out", default="domains")

    schema = sub.add_parser("schema", help="print the JSON Schema of the scene (default), plan or cell file")
    schema.add_argument("which", nargs="?", choices=("scene", "plan", "cell"), default="scene")
    return p


def _step_range(text: str) -> range:
    """--steps A:B, both included."""
    first, colon, last = text.partition(":")
    try:
        a, b = int(first), int(last)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not A:B (two step numbers)") from None
    if not colon or a > b:
        raise argparse.ArgumentTypeError(f"'{text}' is not A:B with A at most B")
    return range(a, b + 1)


def _planning_options(command, planner: str, out: str) -> None:
    """The options of the commands that plan (solve, replan); `planner` is the default."""
    command.add_argument("-o", "--out", required=True, help=out)
    command.add_argument(
        "--planner",
        type=_planner,
        metavar="{" + ",".join(PLANNERS) + "}",
        default=planner,
        help="what you want: optimal (the least makespan, proven), fast (a good plan quickly, no "
        "guarantee), anytime (every better plan as it is found, until the proof or the time limit); "
        f"the strategy follows from the task (docs/planners.md); default {planner}",
    )
    command.add_argument(
        "--engine",
        metavar="NAME",
        help="run this strategy instead of the one --planner picks: allocation, allocation-fd, "
        "anytime-allocation, prioritized, batches, fast-two-arms, anytime-two-arms; or Fast Downward / SymK "
        "configurations side by side, e.g. fd:lama-first or symk:bd,symk:bd-pre (docs/planners.md lists them)",
    )
    command.add_argument(
        "--batch-size", type=_positive(int), metavar="N", help="parts per batch for --engine batches (default 8)"
    )
    command.add_argument(
        "--time-limit",
        type=_positive(float),
        metavar="S",
        help="seconds of planning in all: pickplan's own searches and the planner processes",
    )
    command.add_argument(
        "--memory-limit", type=_positive(int), metavar="MB", help="memory limit for the planner (translate + search)"
    )
    command.add_argument(
        "--via",
        choices=("auto", *ROUTES),
        default="auto",
        help="how Fast Downward and SymK read the task (never which strategy runs): sas: pickplan's own "
        "grounding (joint encoding only); files: the rendered PDDL through the translator; up: the UP Problem "
        "through UP's engine; auto (default): sas where it applies, else files",
    )
    command.add_argument("--json", action="store_true", help="print a machine-readable summary")


def main(argv: list[str] | None = None) -> int:
    """The command line (argv None: sys.argv, the program itself; a list: a call from Python).
    --time-limit counts from the program's start, or from the call."""
    started = _process_start() if argv is None else time.perf_counter()
    args = _parser().parse_args(argv)
    args.started = started
    plan_file = Path(args.out) / "plan.json" if args.command in ("solve", "replan") else None
    before = _stamp(plan_file)
    previous = _stop_on_signals()
    try:
        return COMMANDS[args.command](args)
    except PickplanError as exc:
        return _error(args, str(exc), exc.exit_code)
    except BrokenPipeError:  # the reader went away (pickplan schema | head): nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except (Stopped, KeyboardInterrupt) as exc:
        number = exc.number if isinstance(exc, Stopped) else signal.SIGINT
        kept = "nothing written"
        if plan_file is not None and _stamp(plan_file) != before:  # anytime's best plan so far
            makespan = json.loads(plan_file.read_text())["makespan"]
            kept = f"{plan_file} keeps the best plan so far, makespan {makespan} steps"
        return _error(args, f"stopped by {signal.Signals(number).name}; {kept}", 128 + number, "pickplan")
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _error(args, message: str, code: int, prefix: str = "pickplan: error") -> int:
    if getattr(args, "json", False):
        print(json.dumps({"ok": False, "error": message, "exit_code": code}))
    else:
        print(f"{prefix}: {message}", file=sys.stderr)
    return code


class Stopped(BaseException):
    """A signal that ends the command, raised where it runs: the way out is an exception's, on
    which planners are killed and temporary folders removed (as on Ctrl-C's KeyboardInterrupt)."""

    def __init__(self, number: int):
        super().__init__(number)
        self.number = number


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _stop_on_signals() -> dict:
    """Each of STOP_SIGNALS raises Stopped, where it is not ignored (nohup): here and not in
    the API, whose signals are the embedding program's. Returns the handlers it replaced."""
    if threading.current_thread() is not threading.main_thread():  # (only there can handlers be set)
        return {}
    previous = {}
    for number in STOP_SIGNALS:
        if signal.getsignal(number) != signal.SIG_IGN:
            previous[number] = signal.signal(number, _stop)
    return previous


def _stop(number, frame) -> None:
    for other in STOP_SIGNALS:  # the first one only: another would break off the cleanup it began
        signal.signal(other, signal.SIG_IGN)
    raise Stopped(number)


def _stamp(path: Path | None) -> tuple[int, int] | None:
    """Which file is at `path` (pickplan replaces a file whole, by a rename); None if none."""
    try:
        stat = path.stat()
    except (AttributeError, OSError):  # (no path, no file)
        return None
    return stat.st_ino, stat.st_mtime_ns


def _solve(args) -> int:
    from pickplan.api import prepare, solve

    _check_out(args.out)
    prepared = prepare(args.scene, encoding=args.encoding)
    return _planned(args, prepared, lambda **watch: solve(prepared, **watch, **_request(args)))


def _replan(args) -> int:
    from pickplan.api import prepare, replan_scene, replanned, solve
    from pickplan.scene.scene import scene_yaml

    _check_out(args.out)
    now, db, how = replan_scene(args.plan, args.scene, args.at, args.event)
    prepared = prepare(now, db)
    return _planned(
        args,
        prepared,
        lambda **watch: solve(prepared, **watch, **_request(args)),
        {"scene.yaml": scene_yaml(now)},
        lambda plan: replanned(plan, how),
        pddl=args.pddl,  # (the cell waits for the plan; the moment's PDDL follows from scene.yaml by `pickplan pddl`)
    )


def _check_out(out: str) -> None:
    if os.path.lexists(out) and not os.path.isdir(out):  # (before planning, not after it)
        raise InputError(f"{out}: not a folder; cannot write the plan there")


def _request(args) -> dict:
    """solve()'s options from the command's."""
    return dict(
        planner=args.planner,
        time_limit=_planning_time(args.time_limit, args.started),
        memory_limit_mb=args.memory_limit,
        engine=args.engine,
        via=args.via,
        batch_size=args.batch_size,
    )


def _planned(
    args, prepared, plan_it, more_files: dict[str, str] | None = None, mark=lambda plan: plan, pddl: bool = True
) -> int:
    """Plan (plan_it(on_plan=..., on_bound=...) gives the Solution), write OUT/plan.json (each plan as mark(plan)
    makes it) with the PDDL (if `pddl`) and `more_files`, and say what came of it."""
    from pickplan.files import write_files
    from pickplan.status import status_line

    beside = {"domain.pddl": prepared.pddl.domain, "problem.pddl": prepared.pddl.problem} if pddl else {}
    beside |= more_files or {}
    if not args.json:  # before planning: anytime prints its plans as they come
        for w in prepared.task.warnings:
            print(f"warning: {w}", file=sys.stderr)

    status = status_line(args.planner, args.json, prepared.lower_bound, args.started)  # (off: every call is a no-op)

    def write_better(plan) -> None:
        """planner anytime: each better plan replaces OUT/plan.json as soon as it validated."""
        plan = mark(plan)
        write_files(args.out, {"plan.json": plan.to_json(), **beside})
        status.plan(plan)
        if not args.json:
            with status.aside():
                print(
                    f"plan: makespan {plan.makespan} steps after {plan.planner.time_s:.1f} s, "
                    f"{_distance(plan)} [{plan.planner.engine.split(' ')[0]}]",
                    flush=True,
                )

    with status:  # (the status line of optimal learns its plans too)
        solution = plan_it(
            on_plan=write_better if args.planner == "anytime" else status.plan if status.on else None,
            on_bound=status.proven if status.on else None,
        )
    solution.plan = solution.plan and mark(solution.plan)
    plan = solution.plan
    summary = {
        "ok": plan is not None,
        "outcome": solution.outcome.value,
        "planner": args.planner,
        "requested_engine": args.engine,
        "encoding": solution.pddl.encoding,
        "engine": solution.search.engine,
        "config": solution.search.config,
        "timings_s": {k: round(v, 3) for k, v in solution.timings.items()},
        "stats": solution.search.stats,
        "warnings": list(solution.task.warnings),
    }
    if plan is None:
        summary["exit_code"] = EXIT_BY_OUTCOME[solution.outcome]
        if args.json:
            print(json.dumps(summary))
        else:
            # optimal makes no plan its proof does not need
            hint = (
                "; --planner anytime keeps the best plan found within the limit"
                if solution.outcome == Outcome.TIMEOUT and args.planner == "optimal" and not args.engine
                else ""
            )
            print(f"pickplan: {OUTCOME_TEXT[solution.outcome]} ({solution.search.time_s:.1f} s){hint}", file=sys.stderr)
        return EXIT_BY_OUTCOME[solution.outcome]
    from pickplan.api import planner_plan_text

    theirs = planner_plan_text(solution) if pddl else None  # (next to the PDDL it is a plan of)
    written = write_files(
        args.out, {"plan.json": plan.to_json(), **beside} | ({"plan.pddl.txt": theirs} if theirs else {})
    )
    summary.update(
        makespan=plan.makespan,
        duration_s=plan.duration_s,
        optimal=plan.optimal,
        lower_bound=plan.lower_bound,
        relays=[r.model_dump(by_alias=True) for r in plan.relays],
        files=[str(p) for p in written],
        exit_code=0,
    )
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"makespan {plan.makespan} steps = {plan.duration_s:g} s of motion, {_distance(plan)}; "
            f"{_ran(args, plan)} ({solution.pddl.encoding} encoding) "
            f"{sum(solution.timings.values()):.1f} s; {_relays(plan)}"
            f"wrote {', '.join(p.name for p in written)} to {args.out}"
        )
    return 0


def _relays(plan) -> str:
    """The hand-overs, for the summary line ('' where none)."""
    said = [
        f"{r.part} {r.giver} -> {r.taker} at [{r.cell_mm[0]:g}, {r.cell_mm[1]:g}] (steps {r.left_at}-{r.taken_at})"
        for r in plan.relays
    ]
    return f"relays: {', '.join(said)}; " if said else ""


# --time-limit is the wall time of the whole command: what its end takes (checking and writing
# the plan, the interpreter's exit) is kept back from planning.
END_S = 0.1


def _planning_time(time_limit: float | None, started: float) -> float | None:
    """What --time-limit leaves for planning now: the limit less the time since `started`
    (time.perf_counter()) and END_S."""
    if time_limit is None:
        return None
    return max(time_limit - (time.perf_counter() - started) - END_S, 1e-3)


def _process_start() -> float:
    """When this process started, in time.perf_counter()'s terms (Linux: its start time in
    /proc, so the interpreter's own start and the imports count; elsewhere this module's import)."""
    try:
        start_ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        since = time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return _IMPORTED
    return time.perf_counter() - since


def _ran(args, plan) -> str:
    """What ran: the planner asked for and the engine whose plan it is (once where they agree)."""
    asked = args.engine or args.planner
    return plan.planner.engine if plan.planner.engine.startswith(asked) else f"{asked}: {plan.planner.engine}"


def _distance(plan) -> str:
    if plan.optimal:
        return "optimal (proven: it meets the lower bound)" if plan.makespan == plan.lower_bound else "optimal (proven)"
    return (
        f"not proven optimal, lower bound {plan.lower_bound} (at most {plan.makespan - plan.lower_bound} "
        f"steps from the best)"
    )


def _pddl(args) -> int:
    from pickplan.api import prepare
    from pickplan.files import write_files

    prepared = prepare(args.scene, encoding=args.encoding)
    written = write_files(args.out, {"domain.pddl": prepared.pddl.domain, "problem.pddl": prepared.pddl.problem})
    if args.json:
        print(json.dumps({"ok": True, "files": [str(p) for p in written], "warnings": list(prepared.task.warnings)}))
    else:
        print(f"wrote {', '.join(p.name for p in written)} to {args.out}")
    return 0


def _import(args) -> int:
    from pickplan.api import import_plan
    from pickplan.files import write_files

    _check_out(args.out)
    plan = import_plan(args.plan, args.scene, encoding=args.encoding)
    written = write_files(args.out, {"plan.json": plan.to_json()})
    if args.json:
        print(
            json.dumps(
                {"ok": True, "makespan": plan.makespan, "optimal": plan.optimal, "files": [str(p) for p in written]}
            )
        )
    else:
        print(f"{args.plan}: valid ({plan.makespan} steps, {_distance(plan)}); wrote {written[0].name} to {args.out}")
    return 0


def _benchmark(args) -> int:
    from pickplan.sets.generate import set_parameters, write_set

    options = ("cell", "published", "modes", "parts", "seeds", "seed", "encoding", "optimum", "time_limit")
    params = set_parameters(**{name: getattr(args, name) for name in options})

    def said(record: dict) -> None:
        optimum = record.get("optimum", "not sought")
        print(f"{record['name']}: lower bound {record['lower_bound']}, optimum {optimum}", file=sys.stderr)

    done = write_set(args.out, params, None if args.json else said)
    if args.json:
        print(json.dumps({"ok": True, "up_to_date": done.up_to_date, "files": [str(p) for p in done.files]}))
    elif done.up_to_date:
        print(f"{args.out}: holds this set already (same parameters, files unchanged); nothing written")
    else:
        n = len(done.manifest["instances"])
        print(f"wrote {n} instance{'s' * (n != 1)}, {len(done.files)} files to {args.out}")
    return 0


def _batch(args) -> int:
    from pickplan.batch import build_cases, find_cases, recorded, run_batch

    if args.build:
        if args.engine or args.memory_limit or args.batch_size or args.via != "auto" or args.encoding != "auto":
            raise InputError("--build: a database build takes --time-limit only (no --engine, --via, --encoding, ...)")
        cases = build_cases(args.inputs, time_limit_s=args.time_limit)
    else:
        options = dict(engine=args.engine, via=args.via, encoding=args.encoding, batch_size=args.batch_size)
        limits = dict(time_limit_s=args.time_limit, memory_limit_mb=args.memory_limit)
        cases = find_cases(args.inputs, planner=args.planner, **options, **limits)
    said = None if args.json else lambda case: print(case.said(), file=sys.stderr, flush=True)
    try:
        report = run_batch(cases, args.out, jobs=args.jobs, scheduler=args.scheduler, on_result=said)
    except (Stopped, KeyboardInterrupt) as exc:
        number = exc.number if isinstance(exc, Stopped) else signal.SIGINT
        kept = f"{args.out} keeps the {len(recorded(args.out))} cases done"
        return _error(args, f"stopped by {signal.Signals(number).name}; {kept}", 128 + number, "pickplan")
    if args.json:
        files = [str(p) for p in report.files]
        print(json.dumps({"ok": True, "cases": report.cases, "statuses": report.statuses, "files": files}))
    else:
        print(f"{report.summary()}; wrote {', '.join(p.name for p in report.files)} to {args.out}")
    return 0


def _validate(args) -> int:
    from pickplan.database.load import load_database
    from pickplan.errors import ValidationError
    from pickplan.plan.validate import check, load_plan
    from pickplan.scene.scene import load_scene

    if args.substeps is not None and not args.swept:
        raise InputError("--substeps: only with --swept (the samples per step of the swept clearance)")
    plan = load_plan(args.plan)
    scene = load_scene(args.scene)
    db, swept = load_database(scene.database), None
    try:
        check(plan, scene, db, joints=not args.ignore_joints)
        if args.swept:
            from pickplan.plan.sweep import least_clearance

            swept = least_clearance(plan, scene, db, substeps=args.substeps)
            swept.require()
    except ValidationError as exc:
        if args.json:
            print(
                json.dumps(
                    {
                        "ok": False,
                        "step": exc.step,
                        "arm": exc.arm,
                        "rule": exc.rule,
                        "detail": exc.detail,
                        "exit_code": exc.exit_code,
                    }
                    | ({} if swept is None else {"swept": swept.to_json()})
                )
            )
            return exc.exit_code
        print(f"pickplan: error: {args.plan}: invalid plan: {exc}", file=sys.stderr)
        return exc.exit_code
    if args.json:
        print(
            json.dumps({"ok": True, "makespan": plan.makespan} | ({} if swept is None else {"swept": swept.to_json()}))
        )
    else:
        print(f"{args.plan}: valid ({plan.makespan} steps)" + ("" if swept is None else f"; {swept.summary()}"))
    return 0


def _export(args) -> int:
    from pickplan.programs.export import export

    result = export(
        args.plan,
        args.format,
        args.out,
        timing=args.timing,
        gripper_s=args.gripper_s,
        scene=args.scene,
        settings=args.settings,
    )
    motion = result.motion
    if args.json:
        print(
            json.dumps(
                {
                    "ok": True,
                    "format": args.format,
                    "timing": args.timing,
                    "cycle_time_s": round(motion.cycle_time_s, 6),
                    "nominal_s": motion.nominal_s,
                    "makespan": motion.plan.makespan,
                    "files": [str(p) for p in result.files],
                    "exit_code": 0,
                }
            )
        )
    else:
        print(
            f"cycle time {motion.cycle_time_s:g} s (timing {args.timing}); makespan {motion.plan.makespan} x "
            f"{motion.plan.step_duration_s:g} s = {motion.nominal_s:g} s; "
            f"wrote {', '.join(str(p.relative_to(args.out)) for p in result.files)} to {args.out}"
        )
    return 0


def _show(args) -> int:
    from pickplan.show import show

    written = show(args.plan, args.scene, args.out, args.format, steps=args.step if args.steps is None else args.steps)
    print(f"wrote {written}")
    return 0


def _domains(args) -> int:
    from pathlib import PurePosixPath

    from pickplan.encodings.pddl import reference_domains
    from pickplan.files import write_files

    files = reference_domains()
    for relative, text in files.items():
        path = PurePosixPath(relative)
        write_files(f"{args.out}/{path.parent}", {path.name: text})
    print(f"wrote {', '.join(files)} to {args.out}")
    return 0


def _schema(args) -> int:
    from pickplan.plan.model import Plan
    from pickplan.scene.cell import cell_json_schema
    from pickplan.scene.scene import scene_json_schema

    schemas = {
        "scene": scene_json_schema,
        "cell": cell_json_schema,
        "plan": lambda: Plan.model_json_schema(by_alias=True),
    }
    print(json.dumps(schemas[args.which](), indent=2))
    return 0


def _db(args) -> int:
    from pathlib import Path

    from pickplan.database.compare import compare
    from pickplan.database.computed import database_for, open_database
    from pickplan.database.seed_csv import export_seed_csv
    from pickplan.scene.cell import load_cell

    if args.db_command == "build":
        progress = sys.stderr.isatty() and not args.json
        built = database_for(load_cell(args.cell), out=Path(args.out), force=args.force, progress=progress)
        if args.json:
            print(json.dumps({"ok": True, "file": str(built.path), "rebuilt": built.rebuilt, "report": built.report}))
            return 0
        if not built.rebuilt:
            print(f"{args.out}: up to date (same cell, models and builder); --force rebuilds")
            return 0
        for arm, r in built.report["arms"].items():
            print(
                f"{arm}: reaches {' / '.join(map(str, r['reachable']))} waypoints per plane (table first); "
                f"largest joint jump between neighbours {r['largest_jump_deg']:.1f} deg"
            )
        if built.report.get("apart"):
            apart = ", ".join(f"{pair} {mm:.0f} mm" for pair, mm in built.report["apart"].items())
            print(f"arms recorded apart (never closer at any waypoints; no table computed): {apart}")
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in built.report["seconds"].items())
        print(f"wrote {args.out} ({stages})")
        return 0
    if args.db_command == "show":
        from pickplan.show.database import db_show

        written = db_show(args.db, args.out, args.at, args.min_distance_mm)
        print(f"wrote {len(written) - 1} pictures and {written[-1].name} to {args.out}")
        return 0
    if args.db_command == "export":
        written = export_seed_csv(open_database(args.db), Path(args.out))
        print(f"wrote {', '.join(p.name for p in written)} to {args.out}")
        return 0
    agreement = compare(open_database(args.a), open_database(args.b), args.min_distance)
    if args.json:
        print(
            json.dumps(
                {
                    "ok": True,
                    "threshold_mm": agreement.threshold_mm,
                    "reach": agreement.reach,
                    "collision": agreement.collision,
                }
            )
        )
        return 0
    print("counts: both / only A / only B / neither")
    for arm, planes in agreement.reach.items():
        for n, counts in enumerate(planes):
            plane = "table plane" if n == 0 else f"layer {n}"
            print(f"reach {arm:>8} {plane:>11}: {agreement.rate(counts):6.1%} agree  ({' / '.join(map(str, counts))})")
    c = agreement.collision
    print(f"collision at {agreement.threshold_mm:g} mm: {agreement.rate(c):6.1%} agree  ({' / '.join(map(str, c))})")
    return 0


COMMANDS = {
    "solve": _solve,
    "replan": _replan,
    "pddl": _pddl,
    "import": _import,
    "benchmark": _benchmark,
    "batch": _batch,
    "validate": _validate,
    "export": _export,
    "show": _show,
    "db": _db,
    "domains": _domains,
    "schema": _schema,
}

if __name__ == "__main__":
    sys.exit(main())
