"""Property-based tests (hypothesis): random valid scenes on small synthetic cells through every
planner choice, held to the validator and the exhaustive reference; random mutations of valid
files (scene, cell, CSV database, plan.json) through the command line, held to the bad-input
contract; and files that are no regular files. tests/fuzz_inputs.py generates the inputs and
states each property; benchmarks/reliability.py runs the same generators at a larger size.

Seeded and bounded: each property runs a fixed number of examples, the same every run
(derandomized), with no per-example deadline. PICKPLAN_FUZZ_EXAMPLES=N runs N examples of each.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import pytest
import yaml
from fuzz_inputs import (
    CSV_FIELDS,
    CSV_MUTATIONS,
    DOCUMENT_MUTATIONS,
    NON_REGULAR_KINDS,
    NON_REGULAR_ROLES,
    PLAN_FREE,
    PLAN_TAMPERINGS,
    PLANNER_CHOICES,
    PUBLISHED_DB,
    SHIPPED_CELLS,
    TIME_LIMITS_S,
    UNKNOWN,
    apply_csv,
    judge_cli,
    mutate_csv,
    mutate_document,
    non_regular_case,
    published_rows,
    random_scene,
    reference_optimum,
    run_cli,
    run_in_one_process,
    seed_csv_scene,
    small_cell_text,
    solve_and_judge,
    solved_scene_fields,
    synthetic_scene_fields,
    tamper_plan,
)
from hypothesis import HealthCheck, Phase, event, given, note, settings
from hypothesis import strategies as st

import pickplan

EXAMPLES_ENV = "PICKPLAN_FUZZ_EXAMPLES"


def fuzz(examples: int):
    """A property's settings: `examples` examples (PICKPLAN_FUZZ_EXAMPLES overrides), derandomized,
    no deadline (a solve's time varies with the machine), nothing stored between runs, and no
    explain phase (it traces every line a failing example runs: minutes on deeply nested input)."""
    return settings(
        max_examples=int(os.environ.get(EXAMPLES_ENV) or examples),
        phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
        derandomize=True,
        database=None,
        deadline=None,
        print_blob=False,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


class HypothesisDraw:
    """fuzz_inputs.Draw on hypothesis's data: each choice is one draw it can shrink."""

    def __init__(self, data) -> None:
        self._data = data

    def integer(self, lo: int, hi: int) -> int:
        return self._data.draw(st.integers(lo, hi))

    def choice(self, options):
        return self._data.draw(st.sampled_from(options))

    def permutation(self, items):
        return self._data.draw(st.permutations(items))


@contextmanager
def scratch():
    """A fresh folder per example (pytest's tmp_path is one per test, shared by its examples)."""
    with tempfile.TemporaryDirectory(prefix="fuzz-example-") as folder:
        yield Path(folder)


# --- random valid scenes, every planner choice ------------------------------------------------


def judge_every_planner(rs) -> None:
    note(repr(rs))
    reference = reference_optimum(rs)
    note(f"reference optimum: {reference}")
    event("reference: " + ("no plan" if reference is None else "unknown" if reference == UNKNOWN else "optimum"))
    failures = []
    for planner in PLANNER_CHOICES:
        record = solve_and_judge(rs, planner, reference, TIME_LIMITS_S[planner])
        note(f"{planner}: {record.outcome}, makespan {record.makespan}, {record.plans_checked} plans checked")
        event(f"{planner}: {record.outcome}")
        if record.failure:
            failures.append(f"{planner}: {record.failure}")
    assert not failures, "\n".join(failures)


@fuzz(40)
@given(st.data())
def test_random_scenes_two_arms(data):
    judge_every_planner(random_scene(HypothesisDraw(data), max_cells=12, max_parts=4))


@fuzz(3)
@given(st.data())
def test_random_scenes_three_arms(data):
    """Three arms: the substep encoding, Fast Downward and SymK (a process each: kept few and small)."""
    judge_every_planner(random_scene(HypothesisDraw(data), max_cells=6, max_parts=2, three_arms_percent=100))


# --- mutated files through the command line ---------------------------------------------------


@pytest.fixture(scope="module")
def synthetic_db(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("synthetic") / "db"


def kinds(names) -> pytest.MarkDecorator:
    """One test per kind of mutation: each kind is tried on every run, whatever the others draw."""
    return pytest.mark.parametrize("kind", names, ids=[n.replace(" ", "-") for n in names])


@pytest.mark.parametrize("fmt", ["yaml", "json"])
@kinds(DOCUMENT_MUTATIONS)
@fuzz(4)
@given(data=st.data())
def test_mutated_scene_files(synthetic_db, fmt, kind, data):
    fields = synthetic_scene_fields(synthetic_db)
    text = json.dumps(fields, indent=1) if fmt == "json" else yaml.safe_dump(fields, sort_keys=False)
    mutated = mutate_document(HypothesisDraw(data), text, fmt, [kind])
    note(repr(mutated))
    with scratch() as folder:
        scene = folder / f"scene.{fmt}"
        scene.write_bytes(mutated.data)
        out = folder / "out"
        result = run_cli(["solve", str(scene), "-o", str(out), "--planner", "fast", "--time-limit", "10"])
        failure = judge_cli(result, out, mutated.must_reject, scene)
    event(f"{mutated.kind}: exit {result.code}")
    assert failure is None, f"{mutated.what}: {failure}"


@pytest.fixture(scope="module")
def cache_home(tmp_path_factory):
    """Databases built from mutated cells go to a cache of the test's own."""
    with mock.patch.dict(os.environ, {"XDG_CACHE_HOME": str(tmp_path_factory.mktemp("cache"))}):
        yield


@kinds(DOCUMENT_MUTATIONS)
@fuzz(2)
@given(data=st.data())
def test_mutated_cell_files(cache_home, kind, data):
    """`pickplan db build` on a shipped cell (its grid cut to 2 x 3 waypoints in one layer, so that a
    mutation that keeps it valid costs a build of a second, not of the shipped grid's seconds) mutated."""
    draw = HypothesisDraw(data)
    name = draw.choice(SHIPPED_CELLS)
    mutated = mutate_document(draw, small_cell_text(name), "yaml", [kind])
    note(f"{name}: {mutated!r}")
    with scratch() as folder:
        cell = folder / "cell.yaml"
        cell.write_bytes(mutated.data)
        out = folder / "out"
        result = run_cli(["db", "build", str(cell), "-o", str(out / "db.npz")])
        failure = judge_cli(result, out, mutated.must_reject)
    event(f"{mutated.kind}: exit {result.code}")
    assert failure is None, f"{mutated.what}: {failure}"


GRID_NUMBERS = [("x_mm", "start"), ("y_mm", "start"), ("x_mm", "step"), ("layers_mm", 0), ("table_z_mm",)]


@pytest.mark.parametrize("where", GRID_NUMBERS, ids=[".".join(map(str, w)) for w in GRID_NUMBERS])
def test_cell_grid_beyond_any_reach(cache_home, tmp_path, where):
    """A grid value of 1e300 mm (the yumi cell, cut as above): refused in one line, or built."""
    cell = yaml.safe_load(small_cell_text("yumi"))
    parent = cell["grid"]
    for key in where[:-1]:
        parent = parent[key]
    parent[where[-1]] = -1e300 if where == ("table_z_mm",) else 1e300
    (tmp_path / "cell.yaml").write_text(yaml.safe_dump(cell))
    out = tmp_path / "out"
    result = run_cli(["db", "build", str(tmp_path / "cell.yaml"), "-o", str(out / "db.npz")])
    assert judge_cli(result, out, must_reject=False) is None, result.stderr


@pytest.fixture(scope="module")
def published_row_counts() -> tuple[int, int]:
    return published_rows()


@pytest.mark.parametrize("field", CSV_FIELDS)
@kinds(CSV_MUTATIONS)
@fuzz(2)
@given(data=st.data())
def test_mutated_csv_database(published_row_counts, field, kind, data):
    mutation = mutate_csv(HypothesisDraw(data), *published_row_counts, field, kind)
    note(repr(mutation))
    with scratch() as folder:
        db = folder / "db"
        shutil.copytree(PUBLISHED_DB, db)
        apply_csv(db, mutation)
        scene = seed_csv_scene(folder / "scene.yaml", db)
        out = folder / "out"
        result = run_cli(["solve", str(scene), "-o", str(out), "--planner", "fast", "--time-limit", "10"])
        failure = judge_cli(result, out, mutation.must_reject, scene)
    event(f"{mutation.kind}: exit {result.code}")
    assert failure is None, f"{mutation.what}: {failure}"


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> tuple[Path, dict]:
    """A scene and the plan pickplan made for it."""
    folder = tmp_path_factory.mktemp("solved")
    scene = folder / "scene.json"
    scene.write_text(json.dumps(solved_scene_fields(folder / "db")))
    result = run_cli(["solve", str(scene), "-o", str(folder / "out")])
    assert result.code == 0, result.stderr
    return scene, json.loads((folder / "out" / "plan.json").read_text())


@kinds(PLAN_TAMPERINGS)
@fuzz(3)
@given(data=st.data())
def test_tampered_plans(solved, kind, data):
    scene, plan = solved
    mutated = tamper_plan(HypothesisDraw(data), plan, [kind])
    note(repr(mutated))
    with scratch() as folder:
        path = folder / "plan.json"
        path.write_bytes(mutated.data)
        result = run_cli(["validate", str(path), "--scene", str(scene)])
        failure = judge_cli(result, None, mutated.must_reject)
    event(f"{mutated.kind}: exit {result.code}")
    assert failure is None, f"{mutated.what}: {failure}"


@kinds(DOCUMENT_MUTATIONS)
@fuzz(3)
@given(data=st.data())
def test_mutated_plan_files(solved, kind, data):
    """plan.json mutated as the scene files are (planner.stats aside: it takes anything)."""
    scene, plan = solved
    mutated = mutate_document(HypothesisDraw(data), json.dumps(plan, indent=1), "json", [kind], PLAN_FREE)
    note(repr(mutated))
    with scratch() as folder:
        path = folder / "plan.json"
        path.write_bytes(mutated.data)
        result = run_cli(["validate", str(path), "--scene", str(scene)])
        failure = judge_cli(result, None, mutated.must_reject)
    event(f"{mutated.kind}: exit {result.code}")
    assert failure is None, f"{mutated.what}: {failure}"


# --- files that are no regular files, and output names taken by symbolic links ----------------

MEMORY_CAP_MB = 1500  # a reader that takes /dev/zero for a file fails with MemoryError, not the machine
CASES = [(role, kind) for role in NON_REGULAR_ROLES for kind in NON_REGULAR_KINDS]


@pytest.fixture(scope="module")
def non_regular_results(tmp_path_factory) -> dict:
    """Every case's command, all run in one subprocess, each within 5 s (a refusal takes a fraction
    of a second) and a memory cap."""
    cases = {case: non_regular_case(*case, tmp_path_factory.mktemp("-".join(case).replace(" ", "-"))) for case in CASES}
    results = run_in_one_process([argv for _, argv, _ in cases.values()], timeout_s=5, memory_limit_mb=MEMORY_CAP_MB)
    return {case: (special, out, result) for (case, (special, _, out)), result in zip(cases.items(), results)}


@pytest.mark.parametrize("role, kind", CASES, ids=[f"{r.replace(' ', '-')}-{k}" for r, k in CASES])
def test_non_regular_input_files(non_regular_results, role, kind):
    special, out, result = non_regular_results[(role, kind)]
    assert judge_cli(result, out, must_reject=True) is None, (result.code, result.stderr[-2000:])
    assert str(special) in result.stderr


@pytest.mark.parametrize("name", ["plan.json", "domain.pddl", "problem.pddl"])
@pytest.mark.parametrize("where", ["staging name", "final name"])
def test_output_names_taken_by_symbolic_links(tmp_path, synthetic_db, name, where):
    """A symbolic link planted in the output folder, at the name pickplan stages a file under or at
    the file's own name, pointing elsewhere: the file it points to is never written."""
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(synthetic_scene_fields(synthetic_db)))
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    planted = out / (f".{name}.pickplan-tmp" if where == "staging name" else name)
    planted.symlink_to(victim)
    result = run_cli(["solve", str(scene), "-o", str(out)])
    assert victim.read_text() == "keep me"
    assert result.code in (0, 2), result.stderr
    if result.code == 0:
        assert (out / name).is_file() and not (out / name).is_symlink()
        assert run_cli(["validate", str(out / "plan.json"), "--scene", str(scene)]).code == 0
    else:
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_the_generators_reach_every_kind_of_input():
    """The properties above are only as good as their inputs: a fixed sample of the scene generator
    gives solvable and unsolvable scenes and rejections on their face, and the reference decides most."""
    from fuzz_inputs import RandomDraw

    outcomes, decided = set(), 0
    for seed in range(25):
        rs = random_scene(RandomDraw(seed), max_cells=12, max_parts=4)
        try:
            prepared = pickplan.prepare(rs.scene(), rs.cell.database())
            outcomes.add("bound proves unsolvable" if prepared.lower_bound is None else "prepared")
        except pickplan.InputError:
            outcomes.add("rejected")
        decided += reference_optimum(rs) != UNKNOWN
    assert outcomes == {"prepared", "rejected", "bound proves unsolvable"}
    assert decided >= 18


def test_the_command_line_in_process_reports_a_crash_as_the_installed_command_would(tmp_path):
    """run_cli in process: an exception escaping main() counts as exit 1 with a traceback, as the
    `pickplan` command would end; the subprocess form agrees on a real error."""
    with mock.patch("pickplan.cli.COMMANDS", {"schema": lambda args: 1 / 0}):
        crashed = run_cli(["schema"])
    assert crashed.code == 1 and crashed.traceback and judge_cli(crashed, None, must_reject=True)
    missing = [str(tmp_path / "nowhere.yaml"), "-o", str(tmp_path / "out")]
    for in_process in (True, False):
        result = run_cli(["solve", *missing], in_process=in_process)
        assert result.code == 2 and judge_cli(result, tmp_path / "out", must_reject=True) is None, result.stderr
