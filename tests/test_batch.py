"""pickplan batch: real solves of small scenes, each case a pickplan process; one table; resumed
batches skip the cases recorded; limits, bad scenes and stops recorded or kept to; the same table
from a Dask cluster of worker processes as from the local pool."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import yaml
from conftest import REPO, open_scene
from test_processes import SCENE as BUSY_SCENE

import pickplan
from pickplan.batch import batch as batch_module
from pickplan.batch import build_cases, find_cases, recorded, run_batch
from pickplan.batch.run import KILL_AFTER_S
from pickplan.cli import main
from pickplan.database.computed import open_database
from pickplan.errors import InputError

EXAMPLES = REPO / "examples"
MARK = "PICKPLAN_TEST_BATCH"  # set on a batch alone, inherited by every process it starts
# What differs from one run of the same cases to the next: where and how fast they ran.
MEASURED = ("time_s", "peak_mb", "host")


def table(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def same_results(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in MEASURED} for row in rows]


def bad_scene(folder: Path) -> Path:
    """A scene file with a mode that does not exist."""
    data = yaml.safe_load((EXAMPLES / "yumi_2parts_published_db.yaml").read_text())
    path = folder / "bad.yaml"
    path.write_text(yaml.safe_dump({**data, "mode": 9}))
    return path


def small_scenes(folder: Path, n: int) -> list[Path]:
    """n scenes on a small open grid, each of its own parts (solved in well under a second)."""
    pieces = [[((0, 1), (1, 2))], [((1, 1), (0, 2))], [((0, 1), (1, 1)), ((1, 2), (0, 2))]]
    return [open_scene(folder / f"s{k}", pieces[k % len(pieces)], name=f"s{k}.yaml") for k in range(n)]


def marked_processes(token: str) -> dict[int, list[str]]:
    """The live processes that carry MARK=token in their environment: pid -> command line (but
    this one, and the watchdog of the folders it makes, which ends with it)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / "environ").read_bytes().split(b"\0")
            argv = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")
        except OSError:
            continue
        if f"{MARK}={token}".encode() in environ and not any(a.endswith("watchdog_process.py") for a in argv):
            found[int(entry.name)] = argv
    return found


def until(condition, seconds: float):
    deadline = time.monotonic() + seconds
    while not (found := condition()) and time.monotonic() < deadline:
        time.sleep(0.05)
    return found


def test_scenes_solve_into_one_table_and_a_bad_scene_is_recorded_while_the_others_run(tmp_path, capsys):
    scenes = [EXAMPLES / "yumi_2parts_published_db.yaml", EXAMPLES / "ur5e_pair_3parts.yaml"]
    bad = bad_scene(tmp_path)
    out = tmp_path / "results"
    assert main(["batch", *map(str, scenes), str(bad), "--planner", "optimal", "-o", str(out), "--jobs", "2"]) == 0
    said = capsys.readouterr()
    assert said.out.strip().startswith("3 cases: 2 solved-optimally, 1 bad-input; wrote results.csv")
    assert len(said.err.splitlines()) == 3  # a line per case as it finished

    rows = {Path(r["scene"]).name: r for r in table(out)}
    assert rows["bad.yaml"]["status"] == "bad-input" and rows["bad.yaml"]["exit_code"] == "2"
    assert rows["bad.yaml"]["error"].startswith(f"{bad}: mode:") and "\n" not in rows["bad.yaml"]["error"]
    for scene in scenes:
        row, solution = rows[scene.name], pickplan.solve(scene, planner="optimal")
        assert row["status"] == "solved-optimally" and row["proven"] == "True"
        assert int(row["makespan"]) == solution.plan.makespan
        assert int(row["lower_bound"]) == solution.plan.lower_bound
        assert float(row["time_s"]) > 0 and float(row["peak_mb"]) > 10  # (a Python process with numpy)
        plan = pickplan.load_plan(out / "cases" / row["case"] / "plan.json")
        loaded = pickplan.load_scene(scene)
        pickplan.check(plan, loaded, pickplan.load_database(loaded.database))
    assert not (out / "cases" / rows["bad.yaml"]["case"] / "plan.json").exists()

    listed = json.loads((out / "results.json").read_text())
    assert listed["schema"] == "pickplan.batch/1"
    assert [{k: "" if v is None else str(v) for k, v in r.items()} for r in listed["cases"]] == table(out)
    assert (out / "summary.png").read_bytes().startswith(b"\x89PNG")


def test_a_second_run_skips_the_recorded_cases_and_runs_the_changed_and_the_unfinished(tmp_path):
    scenes = small_scenes(tmp_path, 3)
    out = tmp_path / "results"
    ran: list[str] = []

    def batch() -> list[str]:
        ran.clear()
        report = run_batch(find_cases(scenes), out, jobs=2, on_result=lambda done: ran.append(done.row["scene"]))
        assert report.cases == 3 and report.skipped == 3 - len(ran)
        return sorted(Path(s).name for s in ran)

    assert batch() == ["s0.yaml", "s1.yaml", "s2.yaml"]
    first = table(out)
    assert [r["status"] for r in first] == ["solved-optimally"] * 3
    assert batch() == [] and table(out) == first

    changed = yaml.safe_load(scenes[0].read_text())
    changed["pieces"][0]["place_mm"] = changed["pieces"][0]["pick_mm"][::-1]
    scenes[0].write_text(yaml.safe_dump(changed))
    unfinished = next(r["case"] for r in first if r["scene"].endswith("s2.yaml"))
    (out / "cases" / unfinished / "result.json").unlink()  # (as a batch stopped under way leaves a case)
    assert batch() == ["s0.yaml", "s2.yaml"]  # the changed scene, and the case without a result
    assert len(table(out)) == 3


def busy_scene(folder: Path) -> Path:
    """14 parts in mode 4, where SymK searches for minutes."""
    path = folder / "busy.json"
    path.write_text(json.dumps(BUSY_SCENE))
    return path


def test_a_time_limit_hit_is_recorded(tmp_path):
    cases = find_cases([busy_scene(tmp_path)], engine="symk:bd", time_limit_s=2)
    report = run_batch(cases, tmp_path / "results")
    [row] = table(tmp_path / "results")
    assert report.statuses == {"timeout": 1}
    assert (row["status"], row["makespan"], row["exit_code"], row["error"]) == ("timeout", "", "4", "")


def test_a_memory_limit_hit_is_recorded(tmp_path):
    run_batch(find_cases([EXAMPLES / "published_10parts.yaml"], memory_limit_mb=50), tmp_path / "results")
    [row] = table(tmp_path / "results")
    assert (row["status"], row["makespan"], row["memory_limit_mb"]) == ("out-of-memory", "", "50")


def test_a_case_still_running_past_its_time_limit_is_stopped_with_every_process_it_started(tmp_path, monkeypatch):
    """A database build keeps no limit of its own: the batch stops it KILL_AFTER_S after the limit.
    The cell is yumi_fine on a grid of four times its waypoints (25 mm apart), whose build takes
    far longer than the limit and KILL_AFTER_S together."""
    token = uuid.uuid4().hex
    monkeypatch.setenv(MARK, token)
    cell = yaml.safe_load((REPO / "src/pickplan/robots/yumi_fine.cell.yaml").read_text())
    cell["name"] = "yumi_dense"
    cell["grid"] |= {"x_mm": {"start": 175, "step": 25, "count": 20}, "y_mm": {"start": -475, "step": 25, "count": 40}}
    dense = tmp_path / "yumi_dense.cell.yaml"
    dense.write_text(yaml.safe_dump(cell, sort_keys=False))
    report = run_batch(build_cases([str(dense)], time_limit_s=1), tmp_path / "results")
    [row] = table(tmp_path / "results")
    assert report.statuses == {"timeout": 1} and row["kind"] == "build"
    assert row["error"] == f"still running {KILL_AFTER_S:g} s after the time limit of 1 s: stopped"
    assert until(lambda: not marked_processes(token), 10), marked_processes(token)


def test_database_builds_in_batch(tmp_path):
    cell = tmp_path / "broken.cell.yaml"
    cell.write_text("schema: pickplan.cell/1\nrobots: 3\n")
    out = tmp_path / "results"
    assert run_batch(build_cases(["ur5e_pair", str(cell)]), out).statuses == {"built": 1, "bad-input": 1}
    rows = {r["scene"]: r for r in table(out)}
    assert rows[str(cell)]["error"].startswith(str(cell))
    built = open_database(str(out / "cases" / rows["ur5e_pair"]["case"] / "db.npz"))
    assert set(built.arms) == {"west", "east"}


def test_a_folder_is_searched_for_scenes_and_a_benchmark_set_by_its_manifest(tmp_path):
    folder = tmp_path / "scenes"
    small_scenes(folder, 2)
    (folder / "s0" / "cell.yaml").write_text("schema: pickplan.cell/1\n")
    (folder / "s1" / "plan.json").write_text('{"schema": "pickplan.plan/1"}')
    (folder / "s1" / "scene.json").write_text(json.dumps({"schema": "pickplan.scene/1", "mode": 1}))
    found = sorted(Path(c.source).relative_to(folder).as_posix() for c in find_cases([folder]))
    assert found == ["s0/s0.yaml", "s1/s1.yaml", "s1/scene.json"]

    bench = tmp_path / "sets" / "published"
    assert (
        main(["benchmark", "generate", "--published", "--modes", "1", "--parts", "2", "--optimum", "-o", str(bench)])
        == 0
    )
    manifest = json.loads((bench / "manifest.json").read_text())
    [case] = find_cases([tmp_path / "sets"])  # (the scenes beside the manifest: its instances, once each)
    [instance] = manifest["instances"]
    assert (case.source, case.optimum) == (f"{bench}/{instance['name']}", instance["optimum"])
    run_batch([case], tmp_path / "results")
    [row] = table(tmp_path / "results")
    assert row["makespan"] == row["optimum"] == str(instance["optimum"]), row


@pytest.mark.slow  # (a cluster of two worker processes started, and the cases run twice)
def test_the_dask_cluster_gives_the_same_table_as_the_local_pool(tmp_path, capsys):
    distributed = pytest.importorskip("distributed", reason="the cluster extra: pip install 'pickplan[cluster]'")
    inputs = [*map(str, small_scenes(tmp_path, 3)), str(bad_scene(tmp_path))]
    assert main(["batch", *inputs, "--planner", "fast", "-o", str(tmp_path / "local")]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        argv = ["batch", *inputs, "--planner", "fast", "-o", str(tmp_path / "dask"), "--json"]
        assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    said = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert said["statuses"] == {"solved-optimally": 3, "bad-input": 1}
    assert same_results(table(tmp_path / "dask")) == same_results(table(tmp_path / "local"))


def test_a_scheduler_out_of_reach_is_one_line(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(batch_module, "CONNECT_S", 1)
    with pytest.raises(InputError, match=r"^--scheduler tcp://127\.0\.0\.1:9: cannot reach the Dask scheduler"):
        run_batch(find_cases(small_scenes(tmp_path, 1)), tmp_path / "results", scheduler="tcp://127.0.0.1:9")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--build", "yumi", "--engine", "fd:lama-first"], "--build: a database build takes --time-limit only"),
        (["EMPTY"], "EMPTY: no scene files in this folder"),
        (["EMPTY/none.yaml", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"], "--jobs: only for the local pool"),
        (["EMPTY/missing"], "EMPTY/missing: no such scene file or folder"),
    ],
)
def test_bad_batch_options_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    (tmp_path / "EMPTY").mkdir()
    argv, message = (
        [a.replace("EMPTY", str(tmp_path / "EMPTY")) for a in argv],
        message.replace("EMPTY", str(tmp_path / "EMPTY")),
    )
    assert main(["batch", *argv, "-o", str(tmp_path / "results")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"pickplan: error: {message}") and err.count("\n") == 1
    assert not (tmp_path / "results").exists()


def planners(token: str) -> list[int]:
    """The marked Fast Downward / SymK processes (not the watchdogs, whose module lives beside them)."""
    return [
        pid
        for pid, argv in marked_processes(token).items()
        if any("downward" in a for a in argv) and not any(a.endswith(".py") for a in argv)
    ]


def stopped_batch(tmp_path: Path, number: int, token: str, *options: str) -> None:
    """A batch on a case that runs for minutes, given signal `number` once the case's planner runs:
    every process it started ends (those marked with the token before it started may stay: a
    cluster's), its folders go, and no result is recorded."""
    out, before = tmp_path / "results", set(marked_processes(token))
    started = lambda: set(marked_processes(token)) - before  # noqa: E731
    argv = ["batch", str(busy_scene(tmp_path)), "--engine", "symk:bd", "--time-limit", "120", "-o", str(out)]
    batch = subprocess.Popen(
        [sys.executable, "-m", "pickplan.cli", *argv, *options],
        env=os.environ | {MARK: token, "TMPDIR": str(tmp_path)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert until(lambda: planners(token), 90), "no planner started"
        batch.send_signal(number)
        _, stderr = batch.communicate(timeout=30)
        assert until(lambda: not started(), 15), started()
        assert not recorded(out)
        if number == signal.SIGTERM:
            assert batch.returncode == 128 + number
            assert stderr.splitlines()[-1] == f"pickplan: stopped by SIGTERM; {out} keeps the 0 cases done"
        assert until(lambda: not list(tmp_path.glob("pickplan-*")), 10)
    finally:
        batch.kill()
        for pid in started():
            os.kill(pid, signal.SIGKILL)


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_stopped_batch_leaves_no_process_behind(tmp_path, number):
    stopped_batch(tmp_path, number, uuid.uuid4().hex)


@pytest.mark.slow  # (a cluster of two worker processes started)
def test_a_stopped_batch_stops_its_cases_on_the_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed", reason="the cluster extra: pip install 'pickplan[cluster]'")
    token = uuid.uuid4().hex
    workers = dict(n_workers=1, threads_per_worker=1, processes=True, env={MARK: token})
    with distributed.LocalCluster(dashboard_address=None, **workers) as cluster:
        stopped_batch(tmp_path, signal.SIGTERM, token, "--scheduler", cluster.scheduler_address)
