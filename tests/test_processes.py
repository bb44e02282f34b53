"""Planner processes and temporary folders end with pickplan, however it ends: the real CLI on a
task that keeps Fast Downward and SymK busy for minutes, killed or signalled once they run.

The processes of a run are found by an environment variable set on the CLI alone (every child
inherits it), so that planners of other programs running at the same time are left out."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from test_published import ARMS
from test_published import PARTS as PUBLISHED_PARTS

# 14 parts in mode 4 on the published database, where SymK (optimal's portfolio) and LAMA beside SymK
# (anytime's, after fast's plan) each run for minutes; named as engines, as the registry would have the
# allocation proof prove it in pickplan's own process.
ENGINES = {"optimal": "symk:bd,symk:bd-pre", "anytime": "anytime-two-arms"}
PARTS = PUBLISHED_PARTS + [
    ((400, -350), (300, -450)),
    ((500, 150), (300, -50)),
    ((400, 150), (500, -150)),
    ((300, 450), (600, 150)),
]
SCENE = {
    "schema": "pickplan.scene/1",
    "database": {"kind": "published"},
    "mode": 4,
    "arms": ARMS,
    "pieces": [{"name": f"p{n}", "pick_mm": a, "place_mm": b} for n, (a, b) in enumerate(PARTS, 1)],
}
MARK = "PICKPLAN_TEST_RUN"
TIME_LIMIT_S = 60


class Run:
    """`pickplan solve` on SCENE, its temporary files in a folder of its own."""

    def __init__(self, folder: Path, planner: str, time_limit: float = TIME_LIMIT_S):
        self.tmp, self.out, self.token = folder / "tmp", folder / "out", uuid.uuid4().hex
        self.tmp.mkdir()
        scene = folder / "scene.json"
        scene.write_text(json.dumps(SCENE))
        argv = ["solve", str(scene), "-o", str(self.out), "--planner", planner, "--engine", ENGINES[planner]]
        argv += ["--time-limit", str(time_limit)]
        self.process = subprocess.Popen(
            [sys.executable, "-m", "pickplan.cli", *argv],
            env=os.environ | {"TMPDIR": str(self.tmp), MARK: self.token},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def processes(self) -> dict[int, list[str]]:
        """The live processes of this run (but the CLI itself): pid -> command line."""
        found = {}
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit() or int(entry.name) == self.process.pid:
                continue
            try:
                environ = (entry / "environ").read_bytes().split(b"\0")
                argv = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")
            except OSError:  # ended meanwhile, or not ours to read
                continue
            if f"{MARK}={self.token}".encode() in environ:
                found[int(entry.name)] = argv
        return found

    def planners(self) -> dict[int, list[str]]:
        return {pid: argv for pid, argv in self.processes().items() if any("downward" in a for a in argv)}

    def leftover_folders(self) -> list[str]:
        return sorted(p.name for p in self.tmp.glob("pickplan-*"))

    def end(self) -> None:
        """Whatever the test left running (only where it fails)."""
        self.process.kill()
        self.process.communicate()
        for pid in self.processes():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def until(condition, seconds: float):
    deadline = time.monotonic() + seconds
    while not (found := condition()) and time.monotonic() < deadline:
        time.sleep(0.05)
    return found


@pytest.fixture
def run(tmp_path):
    runs = []

    def start(planner: str, **options) -> Run:
        runs.append(Run(tmp_path, planner, **options))
        assert until(runs[-1].planners, 30), "no planner started"
        return runs[-1]

    yield start
    for r in runs:
        r.end()


def test_kill_9_ends_the_planners_and_removes_their_folders(run):
    r = run("anytime")
    r.process.kill()
    assert r.process.wait(5) == -signal.SIGKILL
    assert until(lambda: not r.processes(), 5), f"still running: {r.processes()}"
    assert r.leftover_folders() == []


@pytest.mark.parametrize(
    "planner, number",
    [("anytime", signal.SIGINT), ("optimal", signal.SIGTERM), ("optimal", signal.SIGHUP)],
)
def test_a_signal_ends_the_run_with_one_line(run, planner, number):
    r = run(planner)
    if planner == "anytime":  # fast's plan is written before the portfolio starts
        kept = json.loads((r.out / "plan.json").read_text())["makespan"]
    r.process.send_signal(number)
    _, stderr = r.process.communicate(timeout=10)
    assert r.process.returncode == 128 + number
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith(f"pickplan: stopped by {signal.Signals(number).name}")
    if planner == "anytime":
        assert f"{r.out / 'plan.json'} keeps the best plan so far, makespan {kept} steps" in last
    else:
        assert last.endswith("nothing written")
        assert not (r.out / "plan.json").exists()
    assert not r.processes(), f"still running: {r.processes()}"
    assert r.leftover_folders() == []


def test_planners_carry_their_own_time_limit_a_little_above_pickplans(run):
    r = run("anytime", time_limit=20)

    def limits() -> dict[str, float]:
        found = {}
        for pid, argv in r.planners().items():
            if "--overall-time-limit" in argv:  # LAMA's driver
                found["driver"] = float(argv[argv.index("--overall-time-limit") + 1].removesuffix("s"))
            elif argv[0].endswith("/downward") and "sym_bd(silent=true)" in argv:  # SymK's search, no driver
                soft = next(line for line in Path(f"/proc/{pid}/limits").read_text().splitlines() if "Max cpu" in line)
                if soft.split()[3] != "unlimited":  # (set just after the start)
                    found["search"] = float(soft.split()[3])
        return found if len(found) == 2 else {}

    found = until(limits, 10)
    assert found and all(20 < limit <= 30 for limit in found.values()), found
