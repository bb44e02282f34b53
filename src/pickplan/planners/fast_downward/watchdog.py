"""Planner processes and their temporary folders end with pickplan, however pickplan ends.

Fast Downward and SymK each run in a process group of their own (start_new_session), so that
pickplan can kill, pause and resume each with all its children (a driver is a Python process
that runs the translator, then the search). Nothing else ends them then: not a kill -9 of
pickplan, nor a signal to its process group. A parent-death signal would not do either: it
would reach a driver, not the search under it.

So the first planner or planner folder starts a watchdog (watchdog_process.py: a Python without
site, few standard modules, a process group of its own too) that reads a pipe whose write end
only pickplan holds (non-inheritable: no planner holds it). Every planner starts with
PICKPLAN_WATCHDOG=<the watchdog's pid> in its environment (environ()), which all its children
inherit; pickplan tells the watchdog each temporary folder as it makes it and as it removes it.
End of file on the pipe means pickplan has ended, by return, exception, signal or kill -9: the
watchdog kills every process that carries its mark (found in /proc: nothing a planner was
doing when pickplan ended escapes, not even one whose start an exception broke off) and
removes the folders still listed, then exits. It ignores SIGINT, SIGTERM and SIGHUP, which may
reach it with pickplan (a service manager stops every process of a unit) and would end it
first. A run that starts no planner starts no watchdog; one that does starts one more process,
beside its planners, and does not wait for it.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

MARK = "PICKPLAN_WATCHDOG"
_lock = threading.Lock()  # planners may start in several threads of an embedding program
_watchdog: tuple[int, int] | None = None  # its pid, the pipe's write end


def environ() -> dict[str, str]:
    """The environment a planner starts with: pickplan's, and the watchdog's mark."""
    return os.environ | {MARK: str(_started()[0])}


def mark() -> str:
    """The watchdog's mark, as env(1) takes it: NAME=VALUE."""
    return f"{MARK}={_started()[0]}"


@contextmanager
def temporary_folder(prefix: str) -> Iterator[str]:
    """A new private folder in the temporary directory, as tempfile.mkdtemp makes it, listed
    with the watchdog before it exists (so that no instant leaves it unlisted) and removed."""
    while True:
        path = os.path.join(tempfile.gettempdir(), prefix + os.urandom(6).hex())
        _send(b"+", path)
        try:
            os.mkdir(path, 0o700)
            break
        except FileExistsError:
            _send(b"-", path)
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
        _send(b"-", path)


def watch_folder(path: str | Path) -> None:
    """List a folder made elsewhere (UP's) with the watchdog; release_folder() once it is removed."""
    _send(b"+", str(path))


def release_folder(path: str | Path) -> None:
    _send(b"-", str(path))


def _send(kind: bytes, path: str) -> None:
    pipe = _started()[1]
    try:  # a record is far shorter than PIPE_BUF: written whole, never interleaved
        os.write(pipe, kind + os.fsencode(path) + b"\0")
    except OSError:  # the watchdog was killed: pickplan still removes its folders on the way out
        pass


def _started() -> tuple[int, int]:
    global _watchdog
    with _lock:
        if _watchdog is None:
            read, write = os.pipe()  # non-inheritable: planners started later never hold either end
            try:
                pid = os.posix_spawn(
                    sys.executable,
                    [sys.executable, "-I", "-S", str(Path(__file__).with_name("watchdog_process.py"))],
                    os.environ,
                    file_actions=[(os.POSIX_SPAWN_DUP2, read, 0), (os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0)],
                    setsid=True,
                )
            finally:
                os.close(read)
            _watchdog = pid, write
        return _watchdog


def _after_fork() -> None:
    """A forked child holds a copy of the write end, which would keep the parent's watchdog
    waiting until the child ends too: the child drops it and starts its own if it needs one."""
    global _lock, _watchdog
    _lock = threading.Lock()
    if _watchdog is not None:
        os.close(_watchdog[1])
        _watchdog = None


os.register_at_fork(after_in_child=_after_fork)
