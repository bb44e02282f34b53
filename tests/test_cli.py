"""The command line as the README documents it."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO, open_scene

from pickplan.cli import main


def small_scene(tmp_path):
    return open_scene(tmp_path, [((0, 1), (1, 1))])


def test_solve_writes_three_files_and_a_summary(tmp_path, capsys):
    scene = small_scene(tmp_path)
    out = tmp_path / "out"
    assert main(["solve", str(scene), "-o", str(out)]) == 0
    summary = capsys.readouterr().out
    assert summary.startswith("makespan ") and "optimal (proven" in summary and len(summary.splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl", "plan.json", "problem.pddl"]
    plan = json.loads((out / "plan.json").read_text())
    assert plan["schema"] == "pickplan.plan/1" and plan["optimal"] is True
    assert len(plan["frames"]) == plan["makespan"] + 1
    assert set(plan["frames"][0]["arms"]["right"]) >= {
        "cell",
        "cell_mm",
        "tcp_mm",
        "action",
        "phase",
        "gripper",
        "holding",
        "q",
    }
    assert main(["validate", str(out / "plan.json"), "--scene", str(scene)]) == 0


def test_solve_json_summary(tmp_path, capsys):
    scene = small_scene(tmp_path)
    assert main(["solve", str(scene), "-o", str(tmp_path / "out"), "--json", "--planner", "fast"]) == 0
    summary = json.loads(capsys.readouterr().out)
    # LAMA proves nothing; its plan counts as optimal only where it meets the lower bound
    at_bound = summary["makespan"] == summary["lower_bound"]
    assert summary["ok"] and summary["optimal"] is at_bound
    assert summary["outcome"] == ("solved-optimally" if at_bound else "solved")
    assert summary["makespan"] >= 1 and summary["exit_code"] == 0
    assert {"planner_s", "render_s", "validate_s"} <= set(summary["timings_s"])


def test_pddl_only(tmp_path, capsys):
    scene = small_scene(tmp_path)
    assert main(["pddl", str(scene), "-o", str(tmp_path / "p"), "--encoding", "substep"]) == 0
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["domain.pddl", "problem.pddl"]
    assert "(define (domain pickplan-substep)" in (tmp_path / "p" / "domain.pddl").read_text()


def test_schema_commands(capsys):
    assert main(["schema"]) == 0
    scene_schema = json.loads(capsys.readouterr().out)
    assert {"schema", "database", "mode", "arms", "pieces", "swaps", "layers"} <= set(scene_schema["properties"])
    assert main(["schema", "plan"]) == 0
    assert "frames" in json.loads(capsys.readouterr().out)["properties"]


def test_installed_entry_point(tmp_path):
    scene = small_scene(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "pickplan.cli", "solve", str(scene), "-o", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr
    assert "makespan" in proc.stdout


RENAMED = [("split", "--engine prioritized"), ("optimal-fd", "--engine allocation-fd"), ("fd:blind", "--engine")]


@pytest.mark.parametrize("planner,now", RENAMED)
def test_a_planner_name_that_is_an_engine_says_how_to_call_it(tmp_path, capsys, planner, now):
    with pytest.raises(SystemExit) as stop:
        main(["solve", str(tmp_path / "scene.yaml"), "-o", str(tmp_path / "out"), "--planner", planner])
    assert stop.value.code == 2 and now in capsys.readouterr().err


def test_an_unknown_engine_lists_strategies_and_configurations(tmp_path, capsys):
    scene = open_scene(tmp_path, [((0, 0), (1, 3))], mode=1)
    assert main(["solve", str(scene), "-o", str(tmp_path / "out"), "--engine", "blind"]) == 2
    err = capsys.readouterr().err.strip()
    assert "did you mean fd:blind?" in err and "prioritized" in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_the_time_limit_counts_from_the_start_of_the_process():
    """--time-limit is the whole command's wall time: planning gets the limit less the time
    since the program started (its interpreter's start and imports included; a call of main()
    from Python: since the call) and less what the command's end takes."""
    import time

    from pickplan.cli import END_S, _planning_time, _process_start

    started = _process_start()
    assert started < time.perf_counter()
    assert _planning_time(None, started) is None
    now = time.perf_counter()
    assert 0 < _planning_time(1000, started) <= 1000 - END_S - (now - started)
    assert _planning_time(1000, time.perf_counter()) == pytest.approx(1000 - END_S, abs=0.05)
    assert _planning_time(1e-6, started) == 1e-3  # (past the limit: at once, with the least a planner takes)


def test_a_call_of_main_counts_the_time_limit_from_the_call(tmp_path):
    """Called from Python (a test, an embedding program), main() counts from the call, not
    from its process's start long before."""
    import time

    from pickplan.cli import _process_start

    scene = open_scene(tmp_path, [((0, 0), (1, 3))], mode=1)
    time.sleep(max(0.0, 2 - (time.perf_counter() - _process_start())))
    limit = 0.9 * (time.perf_counter() - _process_start())  # (past it, counted from the process's start)
    args = ["solve", str(scene), "-o", str(tmp_path / "out"), "--planner", "optimal", "--time-limit", f"{limit:.3f}"]
    assert main(args) == 0
