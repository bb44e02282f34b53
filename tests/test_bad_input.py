"""Bad input: a one-line error naming the file, field or line, exit code 2, and
nothing written to the output folder."""

from __future__ import annotations

import json
import re
import shutil

import pytest
import yaml
from conftest import REPO, open_scene, trade_places_scene, write_scene

from pickplan.cli import main
from pickplan.scene.scene import load_scene


def run_solve(capsys, scene, out):
    code = main(["solve", str(scene), "-o", str(out)])
    err = capsys.readouterr().err.strip()
    return code, err


def assert_rejected(capsys, scene, out, *fragments):
    code, err = run_solve(capsys, scene, out)
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    for fragment in fragments:
        assert fragment in err, err
    assert not out.exists() or not any(out.iterdir()), "something was written"


def test_a_part_no_chain_of_arms_delivers(tmp_path, seed_db, capsys):
    # (200, -450) only the right arm reaches, (200, 450) only the left: without relays, no arm delivers it
    pieces = [{"name": "p1", "pick_mm": [200, -450], "place_mm": [200, 450]}]
    scene = write_scene(tmp_path / "s.yaml", seed_db, pieces=pieces, relays="none")
    assert_rejected(capsys, scene, tmp_path / "out", "pieces[0]", "no chain of arms", "right picks it", "relays: none")
    scene = write_scene(tmp_path / "s.yaml", seed_db, pieces=pieces, relay_cells=[[900, 0]])
    assert_rejected(capsys, scene, tmp_path / "out", "relay_cells[0]", "off the grid")
    scene = write_scene(tmp_path / "s.yaml", seed_db, pieces=pieces, relay_cells=[[200, 450]])
    assert_rejected(capsys, scene, tmp_path / "out", "relay_cells[0]", "fewer than two arms")


def test_malformed_yaml(tmp_path, capsys):
    scene = tmp_path / "s.yaml"
    scene.write_text("schema: pickplan.scene/1\nmode: [2\n")
    assert_rejected(capsys, scene, tmp_path / "out", "s.yaml:", "malformed YAML")


def test_malformed_json(tmp_path, capsys):
    scene = tmp_path / "s.json"
    scene.write_text('{"schema": "pickplan.scene/1", "mode": 2,,}')
    assert_rejected(capsys, scene, tmp_path / "out", "s.json:1", "malformed JSON")


def test_json_scene_is_accepted(tmp_path, seed_db, capsys):
    yaml_scene = write_scene(
        tmp_path / "s.yaml", seed_db, mode=1, pieces=[{"name": "p1", "pick_mm": [300, -250], "place_mm": [400, -250]}]
    )
    json_scene = tmp_path / "s.json"
    json_scene.write_text(json.dumps(yaml.safe_load(yaml_scene.read_text())))
    assert main(["pddl", str(json_scene), "-o", str(tmp_path / "out")]) == 0


@pytest.mark.parametrize(
    "change,fragments",
    [
        ({"mode": 0}, ["mode:", "greater than or equal to 1"]),
        ({"mode": 5}, ["mode:", "less than or equal to 4"]),
        ({"colour": "red"}, ["colour: unknown field"]),
        ({"layers": 3}, ["layers: mode 2 moves in the bottom layer only"]),
        ({"swaps": "sometimes"}, ["swaps:"]),
        ({"arms": [{"name": "right", "start_mm": [200, -350, 180]}]}, ["arms:", "at least 2"]),
        ({"pieces": [{"name": "p1", "pick_mm": [300, -250]}]}, ["pieces[0].place_mm: missing field"]),
        ({"pieces": [{"name": "P-1", "pick_mm": [300, -250], "place_mm": [400, 450]}]}, ["pieces[0].name"]),
    ],
)
def test_scene_fields(tmp_path, seed_db, capsys, change, fragments):
    scene = write_scene(tmp_path / "s.yaml", seed_db, **change)
    assert_rejected(capsys, scene, tmp_path / "out", "s.yaml:", *fragments)


def test_missing_field(tmp_path, seed_db, capsys):
    scene = write_scene(tmp_path / "s.yaml", seed_db)
    scene.write_text(scene.read_text().replace("mode: 2\n", ""))
    assert_rejected(capsys, scene, tmp_path / "out", "mode: missing field")


@pytest.mark.parametrize(
    "pieces,fragments",
    [
        ([{"name": "p1", "pick_mm": [900, 0], "place_mm": [400, 450]}], ["pieces[0].pick_mm", "off the grid"]),
        ([{"name": "p1", "pick_mm": [350, 0], "place_mm": [400, 450]}], ["pieces[0].pick_mm", "off the grid"]),
        # (600, 450) is unreachable for both arms in the published database
        ([{"name": "p1", "pick_mm": [600, 450], "place_mm": [400, 450]}], ["pieces[0].pick_mm", "no arm can pick"]),
        (
            [
                {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
                {"name": "p2", "pick_mm": [300, -250], "place_mm": [400, 350]},
            ],
            ["pieces[1].pick_mm", "same pick", "p1"],
        ),
        (
            [
                {"name": "p1", "pick_mm": [300, -250], "place_mm": [400, 450]},
                {"name": "p2", "pick_mm": [300, -150], "place_mm": [400, 450]},
            ],
            ["pieces[1].place_mm", "same place", "p1"],
        ),
    ],
)
def test_parts(tmp_path, seed_db, capsys, pieces, fragments):
    scene = write_scene(tmp_path / "s.yaml", seed_db, pieces=pieces)
    assert_rejected(capsys, scene, tmp_path / "out", *fragments)


@pytest.mark.parametrize(
    "arms,fragments",
    [
        (
            [{"name": "right", "start_mm": [200, 450, 180]}, {"name": "left", "start_mm": [600, -150, 180]}],
            ["arms[0].start_mm", "cannot reach"],
        ),
        (
            [{"name": "right", "start_mm": [400, -50, 180]}, {"name": "left", "start_mm": [400, 50, 180]}],
            ["arms:", "start in collision"],
        ),
        (
            [{"name": "right", "start_mm": [200, -350, 310]}, {"name": "left", "start_mm": [600, -150, 180]}],
            ["arms[0].start_mm", "layer 2"],
        ),
        (
            [{"name": "right", "start_mm": [200, -350, 180]}, {"name": "middle", "start_mm": [600, -150, 180]}],
            ["arms[1].name", "not in the database"],
        ),
    ],
)
def test_arms(tmp_path, seed_db, capsys, arms, fragments):
    scene = write_scene(tmp_path / "s.yaml", seed_db, arms=arms)
    assert_rejected(capsys, scene, tmp_path / "out", *fragments)


def test_missing_database_file(tmp_path, seed_db, capsys):
    scene = write_scene(tmp_path / "s.yaml", tmp_path / "nowhere")
    assert_rejected(capsys, scene, tmp_path / "out", "nowhere/db_joint_cfg.csv", "cannot read")


def test_truncated_csv(tmp_path, seed_db, capsys):
    db = tmp_path / "db"
    shutil.copytree(seed_db, db)
    text = (db / "db_collision.csv").read_text()
    (db / "db_collision.csv").write_text(text[: len(text) // 2].rsplit("\n", 1)[0] + "\n")
    assert_rejected(capsys, write_scene(tmp_path / "s.yaml", db), tmp_path / "out", "db_collision.csv", "truncated")


def test_truncated_last_line(tmp_path, seed_db, capsys):
    db = tmp_path / "db"
    shutil.copytree(seed_db, db)
    text = (db / "db_joint_cfg.csv").read_text().rstrip("\n")
    (db / "db_joint_cfg.csv").write_text(text[:-30])
    lines = text.count("\n") + 1
    assert_rejected(
        capsys,
        write_scene(tmp_path / "s.yaml", db),
        tmp_path / "out",
        f"db_joint_cfg.csv:{lines}:",
        "comma-separated values",
    )


def test_non_numeric_csv(tmp_path, seed_db, capsys):
    db = tmp_path / "db"
    shutil.copytree(seed_db, db)
    lines = (db / "db_joint_cfg.csv").read_text().splitlines()
    lines[9] = lines[9].replace("200,", "abc,", 1)
    (db / "db_joint_cfg.csv").write_text("\n".join(lines) + "\n")
    assert_rejected(
        capsys, write_scene(tmp_path / "s.yaml", db), tmp_path / "out", "db_joint_cfg.csv:10:", "not a number: 'abc'"
    )


def test_strict_table_reach(tmp_path, seed_db, capsys):
    # (200, 350): the left arm reaches the waypoint above but not the table point below.
    pieces = [{"name": "p1", "pick_mm": [200, 350], "place_mm": [400, 350]}]
    strict = write_scene(tmp_path / "strict.yaml", seed_db, pieces=pieces, strict_table_reach=True)
    assert_rejected(capsys, strict, tmp_path / "out", "pieces[0].pick_mm", "no arm can pick")
    lenient = write_scene(tmp_path / "lenient.yaml", seed_db, pieces=pieces)
    assert main(["pddl", str(lenient), "-o", str(tmp_path / "out2"), "--json"]) == 0
    warnings = json.loads(capsys.readouterr().out)["warnings"]
    assert any("table point below [200.0, 350.0] is unreachable for arm left" in w for w in warnings)


def test_existing_files_survive_a_failed_solve(tmp_path, seed_db, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text("precious")
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=7)
    assert run_solve(capsys, scene, out)[0] == 2
    assert (out / "plan.json").read_text() == "precious"
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]


def test_unsolvable_exit_code(tmp_path, capsys):
    scene = trade_places_scene(tmp_path)
    code, err = run_solve(capsys, scene, tmp_path / "out")
    assert code == 3 and "proven unsolvable" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "change,fragments",
    [
        (
            {
                "arms": [
                    {"name": "right", "start_mm": [float("nan"), -350, 180]},
                    {"name": "left", "start_mm": [600, -150, 180]},
                ]
            },
            ["arms[0].start_mm"],
        ),
        ({"step_duration_s": float("inf")}, ["step_duration_s"]),
        (
            {"pieces": [{"name": "left", "pick_mm": [300, -250], "place_mm": [400, 450]}]},
            ["pieces[0].name", "'left' is already used"],
        ),
    ],
)
def test_values_that_would_corrupt_a_plan(tmp_path, seed_db, capsys, change, fragments):
    scene = write_scene(tmp_path / "s.yaml", seed_db, **change)
    assert_rejected(capsys, scene, tmp_path / "out", *fragments)


def test_non_utf8_scene(tmp_path, capsys):
    scene = tmp_path / "s.yaml"
    scene.write_bytes(b"schema: pickplan.scene/1\nmode: \xff\xfe\n")
    assert_rejected(capsys, scene, tmp_path / "out", "s.yaml: not a UTF-8 text file")


def test_output_folder_is_a_file(tmp_path, capsys):
    scene = small_open_scene(tmp_path)
    target = tmp_path / "taken"
    target.write_text("keep me")
    code, err = run_solve(capsys, scene, target)
    assert code == 2 and "not a folder" in err  # (said before planning)
    assert target.read_text() == "keep me"


def test_output_name_taken_by_a_folder(tmp_path, capsys):
    scene = small_open_scene(tmp_path)
    out = tmp_path / "out"
    (out / "domain.pddl").mkdir(parents=True)
    code, err = run_solve(capsys, scene, out)
    assert code == 2 and "is a folder" in err
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl"]  # nothing else written, no temp files


@pytest.mark.parametrize("option", [["--time-limit", "0"], ["--memory-limit", "-5"]])
def test_limits_must_be_positive(tmp_path, capsys, option):
    scene = small_open_scene(tmp_path)
    with pytest.raises(SystemExit) as info:
        main(["solve", str(scene), "-o", str(tmp_path / "out"), *option])
    assert info.value.code == 2
    assert "must be greater than 0" in capsys.readouterr().err


def small_open_scene(tmp_path):
    return open_scene(tmp_path, [((0, 1), (1, 1))])


@pytest.mark.parametrize(
    "change,fragment",
    [
        ({"database": {"kind": "publish"}}, "database.kind: 'publish' is none of 'published', 'seed-csv'"),
        (
            {"pieces": [{"name": "p1", "pick_mm": [300, -250, 1, 2], "place_mm": [400, 450]}]},
            "pieces[0].pick_mm: at most 2 values, got 4",
        ),
        ({"pieces": []}, "pieces: at least 1 value, got 0"),
    ],
)
def test_schema_errors_read_as_the_file_is_written(tmp_path, capsys, change, fragment):
    scene = write_scene(tmp_path / "s.yaml", tmp_path, **change)
    assert_rejected(capsys, scene, tmp_path / "out", "s.yaml", fragment)


@pytest.mark.parametrize(
    "change,fragment",
    [
        ({"mode": True}, "mode: Input should be a valid integer, not True"),
        ({"mode": "2"}, "mode: Input should be a valid integer, not '2'"),
        ({"mode": 2.0}, "mode: Input should be a valid integer, not 2.0"),
        ({"min_distance_mm": "50"}, "min_distance_mm: Input should be a valid number, not '50'"),
        ({"step_duration_s": True}, "step_duration_s: Input should be a valid number, not True"),
        ({"strict_table_reach": "yes"}, "strict_table_reach: Input should be a valid boolean, not 'yes'"),
        ({"strict_table_reach": 1}, "strict_table_reach: Input should be a valid boolean, not 1"),
        (
            {"pieces": [{"name": "p1", "pick_mm": ["300", -250], "place_mm": [400, 450]}]},
            "pieces[0].pick_mm[0]: Input should be a valid number, not '300'",
        ),
    ],
)
def test_scene_values_have_their_fields_types(tmp_path, seed_db, capsys, change, fragment):
    scene = write_scene(tmp_path / "s.yaml", seed_db, **change)
    assert_rejected(capsys, scene, tmp_path / "out", "s.yaml: ", fragment)


def test_a_float_field_takes_an_int_and_a_number_with_an_exponent(tmp_path, seed_db):
    scene = write_scene(tmp_path / "s.yaml", seed_db, min_distance_mm=40)
    scene.write_text(scene.read_text() + "step_duration_s: 25e-2\n")
    loaded = load_scene(scene)
    assert (loaded.min_distance_mm, loaded.step_duration_s) == (40.0, 0.25)


@pytest.mark.parametrize("key,python_name", [("schema", "schema_"), ("pieces", "parts")])
def test_a_field_goes_by_its_name_in_the_file_only(tmp_path, seed_db, capsys, key, python_name):
    scene = write_scene(tmp_path / "s.yaml", seed_db)
    scene.write_text(scene.read_text().replace(f"{key}:", f"{python_name}:"))
    assert_rejected(capsys, scene, tmp_path / "out", f"{key}: missing field")


def test_a_key_given_twice_in_yaml_names_both_lines(tmp_path, seed_db, capsys):
    scene = write_scene(tmp_path / "s.yaml", seed_db, mode=4)
    lines = scene.read_text().splitlines()
    first = lines.index("mode: 4") + 1
    scene.write_text("\n".join([*lines, "mode: 2"]) + "\n")
    assert_rejected(
        capsys, scene, tmp_path / "out", f"s.yaml:{len(lines) + 1}: duplicate key 'mode' (first on line {first})"
    )


@pytest.mark.parametrize("key", ["mode", "name"])
def test_a_key_given_twice_in_json_names_both_lines(tmp_path, seed_db, capsys, key):
    """At the top level and inside a part; a brace and a quote inside a string do not mislead the search."""
    fields = yaml.safe_load(write_scene(tmp_path / "s.yaml", seed_db, note='a } and a " inside').read_text())
    lines = json.dumps(fields, indent=1).splitlines()
    first = next(n for n, line in enumerate(lines) if line.strip().startswith(f'"{key}":'))
    lines.insert(first + 1, lines[first])
    scene = tmp_path / "s.json"
    scene.write_text("\n".join(lines))
    assert_rejected(
        capsys, scene, tmp_path / "out", f"s.json:{first + 2}: duplicate key '{key}' (first on line {first + 1})"
    )


def test_a_cell_file_is_read_strictly(tmp_path, capsys):
    text = (REPO / "src/pickplan/robots/yumi.cell.yaml").read_text()
    cell = tmp_path / "cell.yaml"
    out = tmp_path / "db.npz"
    for edited, fragment in [
        (
            text.replace("count: 5", "count: '5'"),
            "cell.yaml: grid.x_mm.count: Input should be a valid integer, not '5'",
        ),
        (text + "name: yumi\n", f"cell.yaml:{text.count(chr(10)) + 1}: duplicate key 'name' (first on line 5)"),
        (text.replace("schema:", "schema_:"), "cell.yaml: schema: missing field"),
    ]:
        cell.write_text(edited)
        code = main(["db", "build", str(cell), "-o", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1 and fragment in err, err
        assert not out.exists()


@pytest.mark.parametrize("value", ["inf", "nan", "-1e999"])
@pytest.mark.parametrize("reachable", [True, False])
def test_a_joint_angle_that_is_not_finite(tmp_path, seed_db, capsys, value, reachable):
    """Refused in any row: the right arm's start waypoint (reachable), or one it does not reach."""
    db = tmp_path / "db"
    shutil.copytree(seed_db, db)
    lines = (db / "db_joint_cfg.csv").read_text().splitlines()
    row = next(n for n, line in enumerate(lines[3:], start=3) if line.startswith("200,-350,180,"))
    if not reachable:
        row = next(n for n, line in enumerate(lines[3:], start=3) if line.split(",")[3] == "0")
    fields = lines[row].split(",")
    assert fields[3] == str(int(reachable))
    fields[4] = value  # J1 of the right arm
    lines[row] = ",".join(fields)
    (db / "db_joint_cfg.csv").write_text("\n".join(lines) + "\n")
    assert_rejected(
        capsys,
        write_scene(tmp_path / "s.yaml", db),
        tmp_path / "out",
        f"db_joint_cfg.csv:{row + 1}: not a finite number: '{value}'",
    )


@pytest.mark.parametrize(
    "pattern,replacement,fragment",
    [
        (r'"makespan": (\d+)', r'"makespan": "\1"', "plan.json: makespan: Input should be a valid integer, not '"),
        (r'"optimal": \w+', '"optimal": 1', "plan.json: optimal: Input should be a valid boolean, not 1"),
        (r'"pieces":', '"parts":', "plan.json: pieces: missing field"),
        (
            r'\n( *)"mode": (\d+),',
            r'\n\1"mode": \2,\n\1"mode": \2,',
            "plan.json:4: duplicate key 'mode' (first on line 3)",
        ),
    ],
)
def test_a_plan_file_is_read_strictly(tmp_path, capsys, pattern, replacement, fragment):
    scene = small_open_scene(tmp_path)
    assert main(["solve", str(scene), "-o", str(tmp_path / "out")]) == 0
    plan = tmp_path / "out" / "plan.json"
    edited = re.sub(pattern, replacement, plan.read_text(), count=1)
    assert edited != plan.read_text()
    plan.write_text(edited)
    capsys.readouterr()
    assert main(["validate", str(plan), "--scene", str(scene)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err


@pytest.mark.parametrize("value", ["inf", "nan"])
def test_a_time_limit_must_be_finite(value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["solve", "scene.yaml", "-o", "out", "--time-limit", value])
    assert info.value.code == 2 and "must be greater than 0 and finite" in capsys.readouterr().err
