"""Robot programs for cells of several controllers (docs/export.md, "Cells of several controllers"):
real plans of the shipped yumi_pair (two YuMis, two controllers) and ur5e_trio (three UR arms) cells,
solved with planner fast on small random scenes, read from their structure as tests/test_export_cell.py
reads the two-arm programs: the folders per controller, the start gate and the step handshakes, and
that every signal a controller reads is one another controller writes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import pickplan
from pickplan.errors import InputError
from pickplan.programs.cycle import drift_clearance
from pickplan.programs.export import _yumis, export, render_export
from pickplan.programs.settings import ProgramSettings
from pickplan.scene.scene import ComputedDatabase
from pickplan.sets.instances import random_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_export_cell import moves, rapid_routines, script_body, ur_moves  # noqa: E402

YUMIS = ("w", "e")


def solved(folder: Path, cell: str, parts: int, seed: int) -> tuple[pickplan.Plan, Path]:
    """A validated fast plan of a random scene of the shipped cell, and the scene file."""
    spec = ComputedDatabase(kind="computed", cell=cell)
    scene = random_scene(pickplan.load_database(spec), parts, np.random.default_rng(seed), spec)
    path = folder / f"{cell}.yaml"
    path.write_text(yaml.safe_dump(scene.model_dump(mode="json", by_alias=True, exclude_none=True), sort_keys=False))
    plan = pickplan.solve(path, planner="fast", time_limit=60).plan
    assert plan is not None
    return plan, path


@pytest.fixture(scope="module")
def pair(tmp_path_factory) -> tuple[pickplan.Plan, Path]:
    return solved(tmp_path_factory.mktemp("pair"), "yumi_pair", 4, 5)


@pytest.fixture(scope="module")
def trio(tmp_path_factory) -> tuple[pickplan.Plan, Path]:
    return solved(tmp_path_factory.mktemp("trio"), "ur5e_trio", 4, 5)


def header_lines(text: str, after: str, until: str) -> list[str]:
    """The indented comment lines of a RAPID header between the line ending in `after` and the one starting `until`."""
    lines = [line.strip().removeprefix("!").strip() for line in text.splitlines() if line.strip().startswith("!")]
    start = next(i for i, line in enumerate(lines) if line.endswith(after)) + 1
    end = next(i for i in range(start, len(lines)) if lines[i].startswith(until))
    return lines[start:end]


def handshake_levels(main: list[str]) -> list[str]:
    return [s.split()[1].rstrip(",") for s in main if s.startswith("pp_handshake ")]


# --- RAPID, several YuMis ----------------------------------------------------------


def test_rapid_writes_a_folder_per_yumi_controller(pair, tmp_path):
    plan, scene = pair
    written = export(plan, "rapid", tmp_path / "rapid", scene=scene).files
    assert sorted(p.relative_to(tmp_path / "rapid").as_posix() for p in written) == sorted(
        f"{y}/{task}.mod" for y in YUMIS for task in ("T_ROB_R", "T_ROB_L")
    )
    for y in YUMIS:
        for task, side in (("T_ROB_R", "right"), ("T_ROB_L", "left")):
            text = (tmp_path / "rapid" / y / f"{task}.mod").read_text()
            assert text.startswith(f"MODULE pickplan_{y}_{side}\n")
            assert f"the {y}_{side} arm of the dual-arm ABB YuMi {y}, task {task}." in text


def test_rapid_joint_targets_are_each_arms_own_frames(pair):
    plan, _ = pair
    files = render_export(plan, "rapid")[0]
    for arm in plan.arms:
        y, side = arm.name.split("_")
        text = files[f"{y}/{'T_ROB_R' if side == 'right' else 'T_ROB_L'}.mod"]
        found = re.findall(r"CONST jointtarget jt_(\d+) := \[\[([^\]]*)\], \[([^,\]]*),", text)
        assert [int(t) for t, _, _ in found] == list(range(plan.makespan + 1))
        axis = [int(re.fullmatch(rf"{y}_yumi_joint_(\d)_[rl]", j).group(1)) for j in arm.joint_names]
        order = [axis.index(n) for n in range(1, 8)]  # ABB axes 1..7: chain positions
        for t, robax, eax in found:
            exported = np.array([float(v) for v in robax.split(",")] + [float(eax)])
            q = np.degrees(np.array(plan.frames[int(t)].arms[arm.name].q))[order]
            assert np.allclose((exported - q + 180) % 360 - 180, 0, atol=1e-3), (arm.name, t)


def test_rapid_controllers_pass_a_start_gate_and_a_handshake_before_every_step(pair):
    plan, _ = pair
    files = render_export(plan, "rapid")[0]
    levels, ids = {}, {}
    for y in YUMIS:
        right, left = (rapid_routines(files[f"{y}/{task}.mod"]) for task in ("T_ROB_R", "T_ROB_L"))
        main = right["main"]["body"]
        first = next(i for i, s in enumerate(main) if s.startswith(("MoveAbsJ", "MoveL")))
        assert main[:2] == ["SetDO pp_do_ready, 0;", "SetDO pp_do_step, 0;"], "no line high before the checks"
        assert main.index("pp_check_start;") < first and main.index("pp_gripper_start;") < first
        assert main[first + 1] == "pp_gate;", "the gate right after the move onto jt_0, before step 1"
        gate = right["pp_gate"]["body"]
        assert gate[:2] == ["SetDO pp_do_step, 0;", "SetDO pp_do_ready, 1;"]
        assert gate[2].startswith("WaitUntil ") and gate[-1] == "SetDO pp_do_ready, 0;"
        steps = moves(main)
        assert all(m["zone"] == "fine" for m in steps), "a handshake waits in position"
        # every move after step 1 (the return's too) comes right after its handshake, a gripper call between
        movers = [i for i, s in enumerate(main) if s.startswith(("MoveAbsJ", "MoveL"))][2:]
        shakes = [i for i, s in enumerate(main) if s.startswith("pp_handshake ")]
        assert len(shakes) == len(movers) > plan.makespan - 1
        for h, i in zip(shakes, movers, strict=True):
            assert h < i and all(main[k].startswith("pp_") for k in range(h, i)), main[h:i]
        levels[y] = handshake_levels(main)
        assert levels[y] == ["1" if k % 2 else "0" for k in range(2, len(movers) + 2)]
        # the left task follows through \ID: the same moves, no lines of its own
        assert [m["id"] for m in moves(left["main"]["body"])] == [m["id"] for m in steps]
        assert "pp_gate" not in left and "pp_handshake" not in left
        assert not [s for s in left["main"]["body"] if s.startswith(("WaitUntil", "pp_handshake", "pp_gate"))]
        ids[y] = [m["id"] for m in steps]
        for routines in (right, left):
            assert routines["pp_stop"]["body"][0] == "SetDO pp_do_ready, 0;"
    assert levels["w"] == levels["e"] and ids["w"] == ids["e"]


def test_rapid_signals_pair_up_across_controllers(pair):
    plan, _ = pair
    custom = ProgramSettings(
        rapid_ready_output="doReady",
        rapid_step_output="doStep",
        rapid_partner_inputs={"w": ("diWestReady", "diWestStep"), "e": ("diEastReady", "diEastStep")},
    )
    for settings, outputs in ((ProgramSettings(), ("pp_do_ready", "pp_do_step")), (custom, ("doReady", "doStep"))):
        files = render_export(plan, "rapid", settings=settings)[0]
        reads, feeds = {}, {}
        for y in YUMIS:
            text = files[f"{y}/T_ROB_R.mod"]
            routines = rapid_routines(text)
            waits = [s for r in ("pp_gate", "pp_handshake") for s in routines[r]["body"] if s.startswith("WaitUntil")]
            reads[y] = set(re.findall(r"(\w+) = (?:1|level)", " ".join(waits)))
            writes = {s.split()[1].rstrip(",") for r in routines.values() for s in r["body"] if s.startswith("SetDO")}
            assert writes == set(outputs)
            feeds[y] = header_lines(text, "wired to", "and reads")
        for y in YUMIS:
            (other,) = [o for o in YUMIS if o != y]
            # what y reads is what other's header says other's two outputs are wired to on y
            (line,) = feeds[other]
            assert line.startswith(f"{y}'s ")
            assert set(line.removeprefix(f"{y}'s ").split(", ")) == reads[y]
            assert not reads[y] & set(outputs)


def test_rapid_header_states_the_clearance_between_controllers(pair):
    plan, scene = pair
    text = render_export(plan, "rapid", scene=scene)[0]["e/T_ROB_L.mod"]
    found = re.findall(r"!   (in step|up to 1 step apart|up to 2 steps apart): ([\d.]+) mm", text)
    assert [label for label, _ in found] == ["in step", "up to 1 step apart", "up to 2 steps apart"]
    _, motion = render_export(plan, "rapid", scene=scene)
    db = pickplan.load_database(pickplan.load_scene(scene).database)
    one = {a.name: a.name.split("_")[0] for a in plan.arms}
    apart = drift_clearance(motion, db, one)
    assert [float(v) for _, v in found] == [pytest.approx(d.distance_mm, abs=0.05) for d in apart]
    # one YuMi's two arms never drift apart: counting them as apart can only lower the clearance
    alone = drift_clearance(motion, db)
    assert alone[0].distance_mm == apart[0].distance_mm
    assert all(a.distance_mm <= b.distance_mm for a, b in zip(alone, apart, strict=True))
    assert "unknown: export with --scene" in render_export(plan, "rapid")[0]["w/T_ROB_R.mod"]


def test_rapid_start_gate_only_keeps_the_blends(pair):
    plan, _ = pair
    files = render_export(plan, "rapid", settings=ProgramSettings(sync="start"))[0]
    main = rapid_routines(files["w/T_ROB_R.mod"])["main"]["body"]
    assert "pp_gate;" in main and not [s for s in main if s.startswith("pp_handshake ")]


def test_the_two_arm_yumi_keeps_its_two_modules_without_io(tmp_path):
    from test_export_cell import YUMI

    files = render_export(YUMI / "plan.json", "rapid")[0]
    assert sorted(files) == ["T_ROB_L.mod", "T_ROB_R.mod"]
    for text in files.values():
        assert "SetDO" not in text and "WaitUntil" not in text and "pp_gate" not in text
        assert (YUMI / "rapid" / "T_ROB_R.mod").read_text() == files["T_ROB_R.mod"]


@pytest.mark.parametrize(
    ("arms", "message"),
    [
        ([("a", ("w_yumi_joint_1_r",)), ("b", ("w_yumi_joint_1_r",))], "arms a and b are both the r arm of YuMi 'w_'"),
        ([("a", ("w_yumi_joint_1_r",)), ("b", ("w_yumi_joint_1_l",)), ("c", ("e_yumi_joint_1_r",))], "YuMi 'e'"),
        ([("a", ("w_yumi_joint_1_r", "e_yumi_joint_2_r"))], "arm a's joints"),
        ([("a", ("shoulder_pan_joint",))], "not one YuMi arm's"),
        (
            [
                ("a", ("w-1_yumi_joint_1_r",)),
                ("b", ("w-1_yumi_joint_1_l",)),
                ("c", ("e_yumi_joint_1_r",)),
                ("d", ("e_yumi_joint_1_l",)),
            ],
            "must be a RAPID name",
        ),
    ],
)
def test_arms_that_do_not_form_yumis_are_named(arms, message):
    found = _yumis(arms)
    assert isinstance(found, str) and message in found, found


def test_the_yumis_are_the_arms_sharing_a_joint_prefix():
    found = _yumis([(n, (f"{n[0]}_yumi_joint_1_{n[2]}",)) for n in ("w_r", "e_l", "w_l", "e_r")])
    assert [(y.name, y.tasks) for y in found] == [
        ("w", {"T_ROB_R": "w_r", "T_ROB_L": "w_l"}),
        ("e", {"T_ROB_R": "e_r", "T_ROB_L": "e_l"}),
    ]


def test_bad_rapid_signal_settings_are_refused(pair):
    plan, _ = pair
    with pytest.raises(InputError, match="rapid_partner_inputs: names \\['w'\\]"):
        render_export(plan, "rapid", settings=ProgramSettings(rapid_partner_inputs={"w": ("a", "b")}))
    with pytest.raises(InputError, match="two lines on one signal"):
        render_export(plan, "rapid", settings=ProgramSettings(rapid_partner_inputs={"w": ("a", "b"), "e": ("b", "c")}))
    with pytest.raises(ValueError, match="rapid_ready_output"):
        ProgramSettings(rapid_ready_output="1 bad")


def test_the_command_writes_the_folders_and_refuses_robotstudio(pair, tmp_path):
    plan, scene = pair
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(plan.to_json())
    run = [sys.executable, "-m", "pickplan.cli", "export", str(plan_file), "--scene", str(scene), "-o"]
    done = subprocess.run([*run, str(tmp_path / "r"), "--format", "rapid"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "wrote w/T_ROB_R.mod, w/T_ROB_L.mod, e/T_ROB_R.mod, e/T_ROB_L.mod" in done.stdout
    refused = subprocess.run([*run, str(tmp_path / "s"), "--format", "robotstudio"], capture_output=True, text=True)
    assert refused.returncode == 2 and len(refused.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_write_files_never_writes_through_a_linked_subfolder(pair, tmp_path):
    plan, _ = pair
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "e").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(InputError, match="is a link"):
        export(plan, "rapid", tmp_path / "out")
    assert not list((tmp_path / "elsewhere").iterdir())


# --- URScript, three UR arms -------------------------------------------------------


def test_urscript_every_arm_waits_for_every_other(trio):
    plan, scene = trio
    files = render_export(plan, "urscript", scene=scene)[0]
    names = [a.name for a in plan.arms]
    assert sorted(files) == sorted(f"{n}.script" for n in names)
    levels = {}
    for arm in names:
        text = files[f"{arm}.script"]
        _, top, functions = script_body(text)
        others = [n for n in names if n != arm]
        reads = functions["pp_inputs"]
        ready = next(s for s in reads[reads.index("if kind == 0:") + 1 :] if s.startswith("return "))
        step = next(s for s in reads[reads.index("elif kind == 1:") + 1 :] if s.startswith("return "))
        ready_in = [int(i) for i in re.findall(r"get_standard_digital_in\((\d)\)", ready)]
        step_in = [int(i) for i in re.findall(r"get_standard_digital_in\((\d)\)", step)]
        assert len(ready_in) == len(step_in) == len(others)
        assert len(set(ready_in + step_in)) == 2 * len(others), "one line per input"
        # the header names whose outputs arrive on which inputs, as the gate and handshakes read them
        wired = re.findall(r"#   standard digital inputs (\d), (\d): (\w+)'s outputs 0, 1", text)
        assert [(int(r), int(s)) for r, s, _ in wired] == list(zip(ready_in, step_in, strict=True))
        assert [o for _, _, o in wired] == others
        levels[arm] = [s.split(",")[0] for s in top if s.startswith("pp_handshake(")]
        assert len(levels[arm]) > plan.makespan
        assert ur_moves(top)[0][1:] == ("movej", "start_q")
    assert len({tuple(v) for v in levels.values()}) == 1, "every arm toggles at every step"


def test_urscript_partner_inputs_of_three_arms(trio):
    plan, _ = trio
    given = {"west": (4, 5), "east": (2, 3), "north": (0, 1)}
    files = render_export(plan, "urscript", settings=ProgramSettings(partner_inputs=given))[0]
    for arm in given:
        _, _, functions = script_body(files[f"{arm}.script"])
        read = " ".join(functions["pp_inputs"])
        for other, (r, s) in given.items():
            used = f"get_standard_digital_in({r})" in read and f"get_standard_digital_in({s})" in read
            assert used == (other != arm), (arm, other)
