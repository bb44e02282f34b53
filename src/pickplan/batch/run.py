"""One case, run where a worker runs it: its command in a process of its own (a process group of its
own, so that the case with every child it starts can be stopped at once), its output in a
temporary folder, its limits kept, its wall time and peak memory measured; the result and the
files it wrote come back to the batch, which records them.

Limits: `pickplan solve` keeps --time-limit and --memory-limit itself (docs/reliability.md) and
says so in its summary (timeout, out-of-memory). A case still running KILL_AFTER_S after its
time limit (a stage that cannot be stopped, a database build, which takes no limit) is stopped
here: SIGTERM, on which pickplan ends its planners and removes its folders, then SIGKILL.

A case ends with the worker that runs it: its process gets SIGKILL when that thread of the
worker ends (a parent-death signal, set by LAUNCHER before the command starts; Linux), and
pickplan's own watchdog then ends its planners. Peak memory is the largest resident set of the
case's process and of every child it waited for (the planners), from wait4()."""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pickplan.batch.cases import Case
from pickplan.planners.fast_downward.watchdog import temporary_folder

KILL_AFTER_S = 5.0  # past the case's time limit; pickplan itself ends within a second of it
END_S = 5.0  # from SIGTERM to SIGKILL: what pickplan takes to end its planners and remove its folders
POLL_S = 0.5  # how often a running case looks whether the batch was stopped
LAUNCHER = Path(__file__).with_name("launch.py")
ERROR_CHARS = 300
KEPT = ("plan.json", "db.npz")  # of a case's files, the ones recorded with its result


class Abandoned(Exception):
    """The batch was stopped while the case ran: the case was ended and nothing is recorded."""


@dataclass
class Finished:
    """What a case came to: its row of the table (results.COLUMNS) and the files it wrote."""

    case: Case
    row: dict
    files: dict[str, bytes] = field(default_factory=dict)

    def said(self) -> str:
        """One line: the case, how it ended, its makespan and lower bound, time, memory, error."""
        r = self.row
        line = f"{r['scene']} {r['planner'] or 'build'}{' ' + r['engine'] if r['engine'] else ''}: {r['status']}"
        line += "" if r["makespan"] is None else f", makespan {r['makespan']} (lower bound {r['lower_bound']})"
        line += f", {r['time_s']:.1f} s" + ("" if r["peak_mb"] is None else f", {r['peak_mb']:.0f} MB")
        return line + (f": {r['error']}" if r["error"] else "")


def run_case(case: Case, stopped: Callable[[], bool] = lambda: False) -> Finished:
    """Run the case to its end (Abandoned if `stopped()` turns true first). A case that fails in
    any way is a Finished too, whose row says how."""
    started = time.perf_counter()
    try:
        with temporary_folder("pickplan-batch-") as folder:
            out = Path(folder) / "out"
            code, usage, over = _run(case.command(out), Path(folder), case.time_limit_s, stopped)
            elapsed = time.perf_counter() - started
            summary, last_error = _summary(Path(folder) / "stdout"), _last_line(Path(folder) / "stderr")
            files = {name: (out / name).read_bytes() for name in KEPT if (out / name).is_file()}
    except Abandoned:
        raise
    except Exception as exc:  # (the case could not start: recorded, the batch goes on)
        return failed(case, f"{type(exc).__name__}: {exc}", time.perf_counter() - started)
    status, error = _status(case, code, summary, last_error, over)
    row = _row(case, status, summary, error, elapsed, usage.ru_maxrss / 1024 if usage else None, code)
    return Finished(case, row, files)


def failed(case: Case, error: str, time_s: float = 0.0) -> Finished:
    """A case that came to no status of its own: an error, and why."""
    return Finished(case, _row(case, "error", {}, error[:ERROR_CHARS], time_s))


def _run(command: list[str], folder: Path, time_limit_s: float | None, stopped) -> tuple[int, object, bool]:
    """Run the command with its output in folder/stdout and folder/stderr: its exit status (as
    subprocess's returncode: -N for signal N), its resource usage, and whether it was stopped
    for running past its time limit."""
    deadline = None if time_limit_s is None else time.monotonic() + time_limit_s + KILL_AFTER_S
    with open(folder / "stdout", "wb") as stdout, open(folder / "stderr", "wb") as stderr:
        pid = os.posix_spawn(
            command[0],
            [command[0], "-I", "-S", str(LAUNCHER), str(os.getpid()), *command],
            os.environ,
            file_actions=[
                (os.POSIX_SPAWN_OPEN, 0, os.devnull, os.O_RDONLY, 0),
                (os.POSIX_SPAWN_DUP2, stdout.fileno(), 1),
                (os.POSIX_SPAWN_DUP2, stderr.fileno(), 2),
            ],
            setsid=True,
        )
    try:
        while True:
            remaining = POLL_S if deadline is None else min(POLL_S, deadline - time.monotonic())
            if (ended := _wait(pid, max(remaining, 0.0))) is not None:
                return (*ended, False)
            if stopped():
                _end(pid)
                raise Abandoned
            if deadline is not None and time.monotonic() >= deadline:
                return (*_end(pid), True)
    except BaseException:
        _end(pid)  # (a no-op once it was reaped)
        raise


def _wait(pid: int, timeout: float):
    """The exit status and resource usage of the process once it ended, or None if it is still
    running after `timeout` seconds (woken by its end where the system tells it: a pidfd)."""
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):  # (not Linux 5.3 or later: look again after the timeout)
        fd = None
    try:
        if fd is not None:
            select.select([fd], [], [], timeout)
        got, status, usage = os.wait4(pid, os.WNOHANG)
        if not got and fd is None:
            time.sleep(timeout)
            got, status, usage = os.wait4(pid, os.WNOHANG)
    except ChildProcessError:  # (reaped already)
        return None
    finally:
        if fd is not None:
            os.close(fd)
    return (os.waitstatus_to_exitcode(status), usage) if got else None


def _end(pid: int) -> tuple[int, object]:
    """Stop the case's process group (SIGTERM, then SIGKILL after END_S) and reap it."""
    for number, wait_s in ((signal.SIGTERM, END_S), (signal.SIGKILL, None)):
        try:
            os.killpg(pid, number)
        except (ProcessLookupError, PermissionError):
            pass
        if wait_s is not None:
            if (ended := _wait(pid, wait_s)) is not None:
                return ended
    try:
        _, status, usage = os.wait4(pid, 0)
    except ChildProcessError:
        return -signal.SIGKILL, None
    return os.waitstatus_to_exitcode(status), usage


def _summary(stdout: Path) -> dict:
    """The command's --json summary: the last line of its output that is a JSON object."""
    for line in reversed(stdout.read_text(errors="replace").splitlines()):
        try:
            data = json.loads(line)
        except ValueError:
            continue
        if isinstance(data, dict):
            return data
    return {}


def _last_line(stderr: Path) -> str:
    lines = [line.strip() for line in stderr.read_text(errors="replace").splitlines() if line.strip()]
    return lines[-1][:ERROR_CHARS] if lines else ""


def _status(case: Case, code: int, summary: dict, last_error: str, over: bool) -> tuple[str, str]:
    """The case's status and its one-line error ('' where none)."""
    if over:
        return "timeout", f"still running {KILL_AFTER_S:g} s after the time limit of {case.time_limit_s:g} s: stopped"
    if "outcome" in summary:
        return summary["outcome"], ""
    if case.kind == "build" and summary.get("ok"):
        return "built", ""
    if "error" in summary:
        return ("bad-input" if code == 2 else "error"), summary["error"][:ERROR_CHARS]
    if code < 0:
        return "error", f"killed by {signal.Signals(-code).name}" + (f" ({last_error})" if last_error else "")
    return "error", f"exit code {code}" + (f": {last_error}" if last_error else "")


def _row(case: Case, status: str, summary: dict, error: str, time_s: float, peak_mb=None, code=None) -> dict:
    """The case's row of the table (results.COLUMNS)."""
    return {
        "case": case.id,
        "kind": case.kind,
        "scene": case.source,
        "planner": case.planner,
        "engine": case.engine,
        "status": status,
        "makespan": summary.get("makespan"),
        "lower_bound": summary.get("lower_bound"),
        "optimum": case.optimum,
        "proven": summary.get("optimal"),
        "time_s": round(time_s, 3),
        "peak_mb": None if peak_mb is None else round(peak_mb, 1),
        "error": error,
        "ran": summary.get("engine", ""),
        "exit_code": code,
        "time_limit_s": case.time_limit_s,
        "memory_limit_mb": case.memory_limit_mb,
        "via": case.via if case.kind == "solve" else "",
        "encoding": summary.get("encoding", ""),
        "host": socket.gethostname(),
        "sha256": case.sha256,
    }
