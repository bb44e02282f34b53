"""Run Fast Downward (the build bundled with up-fast-downward) and SymK (up-symk, a
Fast Downward fork with symbolic search) on a rendered task.

A planner (--planner) is one or more search configurations (CONFIGS, data) that run
side by side as separate processes, one per core: the first proof wins, the others
are killed (PlannerConfig, _race). Three routes, same planners:
- "sas": pickplan's own grounding of the task (pickplan.sas) goes straight to
  Fast Downward's search; the translator, tens of seconds in modes 3-4, is
  skipped. Only for the "joint" encoding.
- "files": the driver runs the translator and search on the files pickplan
  rendered. This skips UP's PDDL parse/write round trip, which costs seconds on
  large tasks.
- "up": the UP Problem (parsed from the rendered text) is solved by UP's Fast
  Downward or SymK engine's solve(), as a researcher would with OneshotPlanner
  (the planner's first configuration only: solve() blocks).
The sas and files routes run the drivers bundled with up-fast-downward and up-symk
directly (driver_command) and never import unified-planning, which costs 1.5 s; a
plain search on a SAS file skips the driver too and runs the search binary
(planner_command): the driver is a Python process of its own, 0.15-0.35 s a run.
All return the plan as ground action strings "(name arg ...)".
"""

from __future__ import annotations

import importlib.util
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

from .errors import InputError
from .pddl import PddlFiles
from .sas import SasTask


class Outcome(str, Enum):
    SOLVED_OPTIMALLY = "solved-optimally"
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # proven: no plan exists
    NO_PLAN = "no-plan"  # an incomplete planner gave up
    TIMEOUT = "timeout"
    OUT_OF_MEMORY = "out-of-memory"
    ERROR = "error"


@dataclass(frozen=True)
class SearchConfig:
    """One planner process: which engine (both reached as unified-planning engines) and which search."""

    name: str
    engine: str  # "fast-downward" (up-fast-downward) or "symk" (up-symk: symbolic search on Fast Downward)
    search: str | None = None
    alias: str | None = None
    proves_optimal: bool = False  # optimal search (admissible A* or symbolic uniform-cost) on a unit-cost task
    iterated: bool = False  # reports ever better plans (plan files .1, .2, ...) until it stops
    # SymK's preprocessor first: it orders the variables along the causal graph (the order
    # SymK's own BDD variable ordering starts from) and, on tasks without axioms, adds h2
    # mutexes for the backward search and drops operators h2 proves useless.
    preprocess: bool = False
    # The form of pickplan's own grounding it reads on the sas route (pickplan.sas.joint_sas):
    # "axioms" for searches that handle derived variables well, "areas" or "flags" for the rest
    # (flags: 5-10x faster set-up, 10-20% slower expansions: for the many short searches of
    # pickplan.divisions and pickplan.split; docs/benchmarks.md, "Session 7").
    sas_collisions: str = "axioms"

    @property
    def label(self) -> str:
        search = (self.search or "--alias " + self.alias).replace(ARM_PDBS, "max over per-arm pattern databases")
        return f"{self.engine}: {'preprocessor, ' if self.preprocess else ''}{search}"

    def search_options(self, sas: SasTask | None = None) -> str | None:
        """The search string for this task: "{arm_pdbs}" stands for the maximum over the task's
        per-arm pattern databases (SasTask.arm_patterns), blind() where it has none (or where
        the task is not pickplan's grounding: the variable numbers are its own)."""
        if self.search is None or ARM_PDBS not in self.search:
            return self.search
        pdbs = [f"pdb(pattern=manual_pattern([{','.join(map(str, p))}]))" for p in (sas.arm_patterns if sas else ())]
        heuristic = "blind()" if not pdbs else pdbs[0] if len(pdbs) == 1 else f"max([{','.join(pdbs)}])"
        return self.search.replace(ARM_PDBS, heuristic)


ARM_PDBS = "{arm_pdbs}"


CONFIGS = {c.name: c for c in (
    SearchConfig("symk-bd", "symk", search="sym_bd(silent=true)", proves_optimal=True),
    SearchConfig("symk-bd-pre", "symk", search="sym_bd(silent=true)", proves_optimal=True, preprocess=True),
    SearchConfig("symk-bd-h2", "symk", search="sym_bd(silent=true)", proves_optimal=True, preprocess=True,
                 sas_collisions="areas"),
    SearchConfig("symk-fw", "symk", search="sym_fw(silent=true)", proves_optimal=True),
    SearchConfig("blind", "fast-downward", sas_collisions="areas", search="astar(blind())", proves_optimal=True),
    # Per arm, the steps its own parts still need (a pattern database over its variables): where
    # one arm's work is fixed or separate (a division's task, pickplan.divisions; the other arm around
    # a tour, pickplan.split.reference_around) it cuts blind A*'s expansions
    # 5-15x for 0.05-0.7 s of set-up (the published grid; the fine grid with three layers).
    SearchConfig("arm-pdbs", "fast-downward", sas_collisions="flags", search=f"astar({ARM_PDBS})",
                 proves_optimal=True),
    SearchConfig("ipdb", "fast-downward", sas_collisions="areas", search="astar(ipdb(max_time=10))", proves_optimal=True),
    SearchConfig("lmcut", "fast-downward", sas_collisions="areas", search="astar(lmcut())", proves_optimal=True),
    SearchConfig("ms", "fast-downward", proves_optimal=True, sas_collisions="areas", search=(
        "astar(merge_and_shrink(shrink_strategy=shrink_bisimulation(greedy=false),"
        "merge_strategy=merge_sccs(order_of_sccs=topological,merge_selector=score_based_filtering("
        "scoring_functions=[goal_relevance(),dfp(),total_order()])),"
        "label_reduction=exact(before_shrinking=true,before_merging=false),max_states=50000,"
        "threshold_before_merge=1))")),
    SearchConfig("cartesian", "fast-downward", proves_optimal=True, sas_collisions="areas",
                 search="astar(cegar(subtasks=[landmarks(),goals()],max_time=10))"),
    SearchConfig("lama-first", "fast-downward", alias="lama-first"),
    SearchConfig("lama", "fast-downward", alias="seq-sat-lama-2011", iterated=True),
    SearchConfig("gbfs-ff", "fast-downward", search="let(h,ff(),eager_greedy([h],preferred=[h]))"),
    SearchConfig("wastar2-ff", "fast-downward", search="let(h,ff(),eager_wastar([h],preferred=[h],w=2))"),
    SearchConfig("wastar3-ff", "fast-downward", search="let(h,ff(),eager_wastar([h],preferred=[h],w=3))"),
)}


@dataclass(frozen=True)
class PlannerConfig:
    """What a user picks with --planner: one or more CONFIGS run side by side (one per core).
    The first proof (optimal plan or proven unsolvable) wins and the others are killed;
    without a proof, the shortest plan found wins."""

    name: str
    description: str
    members: tuple[str, ...]

    @property
    def label(self) -> str:
        return " | ".join(CONFIGS[m].label for m in self.members)


PLANNERS = {p.name: p for p in (
    # On two arms (joint encoding, sas route) with at most 12 parts pickplan.pipeline.solve proves
    # the optimum over the divisions of the parts instead (pickplan.divisions): split's plan if it is
    # at the lower bound, else breadth-first searches over both arms' states in numpy.
    # Elsewhere SymK, whose time on one task swings 3x with the variable order its BDD
    # ordering starts from (docs/benchmarks.md): the two cores run two orders.
    PlannerConfig("optimal", "proves the least makespan: on two arms (up to 12 parts) split's plan if it is as "
                  "short as the lower bound, else breadth-first searches over the divisions of the parts between "
                  "the arms; otherwise "
                  "symbolic bidirectional search (SymK) from two variable orders side by side, the first proof "
                  "wins", ("symk-bd", "symk-bd-pre")),
    # optimal with Fast Downward's A* on each division's task in place of pickplan's own search
    # (pickplan.divisions_fd: the reference the tests hold pickplan.divisions to).
    PlannerConfig("optimal-fd", "proves the least makespan as optimal does, on two arms (up to 12 parts) with "
                  "Fast Downward's A* on per-arm pattern databases over the divisions of the parts (about "
                  "twice as slow; the reference); otherwise as optimal", ("symk-bd", "symk-bd-pre")),
    # optimal's SymK pair on every route, for a side-by-side comparison with the division searches.
    PlannerConfig("optimal-symk", "proves the least makespan: symbolic bidirectional search (SymK) from two "
                  "variable orders side by side, the first proof wins", ("symk-bd", "symk-bd-pre")),
    # Blind A* has no set-up cost (SymK's is 0.7 s a process) and wins on small tasks.
    PlannerConfig("optimal-small", "proves the least makespan: SymK and blind A* side by side, the first proof "
                  "wins (faster than optimal on small tasks)", ("symk-bd", "blind")),
    # On two arms (joint encoding) pickplan.pipeline.solve runs split or split batches first
    # (up to FAST_PROOF_PARTS parts then the division proof, for at most FAST_PROOF_S) and
    # comes here only where none of them finds a plan.
    PlannerConfig("fast", "a good plan quickly, no optimality guarantee: on two arms split (up to 10 parts; up "
                  "to 8, then at most 1 s of optimal's division searches) or batches of 8 parts solved by split; "
                  "LAMA's first plan otherwise and where those find none", ("lama-first",)),
    # On two arms (joint encoding) pickplan.pipeline.solve first runs fast's split (at most half
    # the time) and reports its plans as they come; then, up to 12 parts, the division searches as optimal
    # does (their better plans reported); beyond, LAMA and SymK race, and only plans shorter
    # than split's are reported.
    PlannerConfig("anytime", "prints and writes every better plan as it is found (on two arms fast's plans "
                  "first, then up to 12 parts those of optimal's division searches; otherwise LAMA's, iterated, "
                  "while SymK proves the optimum); stops at the proof or the time limit", ("lama", "symk-bd")),
)}


# Planners that solve several smaller tasks and combine the plans, run by pickplan.pipeline.solve
# (pickplan.batches, pickplan.split) rather than by run_planner; fast and anytime run split first
# on two arms.
COMPOSITE_PLANNERS = ("batched", "split")


def planner_config(name: str) -> PlannerConfig:
    """A user-facing planner, or any single configuration of CONFIGS (for benchmarks)."""
    if name in PLANNERS:
        return PLANNERS[name]
    if name in CONFIGS:
        return PlannerConfig(name, CONFIGS[name].label, (name,))
    raise InputError(f"--planner: unknown planner '{name}' (known: {', '.join(PLANNERS)})")


# https://www.fast-downward.org/ExitCodes
_EXIT_CODES = {
    0: Outcome.SOLVED, 1: Outcome.SOLVED, 2: Outcome.SOLVED, 3: Outcome.SOLVED,
    10: Outcome.UNSOLVABLE, 11: Outcome.UNSOLVABLE, 12: Outcome.NO_PLAN,
    13: Outcome.NO_PLAN,  # "provably unsolvable within the given bound" (A* with bound=, pickplan.divisions_fd)
    20: Outcome.OUT_OF_MEMORY, 22: Outcome.OUT_OF_MEMORY, 24: Outcome.OUT_OF_MEMORY,
    21: Outcome.TIMEOUT, 23: Outcome.TIMEOUT,
}


@dataclass
class SearchResult:
    outcome: Outcome
    actions: list[str] | None  # ground actions of the plan, in order; None without a plan
    engine: str
    config: str
    time_s: float
    stats: dict = field(default_factory=dict)  # ground_actions, translate_s (+ _cpu_s), search_s, peaks, expanded
    log: str = ""


ROUTES = ("sas", "files", "up")


PlanCallback = Callable[[list[str], str], None]  # (ground actions, name of the configuration that found them)


def run_planner(
    pddl: PddlFiles | None,
    planner: str = "optimal",
    time_limit: float | None = None,
    memory_limit_mb: int | None = None,
    via: str = "files",
    sas: dict[str, SasTask] | None = None,
    on_plan: PlanCallback | None = None,
    makespan: Callable[[list[str]], int] = len,
) -> SearchResult:
    """Solve the rendered task. via="sas" needs `sas`: pickplan's own grounding of it (pickplan.sas.joint_sas)
    in the form each member reads (SearchConfig.sas_collisions -> task); `pddl` is then not read (may be None).

    The planner's members run side by side (see PlannerConfig); `on_plan` is called in this
    process with every plan shorter than all before it, as soon as its file is complete.
    The memory limit is shared: each member gets an equal part of it. `makespan` ranks plans (the
    number of actions unless the caller knows better: idle steps are actions but no steps)."""
    if via not in ROUTES:
        raise InputError(f"via: unknown route '{via}' (known: {', '.join(ROUTES)})")
    config = planner_config(planner)
    start = time.perf_counter()
    members = [CONFIGS[m] for m in config.members]
    if via == "up":
        # UP's solve() blocks and returns one final plan, so the route runs the planner's first member alone
        if members[0].iterated:
            raise InputError(f"via: the up route returns only a final plan; --planner {planner} reports plans "
                             "as they are found: use --via sas or files")
        return _run_through_up(_up_engine(members[0], memory_limit_mb), pddl, members[0], time_limit)
    share = max(1, int(memory_limit_mb) // len(members)) if memory_limit_mb else None
    if via == "sas" and (sas is None or any(m.sas_collisions not in sas for m in members)):
        forms = ", ".join(sorted({m.sas_collisions for m in members}))
        raise InputError(f"via: the sas route needs the task grounded by pickplan.sas.joint_sas (forms: {forms})")
    with tempfile.TemporaryDirectory(prefix="pickplan-") as tmp:
        # one copy of each input for all members: they only read it
        if via == "sas":
            inputs = {m.name: [_write(Path(tmp) / f"task-{m.sas_collisions}.sas", sas[m.sas_collisions].text)]
                      for m in members}
        else:
            pddl_paths = [_write(Path(tmp) / "domain.pddl", pddl.domain), _write(Path(tmp) / "problem.pddl", pddl.problem)]
            inputs = {m.name: pddl_paths for m in members}
        runs: list[PlannerRun] = []
        try:  # started inside: if one member fails to start, the others are killed below
            for n, m in enumerate(members):
                runs.append(PlannerRun.start(m, inputs[m.name], Path(tmp) / f"{n}-{m.name}", share,
                                             sas[m.sas_collisions] if via == "sas" else None))
            return _race(runs, start, time_limit, on_plan, f"{'+'.join(m.name for m in members)} ({via})", makespan)
        finally:
            for run in runs:
                run.kill()


def _write(path: Path, text: str) -> Path:
    if not path.exists():
        path.write_text(text)
    return path


# The driver scripts the two packages bundle, found without importing the packages:
# importing them imports unified-planning, about 1.5 s per process.
_DRIVERS = {"fast-downward": ("up_fast_downward", "downward"), "symk": ("up_symk", "symk")}


def driver_command(config: SearchConfig, inputs: list[Path], plan_file: Path,
                   memory_limit_mb: int | None = None, sas: SasTask | None = None) -> list[str]:
    """The Fast Downward (or SymK) driver's command line for one configuration: PDDL domain and
    problem files (translator, then search), or a single SAS file (search alone). The driver's
    intermediate task goes next to the plan file instead of ./output.sas, so that runs sharing
    a working directory never clash. `sas`: the task in the SAS file, if pickplan grounded it
    (see SearchConfig.search_options)."""
    package, folder = _DRIVERS[config.engine]
    driver = Path(importlib.util.find_spec(package).submodule_search_locations[0]) / folder / "fast-downward.py"
    cmd = [sys.executable, str(driver), "--plan-file", str(plan_file),
           "--sas-file", str(plan_file.with_name("output.sas")), "--log-level", "info"]
    # components to run: SymK's driver runs only the search on a SAS file, and
    # translator + preprocessor + search on PDDL files, whatever the configuration
    if config.engine == "symk" and len(inputs) == 1 and config.preprocess:
        cmd += ["--preprocess", "--search"]
    elif config.engine == "symk" and len(inputs) > 1 and not config.preprocess:
        cmd += ["--translate", "--search"]
    if memory_limit_mb:
        cmd += ["--overall-memory-limit", f"{int(memory_limit_mb)}M"]
    if config.alias:
        cmd += ["--alias", config.alias]
    cmd += [str(p) for p in inputs]
    if search := config.search_options(sas):
        cmd += ["--search-options", "--search", search]
    return cmd


@dataclass(frozen=True)
class Command:
    """How to start one planner process."""

    argv: list[str]
    stdin: Path | None = None  # the SAS file, where the search binary runs without the driver
    memory_limit_mb: int | None = None  # set on the process itself, where no driver sets it

    def popen(self, log, folder: Path) -> subprocess.Popen:
        """Start it, its output to `log`, in its own process group (so that killing the group
        also ends a driver's children)."""
        limit = None if self.memory_limit_mb is None else int(self.memory_limit_mb) * 1024 * 1024
        hard = resource.getrlimit(resource.RLIMIT_AS)[1]
        if limit is not None and hard != resource.RLIM_INFINITY:
            limit = min(limit, hard)  # a process may not raise its hard limit

        with open(self.stdin) if self.stdin else nullcontext() as stdin:
            process = subprocess.Popen(self.argv, stdin=stdin, stdout=log, stderr=subprocess.STDOUT, cwd=folder,
                                       start_new_session=True)
        if limit:  # what the driver does for its search (RLIMIT_AS: FD reports running out, exit 22), set
            # from outside: a preexec_fn may deadlock the child where other threads run (an embedding program's may)
            try:
                resource.prlimit(process.pid, resource.RLIMIT_AS, (limit, limit))
            except ProcessLookupError:  # it has already ended
                pass
        return process


def planner_command(config: SearchConfig, inputs: list[Path], plan_file: Path,
                    memory_limit_mb: int | None = None, sas: SasTask | None = None) -> Command:
    """driver_command's process, or, for a plain search (no alias, no preprocessor) on a single
    SAS file, the engine's search binary itself, reading the file on its standard input as the
    driver would have it do: the same search, exit codes and plan file, without the driver."""
    search = config.search_options(sas)
    if len(inputs) > 1 or config.alias or config.preprocess or search is None:
        return Command(driver_command(config, inputs, plan_file, memory_limit_mb, sas))
    package, folder = _DRIVERS[config.engine]
    binary = Path(importlib.util.find_spec(package).submodule_search_locations[0]) / folder / "builds" / \
        "release" / "bin" / "downward"
    return Command([str(binary), "--search", search, "--internal-plan-file", str(plan_file)], inputs[0],
                   memory_limit_mb)


def _up_engine(config: SearchConfig, memory_limit_mb: int | None):
    """UP's Fast Downward or SymK engine, running the driver as driver_command() says."""
    if config.engine == "symk":
        from up_symk import SymKOptimalPDDLPlanner as Base
    else:
        from up_fast_downward.fast_downward import FastDownwardPDDLPlanner as Base

    class Engine(Base):
        def _get_cmd(self, domain_filename, problem_filename, plan_filename):
            return driver_command(config, [Path(domain_filename), Path(problem_filename)], Path(plan_filename),
                                  memory_limit_mb)

    return Engine()


@dataclass
class PlannerRun:
    """One planner process (a portfolio member, or one of pickplan.divisions' searches), its
    files and the plans it has reported so far."""

    config: SearchConfig
    process: subprocess.Popen
    folder: Path
    started: float
    plans_seen: int = 0
    retval: int | None = None
    sampled_peak_mb: float | None = None
    log_read: int = 0  # bytes of the log f_layer() and least_h() have read
    last_f_layer: int | None = None
    least_h_seen: int | None = None

    @classmethod
    def start(cls, config: SearchConfig, paths: list[Path], folder: Path, memory_limit_mb: int | None,
              sas: SasTask | None) -> "PlannerRun":
        folder.mkdir(parents=True)
        with open(folder / "log.txt", "w") as log:
            process = planner_command(config, paths, folder / "plan.txt", memory_limit_mb, sas).popen(log, folder)
        return cls(config, process, folder, time.perf_counter())

    def new_plans(self) -> list[list[str]]:
        """Plans whose files are complete (Fast Downward ends each with its cost line) and not yet reported.
        An iterated search writes plan.txt.1, plan.txt.2, ...; any other search plan.txt."""
        names = [f"plan.txt.{n}" for n in range(self.plans_seen + 1, 10_000)] if self.config.iterated else (
            ["plan.txt"] if self.plans_seen == 0 else [])
        found = []
        for name in names:
            path = self.folder / name
            if not path.exists() or "; cost =" not in (text := path.read_text()):
                break
            found.append([line.strip() for line in text.splitlines() if line.startswith("(")])
        self.plans_seen += len(found)
        return found

    def poll(self) -> bool:
        """True once the process has ended."""
        if self.retval is None:
            self._sample_peak()
            self.retval = self.process.poll()
        return self.retval is not None

    def peak_mb(self) -> float | None:
        """The process's peak (virtual) memory: what it reported at its end (Fast Downward and
        SymK do), else the last of poll()'s samples (a process that was killed reports none)."""
        reported = _stats(self.log()).get("search_peak_mb")
        return reported if reported is not None else self.sampled_peak_mb

    def _sample_peak(self) -> None:
        try:  # Linux; VmPeak only grows, so the last sample before the end is close
            status = Path(f"/proc/{self.process.pid}/status").read_text()
        except OSError:
            return
        if found := re.search(r"VmPeak:\s+(\d+) kB", status):
            self.sampled_peak_mb = int(found.group(1)) / 1024

    def outcome(self, has_plan: bool) -> Outcome:
        outcome = _EXIT_CODES.get(self.retval, Outcome.ERROR)
        if outcome == Outcome.NO_PLAN and self.config.proves_optimal:
            # SymK ends an exhausted (complete, unlimited) search with "stopped without finding a
            # solution", exit 12, where Fast Downward's A* says "provably unsolvable", exit 11; A*
            # with a bound says exit 13: nothing below the bound
            outcome = Outcome.UNSOLVABLE
        if outcome == Outcome.SOLVED and not has_plan:
            return Outcome.ERROR
        if outcome == Outcome.SOLVED and self.retval == 0 and self.config.proves_optimal:
            return Outcome.SOLVED_OPTIMALLY
        return outcome

    def log(self) -> str:
        return (self.folder / "log.txt").read_text(errors="replace")

    def f_layer(self) -> int | None:
        """The f-value A* last reached (Fast Downward prints "f = N" as it starts expanding each
        new f layer): every state below it has been expanded. None before the first."""
        self._read_progress()
        return self.last_f_layer

    def least_h(self) -> int | None:
        """The least heuristic value the search has met so far (Fast Downward prints each new
        best); None before the first."""
        self._read_progress()
        return self.least_h_seen

    def _read_progress(self) -> None:
        """Reads only the log's new complete lines (it is called often, on many runs)."""
        with open(self.folder / "log.txt", "rb") as log:
            log.seek(self.log_read)
            new = log.read()
        complete = new[:new.rfind(b"\n") + 1]
        self.log_read += len(complete)
        if layers := re.findall(rb"\] f = (\d+),", complete):
            self.last_f_layer = int(layers[-1])
        if values := re.findall(rb"New best heuristic value for [^:]*: (\d+)", complete):
            least = min(map(int, values))
            self.least_h_seen = least if self.least_h_seen is None else min(self.least_h_seen, least)

    def pause(self) -> None:
        """Stop the process where it is (SIGSTOP), keeping its memory; resume() goes on."""
        self._signal(signal.SIGSTOP)

    def resume(self) -> None:
        self._signal(signal.SIGCONT)

    def _signal(self, number: int) -> None:
        try:
            os.killpg(self.process.pid, number)
        except ProcessLookupError:
            pass

    def kill(self) -> None:
        if self.process.poll() is None:
            self._signal(signal.SIGKILL)
            self.process.wait()


# Failures, from the most to the least telling, when no member found a plan.
_FAILURE_ORDER = (Outcome.UNSOLVABLE, Outcome.OUT_OF_MEMORY, Outcome.NO_PLAN, Outcome.TIMEOUT, Outcome.ERROR)


def _race(runs: list[PlannerRun], start: float, time_limit: float | None, on_plan: PlanCallback | None,
          engine_name: str, makespan: Callable[[list[str]], int]) -> SearchResult:
    """Wait for the members: a proof (optimal plan or proven unsolvable) ends the race at once;
    otherwise every member runs to its end or the time limit, and the shortest plan wins."""
    best: list[str] | None = None
    best_run: PlannerRun | None = None
    outcomes: dict[str, Outcome] = {}
    timed_out = False
    while True:
        for run in runs:
            ended = run.poll()  # before reading plans, so that no plan written before the end is missed
            for actions in run.new_plans():
                if best is None or makespan(actions) < makespan(best):
                    best, best_run = actions, run
                    if on_plan is not None:
                        on_plan(actions, run.config.name)
            if ended and run.config.name not in outcomes:
                outcomes[run.config.name] = run.outcome(run.plans_seen > 0)
        proof = next((r for r in runs if outcomes.get(r.config.name) in (Outcome.SOLVED_OPTIMALLY, Outcome.UNSOLVABLE)),
                     None)
        if proof is not None or len(outcomes) == len(runs):
            break
        if time_limit is not None and time.perf_counter() - start > time_limit:
            timed_out = True
            break
        time.sleep(0.02)
    elapsed = time.perf_counter() - start
    for run in runs:
        run.kill()
    if proof is not None:
        # an optimal plan is no longer than any other, so `best` is one as well
        outcome, winner = outcomes[proof.config.name], proof
    elif best is not None:
        outcome, winner = Outcome.SOLVED, best_run
    else:
        found = [o for o in outcomes.values()] + ([Outcome.TIMEOUT] if timed_out else [])
        outcome = min(found, key=_FAILURE_ORDER.index)
        winner = next((r for r in runs if outcomes.get(r.config.name) == outcome), runs[0])
    log = winner.log()
    stats = _stats(log) | {"winner": winner.config.name}
    if len(runs) > 1:
        stats["members"] = {r.config.name: outcomes[r.config.name].value if r.config.name in outcomes else "stopped"
                            for r in runs}
    return SearchResult(outcome, best, engine_name, winner.config.label, elapsed, stats, log)


def _run_through_up(engine, pddl, config, time_limit) -> SearchResult:
    from unified_planning.engines import PlanGenerationResultStatus as Status

    problem = pddl.up_problem
    start = time.perf_counter()
    with engine:
        result = engine.solve(problem, timeout=time_limit)
    elapsed = time.perf_counter() - start
    mapping = {
        Status.SOLVED_SATISFICING: Outcome.SOLVED, Status.SOLVED_OPTIMALLY: Outcome.SOLVED_OPTIMALLY,
        Status.UNSOLVABLE_PROVEN: Outcome.UNSOLVABLE, Status.UNSOLVABLE_INCOMPLETELY: Outcome.NO_PLAN,
        Status.TIMEOUT: Outcome.TIMEOUT, Status.MEMOUT: Outcome.OUT_OF_MEMORY,
    }
    outcome = mapping.get(result.status, Outcome.ERROR)
    actions = None
    if result.plan is not None:
        actions = [
            "(" + " ".join([a.action.name, *(str(p) for p in a.actual_parameters)]) + ")" for a in result.plan.actions
        ]
    if outcome == Outcome.SOLVED and config.proves_optimal:
        # UP reports SOLVED_OPTIMALLY only for its own astar(lmcut()) engine; ours is an optimal
        # search on a unit-cost task, which is just as much a proof.
        outcome = Outcome.SOLVED_OPTIMALLY
    log = "".join(m.message for m in result.log_messages or [])
    stats = _stats(log) | {"winner": config.name}
    return SearchResult(outcome, actions, f"{config.engine} (unified-planning)", config.label, elapsed, stats, log)


_PATTERNS = {
    "ground_actions": (r"Translator operators: (\d+)", int),
    "search_s": (r"Search time: ([\d.]+)s", float),
    "expanded": (r"Expanded (\d+) state", int),
    "translator_peak_mb": (r"Translator peak memory: (\d+) KB", lambda kb: int(kb) / 1024),
    "search_peak_mb": (r"Peak memory: (\d+) KB", lambda kb: int(kb) / 1024),
}


def cores() -> int:
    """The CPUs this process may run on: how many searches pickplan runs side by side."""
    return len(os.sched_getaffinity(0))


def largest_peak(stats: list[dict]) -> dict:
    """{"search_peak_mb": the largest} over several searches' stats ({} if none reports one): the
    figure of a planner that runs searches one after another."""
    peaks = [s["search_peak_mb"] for s in stats if "search_peak_mb" in s]
    return {"search_peak_mb": max(peaks)} if peaks else {}


def _stats(log: str) -> dict:
    stats = {}
    for key, (pattern, convert) in _PATTERNS.items():
        found = re.findall(pattern, log)
        if found:
            stats[key] = convert(found[-1])
    # The translator's last "Done!" line (before the driver reports its exit code) is its total.
    translate_part = log.split("translate exit code")[0]
    done = re.findall(r"Done! \[([\d.]+)s CPU, ([\d.]+)s wall-clock\]", translate_part)
    if done and "translate exit code" in log:
        stats["translate_s"] = float(done[-1][1])
        stats["translate_cpu_s"] = float(done[-1][0])  # steadier than wall-clock on a shared machine
    return stats
