"""Starts a batch case's command (pickplan.batch.run): python -I -S launch.py PARENT_PID COMMAND...

Before it becomes the command (exec), it asks Linux to SIGKILL it when the thread that started it
ends (a parent-death signal, kept across exec): a batch that is killed takes its cases with it.
If that thread's process ended already, it does not start at all. Elsewhere (no prctl) the
command starts as it is. Standard library only, no site: it starts in milliseconds."""

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1

if __name__ == "__main__":
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != int(sys.argv[1]):  # (it ended before the signal was set)
            sys.exit(128 + signal.SIGKILL)
    os.execv(sys.argv[2], sys.argv[2:])
