"""pickplan benchmark generate: benchmark sets as Downward Lab's layout, rendered for real, checked by
their manifest, solved by Fast Downward from the folder alone; random instances of cells of any
number of arms."""

from __future__ import annotations

import hashlib
import itertools
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

import pickplan
from pickplan.cli import main
from pickplan.database.model import ArmData, Database, Grid
from pickplan.database.npz import save_npz
from pickplan.plan.validate import load_plan
from pickplan.planners.fast_downward.configs import CONFIGS
from pickplan.planners.fast_downward.process import driver_command
from pickplan.scene.scene import FileDatabase
from pickplan.sets.instances import PUBLISHED_PARTS_MM, PUBLISHED_STARTS_MM, published_scene, random_scene

REPO = Path(__file__).resolve().parents[1]


def generate(out: Path, *options: str) -> int:
    return main(["benchmark", "generate", *options, "-o", str(out)])


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def lab_domain_file(folder: Path, problem: str) -> str | None:
    """The domain file Downward Lab pairs with a problem (downward/suites.py, find_domain_file): the
    first of these names that exists."""
    root = Path(problem).stem
    names = ["domain.pddl", f"{root}-domain.pddl", f"{root[:3]}-domain.pddl", f"domain_{problem}", f"domain-{problem}"]
    return next((name for name in names if (folder / name).is_file()), None)


def lab_problems(folder: Path) -> list[str]:
    """The problems Downward Lab finds in a domain folder (downward/suites.py, Domain)."""
    return sorted(p.name for p in folder.iterdir() if "domain" not in p.name and p.suffix in (".pddl", ".sas"))


@pytest.fixture(scope="module")
def published(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("set") / "published"
    assert generate(out, "--published", "--modes", "1", "4", "--parts", "2", "--optimum") == 0
    return out


def test_a_set_is_a_domain_folder_of_downward_lab(published):
    m = manifest(published)
    assert [i["name"] for i in m["instances"]] == ["m1-p02", "m4-p02"]
    assert lab_problems(published) == [i["problem"] for i in m["instances"]]
    for inst in m["instances"]:
        assert lab_domain_file(published, inst["problem"]) == inst["domain"] == "domain.pddl"  # (joint: one domain)
    assert m["parameters"] == {
        "kind": "published",
        "cell": "published",
        "modes": [1, 4],
        "parts": [2],
        "seeds": None,
        "seed": None,
        "encoding": "auto",
        "min_distance_mm": 50.0,
        "optimum_time_limit_s": 60.0,
        "pickplan": pickplan.__version__,
    }


def test_the_manifest_lists_every_file_with_its_sha256(published):
    listed = manifest(published)["sha256"]
    assert set(listed) == {p.name for p in published.iterdir()} - {"manifest.json"}
    for name, digest in listed.items():
        assert hashlib.sha256((published / name).read_bytes()).hexdigest() == digest, name


def test_the_files_are_what_pickplan_renders_for_the_scenes(published):
    for inst in manifest(published)["instances"]:
        prepared = pickplan.prepare(published / inst["scene"])
        assert prepared.scene == published_scene(2, inst["mode"])
        assert (published / inst["problem"]).read_text() == prepared.pddl.problem
        assert (published / inst["domain"]).read_text() == prepared.pddl.domain
        assert inst["encoding"] == prepared.pddl.encoding == "joint"
        assert inst["lower_bound"] == prepared.lower_bound


def test_the_optimum_recorded_is_what_solve_proves(published, tmp_path, capsys):
    for inst in manifest(published)["instances"]:
        capsys.readouterr()
        out = tmp_path / inst["name"]
        assert main(["solve", str(published / inst["scene"]), "--planner", "optimal", "-o", str(out), "--json"]) == 0
        solved = json.loads(capsys.readouterr().out)
        assert solved["optimal"] and inst["optimum_outcome"] == solved["outcome"] == "solved-optimally"
        assert inst["optimum"] == solved["makespan"] == {1: 28, 4: 24}[inst["mode"]]  # (the published optima)


def test_fast_downward_solves_an_instance_from_the_folder_alone(published, tmp_path):
    """The folder moved elsewhere: Fast Downward's own driver on its domain and problem files, the
    plan imported with the folder's scene and checked."""
    folder = shutil.copytree(published, tmp_path / "elsewhere")
    inst = manifest(folder)["instances"][0]
    plan_file = tmp_path / "sas_plan"
    command = driver_command(CONFIGS["fd:lama-first"], [folder / inst["domain"], folder / inst["problem"]], plan_file)
    subprocess.run(command, cwd=tmp_path, check=True, capture_output=True, timeout=300)
    args = ["import", str(plan_file), "--scene", str(folder / inst["scene"]), "-o", str(tmp_path / "back")]
    assert main(args) == 0
    assert load_plan(tmp_path / "back" / "plan.json").makespan >= inst["optimum"]


def test_the_published_instance_is_the_example(tmp_path):
    example = yaml.safe_load((REPO / "examples" / "published_10parts.yaml").read_text())
    assert {a["name"]: tuple(a["start_mm"]) for a in example["arms"]} == PUBLISHED_STARTS_MM
    assert tuple((tuple(p["pick_mm"]), tuple(p["place_mm"])) for p in example["pieces"]) == PUBLISHED_PARTS_MM


def test_the_published_encoding_has_a_domain_per_mode_beside_each_problem(tmp_path):
    out = tmp_path / "set"
    assert generate(out, "--published", "--modes", "1", "2", "--parts", "2", "--encoding", "published") == 0
    m = manifest(out)
    for inst in m["instances"]:
        assert lab_domain_file(out, inst["problem"]) == inst["domain"] == f"{inst['name']}-domain.pddl"
        assert "optimum" not in inst and inst["encoding"] == "published"
    assert (out / "m1-p02-domain.pddl").read_text() != (out / "m2-p02-domain.pddl").read_text()
    assert not (out / "domain.pddl").exists()


def test_an_earlier_set_of_the_same_parameters_is_kept_and_any_other_folder_refused(tmp_path, capsys):
    out = tmp_path / "set"
    options = ("--cell", "published", "--modes", "2", "--parts", "2", "--seeds", "2")
    assert generate(out, *options) == 0
    stamps = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    capsys.readouterr()
    assert generate(out, *options) == 0
    assert "holds this set already" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == stamps
    (out / "m2-p02-s01.pddl").write_text("(define)")  # a changed file: the set is written again
    assert generate(out, *options) == 0
    assert "wrote 2 instances" in capsys.readouterr().out
    assert (
        hashlib.sha256((out / "m2-p02-s01.pddl").read_bytes()).hexdigest() == manifest(out)["sha256"]["m2-p02-s01.pddl"]
    )
    before = (out / "manifest.json").read_bytes()
    assert generate(out, *options[:-1], "3") == 2
    assert capsys.readouterr().err.strip().endswith("(manifest.json differs in seeds); choose another folder")
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert generate(other, *options) == 2
    assert "not empty and no benchmark set" in capsys.readouterr().err
    assert (out / "manifest.json").read_bytes() == before and sorted(p.name for p in other.iterdir()) == ["notes.txt"]
    assert generate(other / "notes.txt", *options) == 2
    assert "notes.txt: not a folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    "options, message",
    [
        (("--published", "--cell", "yumi"), "--published: "),
        (("--modes", "2"), "--cell: "),
        (("--cell", "published", "--time-limit", "5"), "--time-limit: only with --optimum"),
        (("--cell", "nowhere.yaml"), "--cell: 'nowhere.yaml' is neither"),
        (("--cell", "published", "--modes", "5"), "argument --modes: invalid choice"),
        (("--cell", "published", "--seeds", "0"), "argument --seeds: must be greater than 0"),
        (("--published", "--parts", "11"), "--parts: the published instance has 1 to 10 parts"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(tmp_path, capsys, options, message):
    try:
        code = generate(tmp_path / "set", *options)
    except SystemExit as exc:  # (argparse's own checks)
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "set").exists()


def test_two_arm_draws_are_the_benchmarks_instances():
    """The draws of benchmarks/core.py (its tables in docs/performance.md were measured on them)."""
    db = pickplan.load_database(pickplan.load_scene(REPO / "examples" / "published_10parts.yaml").database)
    scene = random_scene(db, 4, np.random.default_rng([1, 4, 0]))
    assert [a.start_mm for a in scene.arms] == [(600, -150, 180), (500, 150, 180)]
    assert [(p.pick_mm, p.place_mm) for p in scene.parts] == [
        ((400, 450), (400, -50)),
        ((400, -350), (600, -350)),
        ((600, -250), (400, 150)),
        ((600, 250), (600, 350)),
    ]
    crowded = random_scene(db, 6, np.random.default_rng([1, 6, 1]), crowded=True)
    assert [a.start_mm for a in crowded.arms] == [(200, -350, 180), (400, -250, 180)]
    assert [p.pick_mm for p in crowded.parts][:2] == [(600, 50), (200, -350)]


def line_of_arms(arms: int, reach_mm: float = 300) -> Database:
    """Arms standing in a row along X, 200 mm apart, each reaching the waypoints within reach_mm
    of it along X; two arms' bodies as far apart as their grippers, less 60 mm."""
    xs, ys, zs = 100.0 * np.arange(2 * arms + 2), 100.0 * np.arange(4), np.array([180.0, 310.0])
    grid = Grid(xs, ys, zs, 110.0)
    cells = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    names = [f"a{n}" for n in range(arms)]
    data = {}
    for n, name in enumerate(names):
        reach = np.abs(xs - (200.0 * n + 100))[:, None, None] <= reach_mm + np.zeros(grid.shape)
        data[name] = ArmData(
            name, ("j1",), reach, np.zeros((*grid.shape, 1)), reach[:, :, 0], np.zeros((*grid.shape[:2], 1)),
            "none", "none", np.array([-1.0]), np.array([1.0]), np.array([1.0]),
        )  # fmt: skip
    apart = np.linalg.norm(cells[:, None, :] - cells[None, :, :], axis=-1) - 60
    distances = {pair: np.clip(apart, 0, None) for pair in itertools.combinations(names, 2)}
    return Database(grid, data, distances, f"synthetic: {arms} arms in a row")


@pytest.mark.parametrize("arms, reach_mm", [(3, 300), (4, 300), (8, 300), (8, 100)])
def test_random_instances_of_any_number_of_arms(arms, reach_mm):
    """(8 arms reaching 100 mm: a part drawn at random is servable one time in five: drawn one by one.)"""
    db = line_of_arms(arms, reach_mm)
    for n in range(3):
        scene = random_scene(db, 10, np.random.default_rng([1, 10, n]), FileDatabase(kind="file", path="db.npz"))
        task = pickplan.build_task(scene, db)
        starts = [a.start for a in task.arms]
        assert [a.name for a in scene.arms] == list(db.arms) and all(s[2] == 0 for s in starts)
        assert all(db.arms[a.name].reach[a.start] for a in task.arms)
        for (a, sa), (b, sb) in itertools.combinations(zip(db.arms, starts), 2):
            assert db.distance(a, b)[db.grid.flat(sa), db.grid.flat(sb)] >= 50
        for part in task.parts:
            assert part.pick != part.place
            assert any(arm.reach[part.pick] and arm.reach[part.place] for arm in db.arms.values())
        assert len({p.pick for p in task.parts}) == len({p.place for p in task.parts}) == 10


def test_a_set_of_a_database_file_carries_it(tmp_path, capsys):
    save_npz(line_of_arms(3), tmp_path / "row.npz", inputs_hash="synthetic")
    out = tmp_path / "set"
    assert generate(out, "--cell", str(tmp_path / "row.npz"), "--modes", "1", "3", "--parts", "3", "--seeds", "2") == 0
    (tmp_path / "row.npz").unlink()  # (the set's own copy serves its scenes)
    m = manifest(out)
    assert (out / "database.npz").is_file() and "database.npz" in m["sha256"]
    assert [i["name"] for i in m["instances"]] == ["m1-p03-s00", "m1-p03-s01", "m3-p03-s00", "m3-p03-s01"]
    for inst in m["instances"]:
        prepared = pickplan.prepare(out / inst["scene"])
        assert len(prepared.task.arms) == inst["arms"] == 3 and inst["encoding"] == "substep"
        assert (out / inst["problem"]).read_text() == prepared.pddl.problem
        assert inst["rng"] == [1, 3, inst["draw"]]
