"""Random inputs for the property-based tests (tests/test_fuzz.py) and the reliability benchmark
(benchmarks/reliability.py), and the judgement of what pickplan did with each.

Every generator draws through a `Draw`: hypothesis's (test_fuzz.py), which shrinks a failing
example to a small one, or `RandomDraw`, a seeded generator for the benchmark's runs of a fixed
size. A judge says which property broke, in one line, or None where every one held.

- random valid scenes on small synthetic cells built in code (`random_scene`), solved by every
  planner choice and held to the validator and the exhaustive reference (`solve_and_judge`,
  `cli_solve_and_judge`);
- mutations of valid files (scene YAML/JSON, cell, the published CSV database, plan.json),
  each marked `must_reject` where no reading of the file is valid; run through the command
  line (`run_cli`) and held to the bad-input contract (`judge_cli`): exit 2 with one line on
  stderr and nothing written, or a valid outcome where the mutation kept the file valid.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import json
import math
import os
import random
import resource
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, TypeVar

import numpy as np
import yaml
from conftest import open_db, seed_csv_database
from reference.exhaustive import optimal_makespan

import pickplan
from pickplan.database.model import ArmData, Database, Grid

T = TypeVar("T")
TESTS = Path(__file__).resolve().parent
SRC = TESTS.parent / "src"


class Draw(Protocol):
    """Where a generator's choices come from; hypothesis shrinks toward the low end and the first option."""

    def integer(self, lo: int, hi: int) -> int: ...

    def choice(self, options: Sequence[T]) -> T: ...

    def permutation(self, items: Sequence[T]) -> list[T]: ...


class RandomDraw:
    """A Draw from a seeded random generator: the same seed, the same inputs."""

    def __init__(self, seed) -> None:
        self._rng = random.Random(seed)

    def integer(self, lo: int, hi: int) -> int:
        return self._rng.randint(lo, hi)

    def choice(self, options):
        return options[self._rng.randrange(len(options))]

    def permutation(self, items):
        items = list(items)
        self._rng.shuffle(items)
        return items


def chance(draw: Draw, percent: int) -> bool:
    """True in about `percent` out of 100 draws (hypothesis shrinks it to False)."""
    return draw.integer(1, 100) > 100 - percent


# --- random cells and scenes ------------------------------------------------------------------

ARM_NAMES = ("right", "left", "middle")
N_JOINTS = 7
SPACING_MM = 100  # grid spacing; the table plane is 70 mm below the bottom layer, layers 130 mm apart


@dataclass(frozen=True)
class SyntheticCell:
    """A small database built in code: nx x ny waypoints per layer, nz layers, `arms` arms.
    Reachability, table reach, joint values and pair distances come from `seed`; a pair's
    distance is drawn from 0 (touching), just below `threshold_mm`, exactly it, and well above."""

    nx: int
    ny: int
    nz: int
    arms: int
    seed: int
    reach_percent: int  # chance that an arm reaches a waypoint
    table_percent: int  # chance that an arm reaches a table point
    free_percent: int  # chance that a pair of waypoints is at least threshold_mm apart
    threshold_mm: int

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.nx, self.ny, self.nz)

    @property
    def arm_names(self) -> tuple[str, ...]:
        return ARM_NAMES[: self.arms]

    def xy(self, i: int, j: int) -> list[float]:
        return [200.0 + SPACING_MM * i, -100.0 + SPACING_MM * j]

    def xyz(self, i: int, j: int, k: int) -> list[float]:
        return [*self.xy(i, j), 180.0 + 130 * k]

    def database(self) -> Database:
        return _database(self)


@functools.lru_cache(maxsize=64)
def _database(cell: SyntheticCell) -> Database:
    rng = np.random.default_rng(cell.seed)
    grid = Grid(
        xs_mm=np.array([cell.xy(i, 0)[0] for i in range(cell.nx)]),
        ys_mm=np.array([cell.xy(0, j)[1] for j in range(cell.ny)]),
        zs_mm=np.array([cell.xyz(0, 0, k)[2] for k in range(cell.nz)]),
        table_z_mm=110.0,
    )
    lower, upper = np.full(N_JOINTS, -math.pi), np.full(N_JOINTS, math.pi)
    arms = {}
    for name in cell.arm_names:
        reach = rng.random(cell.shape) * 100 < cell.reach_percent
        table_reach = rng.random(cell.shape[:2]) * 100 < cell.table_percent
        q = rng.uniform(lower, upper, (*cell.shape, N_JOINTS)) * reach[..., None]
        table_q = rng.uniform(lower, upper, (*cell.shape[:2], N_JOINTS)) * table_reach[..., None]
        arms[name] = ArmData(
            name=name,
            joint_names=tuple(f"{name}_joint_{n + 1}" for n in range(N_JOINTS)),
            reach=reach,
            q=q,
            table_reach=table_reach,
            table_q=table_q,
            robot="synthetic",
            controller="none",
            lower=lower,
            upper=upper,
            velocity=np.full(N_JOINTS, 1.0),
        )
    n = int(np.prod(cell.shape))
    t = cell.threshold_mm
    palette = np.array([0, max(t - 1, 0), t, t + 50], dtype=float)
    free = rng.random((n, n)) * 100 < cell.free_percent
    distances = {}
    for a, name_a in enumerate(cell.arm_names):
        for name_b in cell.arm_names[a + 1 :]:
            near = palette[rng.integers(0, 3, (n, n))]  # touching, just below, or exactly the threshold
            far = palette[np.where(rng.random((n, n)) < 0.3, 2, 3)]
            distances[(name_a, name_b)] = np.where(free, far, near)
    return Database(grid=grid, arms=arms, distances=distances, source=f"synthetic:{cell}")


@dataclass(frozen=True)
class RandomScene:
    """A scene on a synthetic cell; `fields` is the scene file's content (schema pickplan.scene/1)."""

    cell: SyntheticCell
    fields: dict = field(hash=False)

    def scene(self) -> pickplan.Scene:
        return _load_scene(json.dumps(self.fields))

    def write(self, path: Path) -> Path:
        """The scene file, and beside it its database (synthetic.npz, written by pickplan's own writer)."""
        from pickplan.database.npz import save_npz

        save_npz(self.cell.database(), path.parent / "synthetic.npz", inputs_hash="synthetic")
        path.write_text(json.dumps(self.fields, indent=1))
        return path

    def __repr__(self) -> str:  # (what hypothesis prints for a failing example)
        return f"RandomScene(cell={self.cell!r}, fields={json.dumps(self.fields)})"


@functools.lru_cache(maxsize=64)
def _load_scene(text: str) -> pickplan.Scene:
    """The scene as pickplan reads it from a file (pickplan.load_scene), not as a test builds it."""
    path = Path(_scratch().name) / f"scene-{hashlib.sha256(text.encode()).hexdigest()[:16]}.json"
    path.write_text(text)
    return pickplan.load_scene(path)


@functools.cache
def _scratch() -> tempfile.TemporaryDirectory:
    return tempfile.TemporaryDirectory(prefix="fuzz-scenes-")


def random_cell(draw: Draw, max_cells: int = 12, three_arms_percent: int = 0) -> SyntheticCell:
    """At most max_cells waypoints (up to 3 x 4 per layer, 5 x 6 from 30 waypoints on), up to 3 layers."""
    side = 3 if max_cells < 30 else 5
    nx, ny = draw.integer(1, side), draw.integer(2, side + 1)
    nz = draw.integer(1, max(1, min(3, max_cells // (nx * ny))))
    return SyntheticCell(
        nx=nx,
        ny=ny,
        nz=nz,
        arms=3 if chance(draw, three_arms_percent) else 2,
        seed=draw.integer(0, 2**32 - 1),
        reach_percent=draw.choice((100, 90, 75, 50)),
        table_percent=draw.choice((100, 90, 60)),
        free_percent=draw.choice((100, 85, 65)),
        threshold_mm=draw.choice((50, 0, 75)),
    )


def random_scene(draw: Draw, max_cells: int = 12, max_parts: int = 4, three_arms_percent: int = 0) -> RandomScene:
    """A scene pickplan must take: arms start in the layers used, parts have distinct picks and
    distinct places on the grid. It may still be unsolvable, or rejected on its face (an arm that
    cannot reach its start, a part no arm can carry): what pickplan says of it is judged, not assumed."""
    cell = random_cell(draw, max_cells, three_arms_percent)
    db = cell.database()
    mode = draw.integer(1, 4)
    layers = None
    if mode >= 3 and chance(draw, 30):
        layers = draw.integer(1, cell.nz)
    used = layers or (1 if mode <= 2 else cell.nz)
    arms, starts = [], []
    cells = [(i, j, k) for i in range(cell.nx) for j in range(cell.ny) for k in range(used)]
    for name in cell.arm_names:
        # mostly a start pickplan takes (reachable, clear of the arms before); now and then any
        fine = [c for c in cells if db.arms[name].reach[c] and all(_clear(cell, db, s, name, c) for s in starts)]
        start = draw.choice(fine) if fine and not chance(draw, 5) else draw.choice(cells)
        starts.append((name, start))
        arms.append({"name": name, "start_mm": cell.xyz(*start)})
    strict = draw.choice((False, True))
    table = [(i, j) for i in range(cell.nx) for j in range(cell.ny)]
    # mostly where some arm can pick or drop (so that fewer scenes are rejected on their face); now and then anywhere
    grip = [c for c in table if any(a.reach[(*c, 0)] and (a.table_reach[c] or not strict) for a in db.arms.values())]
    n_parts = draw.integer(1, min(max_parts, len(table)))
    ends = grip if len(grip) >= n_parts and not chance(draw, 10) else table
    picks, places = draw.permutation(ends)[:n_parts], draw.permutation(ends)[:n_parts]
    fields = {
        "schema": "pickplan.scene/1",
        # never loaded: the Database comes with the scene (a file database in benchmarks' CLI runs)
        "database": {"kind": "file", "path": "synthetic.npz"},
        "min_distance_mm": cell.threshold_mm,
        "mode": mode,
        "swaps": draw.choice(("forbid", "allow")),
        "step_duration_s": draw.choice((0.5, 0.25, 1.5)),
        "strict_table_reach": strict,
        "arms": arms,
        "pieces": [
            {"name": f"p{n}", "pick_mm": cell.xy(*pick), "place_mm": cell.xy(*place)}
            for n, (pick, place) in enumerate(zip(picks, places))
        ],
    }
    if layers is not None:
        fields["layers"] = layers
    return RandomScene(cell, fields)


def _clear(cell: SyntheticCell, db: Database, other: tuple[str, tuple], name: str, c: tuple) -> bool:
    """Whether arm `name` at c is clear of arm other[0] at other[1] (the step model's collision rule)."""
    grid = db.grid
    d = db.distance(other[0], name)[grid.flat(other[1]), grid.flat(c)]
    return c != other[1] and d > 0 and d >= cell.threshold_mm


UNKNOWN = "unknown"  # the reference search was not run to its end (its state space is too large)
REFERENCE_BUDGET = 1_000_000  # joint successors the reference may try: about 1-2 s of pure Python
MOVES_BY_MODE = {1: 4, 2: 8, 3: 10, 4: 26}


def reference_optimum(rs: RandomScene, budget: int = REFERENCE_BUDGET) -> int | None | str:
    """The exhaustive reference's least makespan (None: no plan exists), or UNKNOWN where it would
    try more than `budget` joint successors: it is a plain breadth-first search in Python, whose
    states each have up to (moves + 2) ** arms successors."""
    scene = rs.scene()
    branching = (min(MOVES_BY_MODE[scene.mode], rs.cell.nx * rs.cell.ny * rs.cell.nz - 1) + 2) ** rs.cell.arms
    try:
        return optimal_makespan(scene, rs.cell.database(), max_states=max(budget // branching, 100))
    except RuntimeError:
        return UNKNOWN


# --- solving and judging ----------------------------------------------------------------------

PLANNER_CHOICES = ("optimal", "fast", "anytime")
TIME_LIMITS_S = {"optimal": 30, "fast": 30, "anytime": 2}  # far above these tasks' needs; anytime's is its stop


@dataclass
class SolveRecord:
    """One solve: what came back, how many plans the validator checked, and the first property
    that broke (None: all held)."""

    planner: str
    outcome: str  # an Outcome value, "rejected" (InputError on its face) or "crash"
    makespan: int | None = None
    plans_checked: int = 0
    invalid_plans: int = 0
    failure: str | None = None
    seconds: float = 0.0

    @property
    def crashed(self) -> bool:
        return self.outcome == "crash"


def solve_and_judge(rs: RandomScene, planner: str, reference, time_limit: float) -> SolveRecord:
    """pickplan.solve on the scene; every plan it reports or returns goes through pickplan.check,
    and against the reference (an int, None for no plan, or UNKNOWN): optimal's makespan equals
    the optimum, any other plan's is at least it, a plan marked optimal is the optimum, the lower
    bound never exceeds it, and a proof that no plan exists (or a rejection on its face) agrees."""
    scene, db = rs.scene(), rs.cell.database()
    record = SolveRecord(planner, "crash")
    seen = []
    start = time.perf_counter()
    try:
        solution = pickplan.solve(scene, database=db, planner=planner, time_limit=time_limit, on_plan=seen.append)
    except pickplan.InputError as exc:
        record.outcome, record.seconds = "rejected", time.perf_counter() - start
        if reference not in (None, UNKNOWN):
            record.failure = f"rejected on its face ({exc}), but the reference finds a plan of {reference} steps"
        return record
    except Exception as exc:  # any other exception is a crash: the property under test
        record.seconds = time.perf_counter() - start
        record.failure = f"crash: {type(exc).__name__}: {exc} ({_where(exc)})"
        return record
    record.seconds = time.perf_counter() - start
    record.outcome = solution.outcome.value
    plan = solution.plan
    record.makespan = plan.makespan if plan else None
    failures = []
    for p in [*seen, *([plan] if plan else [])]:
        record.plans_checked += 1
        try:
            pickplan.check(p, scene, db)
        except pickplan.ValidationError as exc:
            record.invalid_plans += 1
            failures.append(f"a plan of {p.makespan} steps fails the validator: {exc}")
    failures += _against_reference(solution, planner, reference)
    record.failure = failures[0] if failures else None
    return record


def _against_reference(solution, planner: str, reference) -> list[str]:
    Outcome = pickplan.Outcome
    plan, outcome = solution.plan, solution.outcome
    out = []
    if outcome == Outcome.SOLVED_OPTIMALLY and plan is not None and not plan.optimal:
        out.append("outcome solved-optimally but the plan is not marked optimal")
    if outcome == Outcome.UNSOLVABLE and plan is not None:
        out.append("outcome unsolvable with a plan")
    if outcome == Outcome.ERROR:
        out.append(f"outcome error: {(solution.search.log or '')[-300:]!r}")
    if outcome == Outcome.UNSOLVABLE and reference not in (None, UNKNOWN):
        out.append(f"proven unsolvable, but the reference finds a plan of {reference} steps")
    lb = solution.prepared.lower_bound
    if reference not in (None, UNKNOWN) and lb is not None and lb > reference:
        out.append(f"lower bound {lb} above the optimum {reference}")
    return out + (plan_failures(plan, planner, reference) if plan is not None else [])


def plan_failures(plan, planner: str, reference) -> list[str]:
    """A (valid) plan against the reference: see solve_and_judge."""
    out = []
    if planner == "optimal" and not plan.optimal:
        out.append(f"optimal returned a plan of {plan.makespan} steps not marked optimal")
    if reference is None:
        out.append(f"a plan of {plan.makespan} steps where the reference finds none")
    elif reference != UNKNOWN and plan.makespan < reference:
        out.append(f"a valid plan of {plan.makespan} steps, shorter than the reference's optimum {reference}")
    elif reference != UNKNOWN and plan.optimal and plan.makespan != reference:
        out.append(f"a plan of {plan.makespan} steps marked optimal; the optimum is {reference}")
    return out


def _where(exc: BaseException) -> str:
    frame = traceback.extract_tb(exc.__traceback__)[-1]
    return f"{Path(frame.filename).name}:{frame.lineno}"


# --- the command line -------------------------------------------------------------------------


@dataclass
class CliResult:
    code: int | None  # None: it did not end within the time limit
    stdout: str
    stderr: str
    seconds: float

    @property
    def traceback(self) -> bool:
        return "Traceback (most recent call last)" in self.stderr


def run_cli(
    argv: list[str],
    in_process: bool = True,
    timeout: float = 60,
    env: dict | None = None,
    memory_limit_mb: int | None = None,
) -> CliResult:
    """pickplan's command line on argv. In process (fast: no interpreter start-up) an exception
    that escapes main() is what the installed command would print as a traceback with exit 1,
    so it is reported so; a subprocess runs `python -m pickplan.cli` itself (within `timeout`
    seconds and, if given, `memory_limit_mb` of address space)."""
    start = time.perf_counter()
    if not in_process:
        return run_subprocess([sys.executable, "-m", "pickplan.cli", *argv], None, timeout, memory_limit_mb, env)
    from pickplan.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _printed_warnings(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
        except BaseException:  # noqa: BLE001  (what the interpreter would print and exit 1 with)
            traceback.print_exc(file=err)
            code = 1
    return CliResult(code, out.getvalue(), err.getvalue(), time.perf_counter() - start)


@contextlib.contextmanager
def _printed_warnings(err: io.StringIO):
    """Warnings on stderr under the interpreter's default filters, as the installed command prints
    them (pytest would record them instead, hiding lines the command's user sees)."""
    with warnings.catch_warnings():
        warnings.resetwarnings()
        warnings.simplefilter("default")
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
            warnings.simplefilter("ignore", category)
        warnings.showwarning = lambda message, category, filename, lineno, file=None, line=None: err.write(
            warnings.formatwarning(message, category, filename, lineno, line)
        )
        yield


def run_subprocess(
    argv: list[str], stdin: str | None, timeout: float, memory_limit_mb: int | None = None, env: dict | None = None
) -> CliResult:
    start = time.perf_counter()

    def limit_memory() -> None:
        if memory_limit_mb:
            limit = memory_limit_mb << 20
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    try:
        done = subprocess.run(
            argv,
            input=stdin,
            capture_output=True,
            text=True,
            errors="replace",
            timeout=timeout,
            env=env,
            preexec_fn=limit_memory,
        )
    except subprocess.TimeoutExpired as exc:
        return CliResult(None, _text(exc.stdout), _text(exc.stderr), time.perf_counter() - start)
    return CliResult(done.returncode, done.stdout, done.stderr, time.perf_counter() - start)


def _text(data) -> str:
    return data.decode(errors="replace") if isinstance(data, bytes) else (data or "")


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []


def judge_cli(result: CliResult, out: Path | None, must_reject: bool, scene: Path | None = None) -> str | None:
    """The bad-input contract: exit 2 with exactly one line on stderr and nothing in `out`;
    where the input may still be valid, also 0 (the plan in `out` validates against `scene`, and no
    staged file is left there)
    or a planner's outcome (3 unsolvable, 4 time limit, 6 no plan) with one line and nothing
    written. Never 1, never a traceback, never a hang."""
    if result.code is None:
        return f"no exit within {result.seconds:.0f} s"
    if result.traceback or result.code == 1:
        return f"exit {result.code}: {_last_line(result.stderr)}"
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    if result.code == 2:
        if len(lines) != 1:
            return f"exit 2 with {len(lines)} lines on stderr: {result.stderr[-500:]!r}"
        if out is not None and files_in(out):
            return f"exit 2, but {out} holds {files_in(out)}"
        return None
    if must_reject:
        return f"exit {result.code} on input that no reading makes valid (expected 2); stderr {result.stderr[-300:]!r}"
    if result.code == 0:
        staged = [name for name in files_in(out) if name.startswith(".")] if out is not None else []
        if staged:
            return f"exit 0, but {out} holds staged files {staged}"
        if out is not None and scene is not None and (out / "plan.json").exists():
            check = run_cli(["validate", str(out / "plan.json"), "--scene", str(scene)])
            if check.code != 0:
                return f"exit 0, but the plan written does not validate: {_last_line(check.stderr)}"
        return None
    if result.code in (3, 4, 6):
        errors = [line for line in lines if not line.startswith("warning: ")]
        if len(errors) != 1:
            return f"exit {result.code} with {len(errors)} error lines on stderr: {result.stderr[-500:]!r}"
        if out is not None and files_in(out):
            return f"exit {result.code}, but {out} holds {files_in(out)}"
        return None
    return f"exit {result.code}: {_last_line(result.stderr)}"


def cli_solve_and_judge(rs: RandomScene, planner: str, reference, time_limit: float, folder: Path) -> SolveRecord:
    """`pickplan solve` in its own process on the scene file (and its database file beside it):
    the plan it writes goes through pickplan.check and against the reference as in solve_and_judge;
    exit 2 (rejected on its face) and 3 (proven unsolvable) agree with the reference, with one line
    on stderr and nothing written; 1 or a traceback is a crash."""
    scene = rs.write(folder / "scene.json")
    out = folder / "out"
    argv = ["solve", str(scene), "-o", str(out), "--planner", planner, "--time-limit", str(time_limit)]
    result = run_cli(argv, in_process=False, timeout=time_limit + 120)
    record = SolveRecord(f"{planner} (command line)", "crash", seconds=result.seconds)
    if result.code is None or result.traceback or result.code == 1:
        record.failure = judge_cli(result, out, must_reject=False)
        return record
    record.outcome = {0: "solved", 2: "rejected", 3: "unsolvable", 4: "timeout", 5: "out-of-memory", 6: "no-plan"}.get(
        result.code, f"exit {result.code}"
    )
    failures = [] if result.code == 0 else [judge_cli(result, out, must_reject=False)]
    if result.code in (2, 3) and reference not in (None, UNKNOWN):
        failures.append(f"exit {result.code}, but the reference finds a plan of {reference} steps")
    if result.code == 0:
        plan = pickplan.load_plan(out / "plan.json")
        record.makespan, record.plans_checked = plan.makespan, 1
        try:
            pickplan.check(plan, rs.scene(), rs.cell.database())
        except pickplan.ValidationError as exc:
            record.invalid_plans = 1
            failures.append(f"the plan written fails the validator: {exc}")
        failures += plan_failures(plan, planner, reference)
    failures = [f for f in failures if f]
    record.failure = failures[0] if failures else None
    return record


def _last_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    return lines[-1][:300] if lines else "(nothing on stderr)"


# --- mutations of valid files -----------------------------------------------------------------


@dataclass(frozen=True)
class Mutated:
    """A file's new content and what was done to it; must_reject: no reading of it is valid."""

    kind: str  # the class of mutation, for the statistics
    data: bytes
    what: str
    must_reject: bool

    def __repr__(self) -> str:
        head = self.data[:200]
        return f"Mutated(what={self.what!r}, must_reject={self.must_reject}, data[:200]={head!r})"


Path_ = tuple  # a path into parsed YAML/JSON: keys and list indices


def _paths(value, prefix: Path_ = ()) -> list[Path_]:
    """Every path into a parsed document, parents before children."""
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for n, v in enumerate(value):
            out += _paths(v, (*prefix, n))
    return out


def _get(doc, path: Path_):
    for p in path:
        doc = doc[p]
    return doc


def _parent(doc, path: Path_):
    return _get(doc, path[:-1]), path[-1]


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _show(path: Path_) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path).lstrip(".")


def _dump(doc, fmt: str) -> bytes:
    return (json.dumps(doc, indent=1) if fmt == "json" else yaml.safe_dump(doc, sort_keys=False)).encode()


DEEP = 20_000  # nesting far beyond any parser's recursion limit
DOCUMENT_MUTATIONS = (
    "delete",
    "bool for number",
    "string for number",
    "wrong type",
    "huge number",
    "negative number",
    "non-finite number",
    "unknown field",
    "renamed field",
    "duplicate key",
    "truncate",
    "random bytes",
    "deep nesting",
    "empty",
)
NUMBER_MUTATIONS = ("bool for number", "string for number", "huge number", "negative number", "non-finite number")


def mutate_document(
    draw: Draw, text: str, fmt: str, kinds: Sequence[str] = DOCUMENT_MUTATIONS, free: Sequence[Path_] = ()
) -> Mutated:
    """A mutation of a valid YAML or JSON file (a scene, a cell, a plan), of one of `kinds`: on the
    parsed document, written back in the same format, or on the text (truncation, bytes, duplicate
    keys, deep nesting). Nothing under a path in `free` (a mapping that takes any keys and values,
    so that no change there is an error) is changed."""
    doc = json.loads(text) if fmt == "json" else yaml.safe_load(text)
    paths = [p for p in _paths(doc) if not any(p[: len(f)] == tuple(f) for f in free)]
    numbers = [p for p in paths if _number(_get(doc, p))]
    kind = draw.choice(kinds)
    if kind in NUMBER_MUTATIONS and not numbers:
        kind = "wrong type"
    if kind in ("truncate", "random bytes", "empty"):
        return _mutate_bytes(draw, text.encode(), kind)
    if kind == "duplicate key":
        return _duplicate_key(draw, doc, text, fmt)
    if kind == "deep nesting":
        return _deep(draw, doc, paths, fmt)
    if kind in NUMBER_MUTATIONS:
        path = draw.choice(numbers)
        parent, key = _parent(doc, path)
        old = parent[key]
        must = True
        if kind == "bool for number":
            parent[key] = draw.choice((True, False))
        elif kind == "string for number":
            parent[key] = draw.choice((str(old), f"{old} mm", ""))
        elif kind == "huge number":
            parent[key] = draw.choice((1e300, 10**30, 2**63, -1e300))
            must = False  # a large value may be in range (a collision threshold, a coordinate off the grid)
        elif kind == "negative number":
            parent[key] = -abs(old) - draw.integer(1, 1000)
            must = False  # a coordinate may be negative
        else:
            parent[key] = draw.choice((math.inf, -math.inf, math.nan))
        return Mutated(kind, _dump(doc, fmt), f"{kind} at {_show(path)} (was {old!r})", must)
    if kind == "delete":
        path = draw.choice(paths)
        parent, key = _parent(doc, path)
        del parent[key]
        # an optional field or one list item of several may go
        return Mutated(kind, _dump(doc, fmt), f"deleted {_show(path)}", False)
    if kind == "wrong type":
        path = draw.choice(paths)
        parent, key = _parent(doc, path)
        old = parent[key]
        new = draw.choice(({"x": 1}, [1, 2, 3], "text", 3, [[]], None))
        parent[key] = new
        # a value of another type is never valid, except a number for a number (a float field takes an
        # int) and null (an optional field's default)
        must = type(new) is not type(old) and not (_number(new) and _number(old)) and new is not None
        return Mutated(kind, _dump(doc, fmt), f"{_show(path)}: {old!r} -> {new!r}", must)
    where = draw.choice([p for p in [(), *paths] if isinstance(_get(doc, p), dict) and _get(doc, p)])
    target = _get(doc, where)
    if kind == "unknown field":
        name = draw.choice(("colour", "Mode", "schema_", "extra"))
        target[name] = 1
        return Mutated(kind, _dump(doc, fmt), f"unknown field {name!r} in {_show(where) or 'the top level'}", True)
    key = draw.choice(list(target))
    new_key = draw.choice((f"{key}_", key.upper(), f" {key}"))
    target[new_key] = target.pop(key)
    return Mutated(kind, _dump(doc, fmt), f"renamed {_show((*where, key))} to {new_key!r}", True)


def _mutate_bytes(draw: Draw, data: bytes, kind: str) -> Mutated:
    if kind == "empty":
        return Mutated(kind, b"", "empty file", True)
    if kind == "truncate":
        n = draw.integer(0, len(data) - 1)
        # a cut may still leave a valid file (YAML cut after an optional field, or between list items)
        return Mutated(kind, data[:n], f"truncated to {n} of {len(data)} bytes", False)
    at = draw.integer(0, len(data) - 1)
    junk = bytes(draw.integer(0, 255) for _ in range(draw.integer(1, 8)))
    overwrite = draw.choice((True, False))
    new = data[:at] + junk + data[at + len(junk) if overwrite else at :]
    return Mutated(kind, new, f"{'overwrote' if overwrite else 'inserted'} {junk!r} at byte {at}", False)


def _duplicate_key(draw: Draw, doc: dict, text: str, fmt: str) -> Mutated:
    """A top-level key given twice, with different values: which one counts is anybody's guess."""
    key = draw.choice([k for k, v in doc.items() if not isinstance(v, (dict, list))] or list(doc))
    old = doc[key]
    value = old + 1 if _number(old) else f"{old}x" if isinstance(old, str) else not old
    if fmt == "json":
        new = text.replace("{", "{" + json.dumps(key) + ": " + json.dumps(value) + ", ", 1)
    else:
        new = f"{key}: {json.dumps(value)}\n" + text
    return Mutated("duplicate key", new.encode(), f"duplicate key {key!r}", True)


def _deep(draw: Draw, doc, paths: list[Path_], fmt: str) -> Mutated:
    """A value replaced by a list or mapping nested DEEP levels deep."""
    path = draw.choice(paths)
    marker = "__deep__"
    parent, key = _parent(doc, path)
    parent[key] = marker
    opener, closer = draw.choice((("[", "]"), ('{"a": ' if fmt == "json" else "{a: ", "}")))
    deep = opener * DEEP + "1" + closer * DEEP
    quoted = json.dumps(marker) if fmt == "json" else marker
    data = _dump(doc, fmt).decode().replace(quoted, deep, 1).encode()
    return Mutated("deep nesting", data, f"{_show(path)}: nested {DEEP} deep", True)


# The published CSV database: which value of which line a mutation changes


@dataclass(frozen=True)
class CsvMutation:
    kind: str  # the class of mutation, for the statistics
    file: str  # db_joint_cfg.csv or db_collision.csv
    line: int  # 0-based line of the file
    column: int
    value: str | None  # the new text of the value; None: the line is dropped or written twice
    must_reject: bool
    what: str


JOINT_LINES, COLLISION_LINES = 3, 1  # header lines
# field -> (file, its columns); db_joint_cfg.csv holds X,Y,Z, the reach flag and J1..J7 of the
# right arm, then the same of the left; db_collision.csv the left and the right waypoint, then the distance
CSV_FIELDS = {
    "waypoint": ("db_joint_cfg.csv", (0, 1, 2, 11, 12, 13)),
    "reach flag": ("db_joint_cfg.csv", (3, 14)),
    "joint angle": ("db_joint_cfg.csv", (*range(4, 11), *range(15, 22))),
    "pair waypoint": ("db_collision.csv", tuple(range(6))),
    "distance": ("db_collision.csv", (6,)),
}
CSV_VALUES = {
    "garbage": ("abc", "0x1F", "1,5"),
    "non-finite": ("inf", "-inf", "nan", "1e999"),
    "empty": ("", " "),
    "extra value": ("12,13",),
    "finite number": ("7", "-3.5"),
}
CSV_MUTATIONS = (*CSV_VALUES, "line dropped", "line written twice")


def mutate_csv(draw: Draw, n_joint_rows: int, n_collision_rows: int, field: str, kind: str) -> CsvMutation:
    """One `field` value of the published database replaced, by a value of the class `kind`
    (garbage, non-finite, empty, an extra value: errors wherever they are; another finite number,
    valid for a joint angle or a distance), or (kind "line ...") its data line dropped or written twice."""
    file, columns = CSV_FIELDS[field]
    joints = file == "db_joint_cfg.csv"
    header, rows = (JOINT_LINES, n_joint_rows) if joints else (COLLISION_LINES, n_collision_rows)
    line = header + draw.integer(0, rows - 1)
    where = f"{file}:{line + 1}"
    if kind in ("line dropped", "line written twice"):
        return CsvMutation(kind, file, line, 0, None, True, f"{where} {kind.removeprefix('line ')}")
    column = draw.choice(columns)
    value = draw.choice(CSV_VALUES[kind])
    must = kind != "finite number" or field not in ("joint angle", "distance")
    return CsvMutation(kind, file, line, column, value, must, f"{where} column {column + 1} ({field}) -> {value!r}")


def apply_csv(folder: Path, mutation: CsvMutation) -> None:
    path = folder / mutation.file
    lines = path.read_text().splitlines()
    if mutation.value is None:
        lines[mutation.line : mutation.line + 1] = [] if mutation.kind == "line dropped" else [lines[mutation.line]] * 2
    else:
        values = lines[mutation.line].split(",")
        values[mutation.column] = mutation.value
        lines[mutation.line] = ",".join(values)
    path.write_text("\n".join(lines) + "\n")


# plan.json: tampered plans for `pickplan validate`


PLAN_TAMPERINGS = (
    "joint value",
    "joint count",
    "non-finite joint",
    "cell",
    "cell_mm",
    "arm name",
    "frame dropped",
    "frame label",
    "makespan",
    "holding",
    "phase",
    "schema",
    "mode",
    "lower bound",
    "step duration",
    "arm order",
    "joint limits",
    "robot",
    "controller",
    "piece",
    "truncate",
    "random bytes",
)


PLAN_FREE = (("planner", "stats"),)  # plan.json's mapping of any statistics a planner reports


def tamper_plan(draw: Draw, plan: dict, kinds: Sequence[str] = PLAN_TAMPERINGS) -> Mutated:
    """A plan made by pickplan and changed so that it breaks the step model or its own file
    format. Each change below is one no valid plan.json allows, hence must_reject, except the
    text mutations and a joint value moved within the validator's tolerance."""
    plan = json.loads(json.dumps(plan))
    frames = plan["frames"]
    t = draw.integer(1, len(frames) - 1)
    arm = draw.choice(sorted(frames[t]["arms"]))
    f = frames[t]["arms"][arm]
    kind = draw.choice(kinds)
    must = True
    if kind == "joint value":
        n = draw.integer(0, len(f["q"]) - 1)
        delta = draw.choice((0.5, -0.01, 1e-3, 1e-9))
        f["q"][n] += delta
        must = abs(delta) > 1e-6  # the validator's tolerance (pickplan.plan.validate.Q_TOLERANCE)
        what = f"frame {t} {arm} q[{n}] + {delta}"
    elif kind == "joint count":
        f["q"] = f["q"][:-1] if draw.choice((True, False)) else [*f["q"], 0.0]
        what = f"frame {t} {arm}: {len(f['q'])} joint values"
    elif kind == "cell":
        axis = draw.integer(0, 2)
        f["cell"][axis] += draw.choice((1, -1, 50))
        what = f"frame {t} {arm} cell[{axis}] changed"
    elif kind == "cell_mm":
        f["cell_mm"][draw.integer(0, 2)] += draw.choice((1.0, -100.0))
        what = f"frame {t} {arm} cell_mm changed"
    elif kind == "arm name":
        frames[t]["arms"]["intruder"] = frames[t]["arms"].pop(arm)
        what = f"frame {t}: arm {arm} renamed"
    elif kind == "frame dropped":
        del frames[t]
        what = f"frame {t} dropped"
    elif kind == "makespan":
        plan["makespan"] += draw.choice((1, -1))
        what = "makespan changed"
    elif kind == "holding":
        old = f["holding"]
        f["holding"] = draw.choice(("p0", "nothing", None))
        what = f"frame {t} {arm} holding {old!r} -> {f['holding']!r}"
        must = f["holding"] != old
    elif kind == "non-finite joint":
        f["q"][0] = draw.choice((math.inf, math.nan))
        what = f"frame {t} {arm} q[0] -> {f['q'][0]}"
    elif kind == "phase":
        f["phase"] = draw.choice((4, -1, (f["phase"] + 1) % 4))
        what = f"frame {t} {arm} phase -> {f['phase']}"
    elif kind == "frame label":
        frames[t]["t"] = t + draw.choice((1, -1, 100))
        what = f"frame {t} labelled {frames[t]['t']}"
    elif kind == "schema":
        plan["schema"] = draw.choice(("pickplan.plan/2", "", "pickplan.scene/1"))
        what = f"schema {plan['schema']!r}"
    elif kind == "mode":
        plan["mode"] = plan["mode"] % 4 + draw.integer(1, 3)
        what = f"mode {plan['mode']}"
    elif kind == "lower bound":
        plan["lower_bound"] = plan["makespan"] + draw.integer(1, 10)
        what = f"lower bound {plan['lower_bound']}, makespan {plan['makespan']}"
    elif kind == "step duration":
        plan["step_duration_s"] *= draw.choice((2, 0.5))
        what = f"step_duration_s {plan['step_duration_s']}"
    elif kind == "arm order":
        plan["arms"].reverse()
        what = "the header's arms in the other order"
    elif kind in ("joint limits", "robot", "controller"):
        # the header's robot, controller and limits are the database's: export times and writes by them
        header = plan["arms"][draw.integer(0, len(plan["arms"]) - 1)]
        if kind == "joint limits":
            which, n = draw.choice(("lower", "upper", "velocity")), draw.integer(0, len(header["joint_names"]) - 1)
            header["limits"][which][n] *= draw.choice((10.0, 0.5))
            what = f"arm {header['name']}: limits.{which}[{n}] -> {header['limits'][which][n]}"
        elif kind == "robot":
            header["robot"] += "_x"
            what = f"arm {header['name']}: robot {header['robot']!r}"
        else:
            header["controller"] = draw.choice([c for c in ("abb", "ur", "none") if c != header["controller"]])
            what = f"arm {header['name']}: controller {header['controller']!r}"
    elif kind == "piece":
        f["piece"] = draw.choice(("zz", plan["pieces"][0]["name"] if f["piece"] is None else None))
        what = f"frame {t} {arm} piece -> {f['piece']!r}"
    else:
        text = json.dumps(plan, indent=1).encode()
        if kind == "truncate":
            n = draw.integer(0, len(text) - 2)  # at least the closing brace goes
            return Mutated(kind, text[:n], f"truncated to {n} of {len(text)} bytes", True)
        return _mutate_bytes(draw, text, "random bytes")
    return Mutated(kind, json.dumps(plan, indent=1).encode(), what, must)


# --- the valid files the mutations start from -------------------------------------------------

ROBOTS = SRC / "pickplan" / "robots"
SHIPPED_CELLS = ("yumi", "ur5e_pair", "yumi_fine")  # src/pickplan/robots/NAME.cell.yaml
PUBLISHED_DB = SRC / "pickplan" / "database" / "published"
YUMI_PARTS = [  # the published 2-part instance (examples/yumi_2parts.yaml)
    {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
    {"name": "p2", "pick_mm": [300, 250], "place_mm": [400, -450]},
]
YUMI_ARMS = [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "left", "start_mm": [600, -150, 180]}]


def synthetic_scene_fields(db_dir: Path) -> dict:
    """A scene on a 2 x 4 open synthetic cell in the published CSV layout (tests/conftest.py), two
    parts, every optional field written out so that mutations reach them too."""
    db = open_db(nx=2, ny=4)
    db.write(db_dir)
    return {
        "schema": "pickplan.scene/1",
        "database": seed_csv_database(db_dir),
        "min_distance_mm": 50,
        "mode": 2,
        "layers": 1,
        "swaps": "forbid",
        "step_duration_s": 0.5,
        "strict_table_reach": False,
        "arms": [{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 3, 0)}],
        "pieces": [
            {"name": "a", "pick_mm": db.xy(0, 1), "place_mm": db.xy(1, 1)},
            {"name": "b", "pick_mm": db.xy(1, 2), "place_mm": db.xy(0, 2)},
        ],
    }


def solved_scene_fields(db_dir: Path) -> dict:
    """synthetic_scene_fields with two more parts, so that both arms carry two each: the scene
    of the plans that are tampered with."""
    fields = synthetic_scene_fields(db_dir)
    fields["pieces"] += [
        {"name": "c", "pick_mm": [200, 200], "place_mm": [300, -100]},
        {"name": "d", "pick_mm": [300, 200], "place_mm": [200, -100]},
    ]
    return fields


def seed_csv_scene(path: Path, db_dir: Path) -> Path:
    """The published 2-part instance in mode 2 on the published CSV database copied to db_dir."""
    fields = {
        "schema": "pickplan.scene/1",
        "database": seed_csv_database(db_dir),
        "mode": 2,
        "arms": YUMI_ARMS,
        "pieces": YUMI_PARTS[:1],
    }
    path.write_text(yaml.safe_dump(fields, sort_keys=False))
    return path


def small_cell_text(name: str) -> str:
    """A shipped cell file with its grid cut to 2 x 3 waypoints in its bottom layer (robots, arms,
    tool frames and table as shipped), so that building its database takes a second."""
    cell = yaml.safe_load((ROBOTS / f"{name}.cell.yaml").read_text())
    grid = cell["grid"]
    grid["x_mm"]["count"], grid["y_mm"]["count"] = 2, 3
    grid["layers_mm"] = grid["layers_mm"][:1]
    return yaml.safe_dump(cell, sort_keys=False)


def published_rows() -> tuple[int, int]:
    """Data lines of the published db_joint_cfg.csv and db_collision.csv."""
    counts = [
        sum(1 for line in (PUBLISHED_DB / name).read_text().splitlines()[skip:] if line.strip())
        for name, skip in (("db_joint_cfg.csv", JOINT_LINES), ("db_collision.csv", COLLISION_LINES))
    ]
    return counts[0], counts[1]


# --- files that are no regular files ----------------------------------------------------------

NON_REGULAR_KINDS = ("device", "fifo")  # /dev/zero (endless), a named pipe nobody writes to (blocks for ever)
NON_REGULAR_ROLES = ("scene", "joints csv", "collision csv", "database file", "cell", "urdf", "srdf", "plan")


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def non_regular_case(role: str, kind: str, folder: Path) -> tuple[Path, list[str], Path]:
    """A command whose input file in `role` is no regular file: (that file, argv, output folder)."""
    special = Path("/dev/zero") if kind == "device" else fifo(folder / "pipe")
    fields = synthetic_scene_fields(folder / "db")
    if role in ("joints csv", "collision csv"):
        fields["database"][role.split()[0]] = str(special)
    if role == "database file":
        fields["database"] = {"kind": "file", "path": str(special)}
    scene = folder / "scene.json"
    scene.write_text(json.dumps(fields))
    cell = yaml.safe_load(small_cell_text("yumi"))
    if role in ("urdf", "srdf"):
        cell["robots"][0][role] = str(special)
    (folder / "cell.yaml").write_text(yaml.safe_dump(cell))
    out = folder / "out"
    if role == "scene":
        argv = ["solve", str(special), "-o", str(out)]
    elif role in ("cell", "urdf", "srdf"):
        argv = ["db", "build", str(special if role == "cell" else folder / "cell.yaml"), "-o", str(out / "db.npz")]
    elif role == "plan":
        argv = ["validate", str(special), "--scene", str(scene)]
    else:
        argv = ["solve", str(scene), "-o", str(out)]
    return special, argv, out


def run_in_one_process(argvs: list[list[str]], timeout_s: float, memory_limit_mb: int) -> list[CliResult]:
    """Several command lines, each run in process (run_cli) within `timeout_s` seconds, all in one
    subprocess of at most `memory_limit_mb` of address space: one interpreter start for them all,
    and a command that hangs or fills memory takes neither the caller nor the machine with it."""
    script = f"import sys; sys.path.insert(0, {str(TESTS)!r}); import fuzz_inputs; fuzz_inputs._run_stdin({timeout_s})"
    done = run_subprocess(
        [sys.executable, "-c", script], json.dumps(argvs), timeout_s * len(argvs) + 60, memory_limit_mb
    )
    return [CliResult(**r) for r in json.loads(done.stdout)]


def _run_stdin(timeout_s: float) -> None:
    """run_in_one_process's other end: argvs as JSON on stdin, CliResults as JSON on stdout."""
    import signal

    def alarm(signum, frame):
        raise _TimeUp

    signal.signal(signal.SIGALRM, alarm)
    results = []
    for argv in json.loads(sys.stdin.read()):
        signal.alarm(int(math.ceil(timeout_s)))
        try:
            result = run_cli(argv)
        except _TimeUp:
            result = CliResult(None, "", "", timeout_s)
        signal.alarm(0)
        if "_TimeUp" in result.stderr:  # (the alarm inside main(): run_cli reported it as a crash)
            result = CliResult(None, result.stdout, "", result.seconds)
        results.append(result.__dict__)
    print(json.dumps(results))


class _TimeUp(BaseException):
    """The alarm of _run_stdin (BaseException: no `except Exception` in pickplan swallows it)."""
