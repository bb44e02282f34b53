"""The watchdog process (pickplan.planners.fast_downward.watchdog): run as a script by a Python
without site, so standard modules only, and few of them, to start quickly.

Its standard input carries records, each ending in a NUL byte: "+PATH" (a temporary folder is
made) and "-PATH" (removed). At end of file it kills every process whose environment holds
PICKPLAN_WATCHDOG=<its pid>, removes the folders still listed, and exits.
"""

import os
import signal
import time


def main() -> None:
    for number in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(number, signal.SIG_IGN)
    os.closerange(3, 1 << 16)  # what an embedding program let its children inherit is not ours to hold
    folders: set[bytes] = set()
    pending = b""
    while chunk := os.read(0, 1 << 16):
        *records, pending = (pending + chunk).split(b"\0")
        for record in records:
            (folders.add if record[:1] == b"+" else folders.discard)(record[1:])
    mark = f"PICKPLAN_WATCHDOG={os.getpid()}".encode()
    deadline = time.monotonic() + 2
    # Until none is left: a killed driver may finish starting a child (the fork it is in), and a
    # killed planner the file it is writing in a folder being removed.
    while (marked := _marked(mark)) and time.monotonic() < deadline:
        for pid in marked:
            _try(os.kill, pid, signal.SIGKILL)
        time.sleep(0.01)
    left = [os.fsdecode(folder) for folder in folders]
    while left and time.monotonic() < deadline:
        for folder in left:
            remove(folder)
        left = [folder for folder in left if os.path.lexists(folder)]
        time.sleep(0.01 if left else 0)


def _marked(mark: bytes) -> list[int]:
    """The live processes whose environment holds `mark` (a killed one's reads empty)."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/environ", "rb") as environ:
                    if mark in environ.read().split(b"\0"):
                        found.append(int(name))
            except OSError:  # ended, or another user's
                pass
    return found


def remove(path: str) -> None:
    """shutil.rmtree(path, ignore_errors=True) without shutil's imports (re among them), for
    pickplan's folders, which hold plain files and folders."""
    for folder, subfolders, files in os.walk(path, topdown=False):
        for name in files:
            _try(os.unlink, os.path.join(folder, name))
        for name in subfolders:
            _try(os.rmdir, os.path.join(folder, name))
    _try(os.rmdir, path)


def _try(call, *args) -> None:
    try:
        call(*args)
    except OSError:  # (already gone)
        pass


if __name__ == "__main__":
    main()
