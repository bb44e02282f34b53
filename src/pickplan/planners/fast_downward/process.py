"""Run Fast Downward (the build bundled with up-fast-downward) and SymK (up-symk, a
Fast Downward fork with symbolic search) on a rendered task.

A Fast Downward engine (--engine fd:NAME,symk:NAME) is one or more search configurations
(configs.CONFIGS, data) that run side by side as separate processes, one per core: the first
proof wins, the others are killed (SearchConfig; portfolio.run_planner). Three routes (--via),
the same searches:
- "sas": pickplan's own grounding of the task (pickplan.encodings.sas) goes straight to
  Fast Downward's search; the translator, tens of seconds in modes 3-4, is
  skipped. Only for the "joint" encoding.
- "files": the driver runs the translator and search on the files pickplan
  rendered. This skips UP's PDDL parse/write round trip, which costs seconds on
  large tasks.
- "up": the UP Problem (parsed from the rendered text) is solved by UP's Fast
  Downward or SymK engine's solve(), as a researcher would with OneshotPlanner
  (the engine's first configuration only: solve() blocks).
The sas and files routes run the drivers bundled with up-fast-downward and up-symk
directly (driver_command) and never import unified-planning, which costs 1.5 s; a
plain search on a SAS file skips the driver too and runs the search binary
(planner_command): the driver is a Python process of its own, 0.15-0.35 s a run.
All return the plan as ground action strings "(name arg ...)".

Every planner process ends with pickplan (watchdog), and within its own time limit a little
above pickplan's (backstop_s).
"""

from __future__ import annotations

import importlib.util
import math
import os
import re
import resource
import signal
import subprocess
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

from pickplan.encodings.sas import SasTask
from pickplan.planners.fast_downward import watchdog
from pickplan.planners.fast_downward.configs import SearchConfig
from pickplan.planners.outcome import COUNTS, Outcome, search_entry

# https://www.fast-downward.org/ExitCodes
_EXIT_CODES = {
    0: Outcome.SOLVED,
    1: Outcome.SOLVED,
    2: Outcome.SOLVED,
    3: Outcome.SOLVED,
    10: Outcome.UNSOLVABLE,
    11: Outcome.UNSOLVABLE,
    12: Outcome.NO_PLAN,
    13: Outcome.NO_PLAN,  # "provably unsolvable within the given bound" (A* with bound=, allocation-fd)
    20: Outcome.OUT_OF_MEMORY,
    22: Outcome.OUT_OF_MEMORY,
    24: Outcome.OUT_OF_MEMORY,
    21: Outcome.TIMEOUT,
    23: Outcome.TIMEOUT,
}


# Seconds of CPU time a planner is given above pickplan's time limit: pickplan ends it at the
# limit, the watchdog when pickplan ends; this, should both fail (the watchdog killed as well).
# CPU time, as the driver and RLIMIT_CPU count it: a single-threaded planner's is at most its
# wall-clock time, so this never comes before pickplan's limit.
BACKSTOP_S = 5


def backstop_s(time_limit: float | None) -> int | None:
    """The planner's own time limit for pickplan's `time_limit` (seconds, None: none)."""
    return None if time_limit is None else math.ceil(max(time_limit, 0)) + BACKSTOP_S


def write_input(path: Path, text: str) -> Path:
    if not path.exists():
        path.write_text(text)
    return path


# The driver scripts the two packages bundle, found without importing the packages:
# importing them imports unified-planning, about 1.5 s per process.
_DRIVERS = {"fast-downward": ("up_fast_downward", "downward"), "symk": ("up_symk", "symk")}


def driver_command(
    config: SearchConfig,
    inputs: list[Path],
    plan_file: Path,
    memory_limit_mb: int | None = None,
    sas: SasTask | None = None,
    time_limit: float | None = None,
) -> list[str]:
    """The Fast Downward (or SymK) driver's command line for one configuration: PDDL domain and
    problem files (translator, then search), or a single SAS file (search alone). The driver's
    intermediate task goes next to the plan file instead of ./output.sas, so that runs sharing
    a working directory never clash. `sas`: the task in the SAS file, if pickplan grounded it
    (see SearchConfig.search_options). `time_limit`: pickplan's, in seconds (see backstop_s)."""
    package, folder = _DRIVERS[config.engine]
    driver = Path(importlib.util.find_spec(package).submodule_search_locations[0]) / folder / "fast-downward.py"
    cmd = [
        sys.executable,
        str(driver),
        "--plan-file",
        str(plan_file),
        "--sas-file",
        str(plan_file.with_name("output.sas")),
        "--log-level",
        "info",
    ]
    # components to run: SymK's driver runs only the search on a SAS file, and
    # translator + preprocessor + search on PDDL files, whatever the configuration
    if config.engine == "symk" and len(inputs) == 1 and config.preprocess:
        cmd += ["--preprocess", "--search"]
    elif config.engine == "symk" and len(inputs) > 1 and not config.preprocess:
        cmd += ["--translate", "--search"]
    if memory_limit_mb:
        cmd += ["--overall-memory-limit", f"{int(memory_limit_mb)}M"]
    if time_limit is not None:
        cmd += ["--overall-time-limit", f"{backstop_s(time_limit)}s"]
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
    cpu_limit_s: int | None = None  # likewise

    def popen(self, log, folder: Path) -> subprocess.Popen:
        """Start it, its output to `log`, in its own process group (so that killing the group
        also ends a driver's children), marked for the watchdog."""
        limit = None if self.memory_limit_mb is None else int(self.memory_limit_mb) * 1024 * 1024
        hard = resource.getrlimit(resource.RLIMIT_AS)[1]
        if limit is not None and hard != resource.RLIM_INFINITY:
            limit = min(limit, hard)  # a process may not raise its hard limit

        with open(self.stdin) if self.stdin else nullcontext() as stdin:
            process = subprocess.Popen(
                self.argv,
                stdin=stdin,
                stdout=log,
                stderr=subprocess.STDOUT,
                cwd=folder,
                env=watchdog.environ(),
                start_new_session=True,
            )
        # What the driver does for its search (RLIMIT_AS: FD reports running out, exit 22; RLIMIT_CPU, a
        # second of grace to the hard limit: out of time, exit 23), set from outside: a preexec_fn may
        # deadlock the child where other threads run (an embedding program's may).
        try:
            if limit:
                resource.prlimit(process.pid, resource.RLIMIT_AS, (limit, limit))
            if self.cpu_limit_s is not None:
                resource.prlimit(process.pid, resource.RLIMIT_CPU, (self.cpu_limit_s, self.cpu_limit_s + 1))
        except ProcessLookupError:  # it has already ended
            pass
        return process


def planner_command(
    config: SearchConfig,
    inputs: list[Path],
    plan_file: Path,
    memory_limit_mb: int | None = None,
    sas: SasTask | None = None,
    time_limit: float | None = None,
) -> Command:
    """driver_command's process, or, for a plain search (no alias, no preprocessor) on a single
    SAS file, the engine's search binary itself, reading the file on its standard input as the
    driver would have it do: the same search, exit codes and plan file, without the driver."""
    search = config.search_options(sas)
    if len(inputs) > 1 or config.alias or config.preprocess or search is None:
        return Command(driver_command(config, inputs, plan_file, memory_limit_mb, sas, time_limit))
    package, folder = _DRIVERS[config.engine]
    binary = (
        Path(importlib.util.find_spec(package).submodule_search_locations[0])
        / folder
        / "builds"
        / "release"
        / "bin"
        / "downward"
    )
    return Command(
        [str(binary), "--search", search, "--internal-plan-file", str(plan_file)],
        inputs[0],
        memory_limit_mb,
        backstop_s(time_limit),
    )


@dataclass
class PlannerRun:
    """One planner process (a portfolio member, or one of allocation-fd's searches), its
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
    def start(
        cls,
        config: SearchConfig,
        paths: list[Path],
        folder: Path,
        memory_limit_mb: int | None,
        sas: SasTask | None,
        time_limit: float | None = None,
    ) -> PlannerRun:
        """Start it in `folder` (a new folder inside one made by watchdog.temporary_folder).
        `time_limit`: pickplan's for it, in seconds (see backstop_s)."""
        folder.mkdir(parents=True)
        command = planner_command(config, paths, folder / "plan.txt", memory_limit_mb, sas, time_limit)
        with open(folder / "log.txt", "w") as log:
            process = command.popen(log, folder)
        return cls(config, process, folder, time.perf_counter())

    def new_plans(self) -> list[list[str]]:
        """Plans whose files are complete (Fast Downward ends each with its cost line) and not yet reported.
        An iterated search writes plan.txt.1, plan.txt.2, ...; any other search plan.txt."""
        names = (
            [f"plan.txt.{n}" for n in range(self.plans_seen + 1, 10_000)]
            if self.config.iterated
            else (["plan.txt"] if self.plans_seen == 0 else [])
        )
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
        reported = log_stats(self.log()).get("search_peak_mb")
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
        complete = new[: new.rfind(b"\n") + 1]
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


_PATTERNS = {
    "ground_actions": (r"Translator operators: (\d+)", int),
    "search_s": (r"Search time: ([\d.]+)s", float),
    "expanded": (r"Expanded (\d+) state", int),  # (an iterated search's last line: the total)
    "generated": (r"Generated (\d+) state", int),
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


def log_stats(log: str) -> dict:
    """The counts a Fast Downward or SymK log reports: ground_actions (the translator's operators),
    expanded and generated (explicit-state searches; SymK's symbolic ones expand sets of states and
    count none), search_s, peaks, translate_s."""
    stats = {}
    for key, (pattern, convert) in _PATTERNS.items():
        found = re.findall(pattern, log)
        if found:
            stats[key] = convert(found[-1])
    if "expanded" not in stats and (progress := re.findall(r", (\d+) expanded", log)):
        stats["expanded"] = int(progress[-1])  # a search stopped before its end: its last progress line
    # The translator's last "Done!" line (before the driver reports its exit code) is its total.
    translate_part = log.split("translate exit code")[0]
    done = re.findall(r"Done! \[([\d.]+)s CPU, ([\d.]+)s wall-clock\]", translate_part)
    if done and "translate exit code" in log:
        stats["translate_s"] = float(done[-1][1])
        stats["translate_cpu_s"] = float(done[-1][0])  # steadier than wall-clock on a shared machine
    return stats


def with_search(stats: dict, search: str) -> dict:
    """stats with its one search's entry (stats["searches"]) made from its counts (COUNTS)."""
    return stats | {"searches": [search_entry(search, **{k: stats[k] for k in COUNTS if k in stats})]}
