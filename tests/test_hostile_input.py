"""Files that could hang pickplan, exhaust it or make it write elsewhere: links planted in the
output folder, inputs that are not regular files, far larger than any real one, or nested deeper
than the parsers go. Each input ends in one line naming the file and exit code 2; output replaces
a link instead of writing through it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import open_scene

from pickplan.cli import main
from pickplan.database.npz import load_npz, save_npz
from pickplan.database.seed_csv import load_published
from pickplan.errors import InputError
from pickplan.files import MAX_DATABASE_BYTES, MAX_PLAN_BYTES, MAX_SCENE_BYTES, write_files

PIECES = [((0, 1), (1, 1))]
KINDS = {  # what the file is read as: its suffix, its name in messages, the most a real one holds
    "scene": (".yaml", "scene file", MAX_SCENE_BYTES),
    "cell": (".yaml", "cell file", MAX_SCENE_BYTES),
    "plan": (".json", "plan file", MAX_PLAN_BYTES),
    "csv": (".csv", "database file", MAX_DATABASE_BYTES),
    "npz": (".npz", "database file", MAX_DATABASE_BYTES),
}


def hostile(folder, kind, suffix=None):
    return folder / f"hostile{suffix or KINDS[kind][0]}"


def command(kind: str, folder, suffix=None) -> list[str]:
    """The command that reads hostile(folder, kind, suffix) as that kind of file; every other file it reads is good."""
    path, out, scene = str(hostile(folder, kind, suffix)), str(folder / "out"), open_scene(folder, PIECES)
    if kind == "csv":
        collision = str(folder / "db" / "db_collision.csv")
        scene = open_scene(folder, PIECES, database={"kind": "seed-csv", "joints": path, "collision": collision})
    if kind == "npz":
        scene = open_scene(folder, PIECES, database={"kind": "file", "path": path})
    return {
        "scene": ["pddl", path, "-o", out],
        "cell": ["db", "build", path, "-o", str(folder / "db.npz")],
        "plan": ["validate", path, "--scene", str(scene)],
    }.get(kind, ["pddl", str(scene), "-o", out])


def assert_refused(capsys, folder, kind, fragment, suffix=None):
    assert main(command(kind, folder, suffix)) == 2
    assert capsys.readouterr().err.strip() == f"pickplan: error: {hostile(folder, kind, suffix)}: {fragment}"
    assert not (folder / "out").exists() and not (folder / "db.npz").exists()


def test_links_in_the_output_folder_are_replaced_not_followed(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    (out / ".plan.json.pickplan-tmp").symlink_to(victim)  # where a fixed temporary name would be
    (out / "plan.json").symlink_to(victim)
    (out / "domain.pddl").symlink_to(tmp_path / "nowhere")
    assert main(["solve", str(open_scene(tmp_path, PIECES)), "-o", str(out)]) == 0
    assert victim.read_text() == "keep me" and not (tmp_path / "nowhere").exists()
    for name in ("plan.json", "domain.pddl", "problem.pddl"):
        assert (out / name).is_file() and not (out / name).is_symlink(), name
    assert json.loads((out / "plan.json").read_text())["schema"] == "pickplan.plan/1"
    assert sorted(p.name for p in out.iterdir()) == [
        ".plan.json.pickplan-tmp",
        "domain.pddl",
        "plan.json",
        "problem.pddl",
    ]


def test_a_database_file_replaces_a_link(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    target = tmp_path / "db.npz"
    target.symlink_to(victim)
    save_npz(load_published(), target, inputs_hash="0")
    assert victim.read_text() == "keep me" and not target.is_symlink()
    assert load_npz(target).grid.shape == load_published().grid.shape
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.npz", "victim"]


def test_a_file_that_cannot_be_written_leaves_every_file_as_it_was(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.txt").write_text("before")
    with pytest.raises(InputError, match="cannot write output"):
        write_files(out, {"a.txt": "after", "b" * 300: "name too long"})
    assert [p.name for p in out.iterdir()] == ["a.txt"] and (out / "a.txt").read_text() == "before"


# Runs commands one after the other in a process of its own, printing each one's exit code and error.
DRIVER = """
import contextlib, io, json, sys
from pickplan.cli import main
for argv in json.loads(sys.argv[1]):
    with contextlib.redirect_stderr(io.StringIO()) as err:
        code = main(argv)
    print(json.dumps([code, err.getvalue().strip()]), flush=True)
"""


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
def test_inputs_that_are_not_regular_files_are_refused_without_blocking(tmp_path):
    """In a process of its own, so that a read that blocks fails the test instead of hanging it."""
    cases = [(kind, "fifo") for kind in KINDS] + [("scene", "/dev/zero"), ("csv", "/dev/zero")]
    folders = []
    for kind, make in cases:
        folder = tmp_path / f"{kind}-{make.strip('/').replace('/', '-')}"
        folder.mkdir()
        if make == "fifo":
            os.mkfifo(hostile(folder, kind))
        else:
            hostile(folder, kind).symlink_to(make)
        folders.append(folder)
    argvs = [command(kind, folder) for (kind, _), folder in zip(cases, folders)]
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, json.dumps(argvs)], stdout=subprocess.PIPE, text=True)
    try:
        out, _ = driver.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        driver.kill()
        out, _ = driver.communicate()
    results = [tuple(json.loads(line)) for line in out.splitlines()]
    for n, ((kind, make), folder) in enumerate(zip(cases, folders)):
        assert n < len(results), f"a {kind} file as {make}: still reading after 60 s"
        expected = f"pickplan: error: {hostile(folder, kind)}: not a regular file (a {KINDS[kind][1]} must be one)"
        assert results[n] == (2, expected), (kind, make)


def test_a_folder_is_not_a_scene_file(tmp_path, capsys):
    hostile(tmp_path, "scene").mkdir()
    assert_refused(capsys, tmp_path, "scene", "not a regular file (a scene file must be one)")


@pytest.mark.parametrize("kind", KINDS)
def test_an_input_larger_than_any_real_one(tmp_path, capsys, kind):
    with open(hostile(tmp_path, kind), "wb") as f:
        f.truncate(KINDS[kind][2] + 1)  # sparse: no disk space, nothing read
    fragment = f"larger than a {KINDS[kind][1]} can be (at most {KINDS[kind][2]:,} bytes)"
    assert_refused(capsys, tmp_path, kind, fragment)


DEEP = {"lists": "[" * 200_000 + "]" * 200_000, "mappings": '{"a":' * 200_000 + "1" + "}" * 200_000}


@pytest.mark.parametrize("nesting", DEEP)
@pytest.mark.parametrize("kind,suffix", [("scene", ".yaml"), ("scene", ".json"), ("cell", ".yaml"), ("plan", ".json")])
def test_nesting_deeper_than_the_parsers_go(tmp_path, capsys, kind, suffix, nesting):
    hostile(tmp_path, kind, suffix).write_text(DEEP[nesting])
    assert_refused(capsys, tmp_path, kind, "nested too deeply", suffix)


def _tampered_database(path, edit) -> None:
    """The published database as a .npz file, its members changed by edit(members: name -> array)."""
    import numpy as np

    save_npz(load_published(), path, inputs_hash="0")
    with np.load(path) as archive:
        members = {name: archive[name] for name in archive.files}
    edit(members)
    np.savez(path, **members)


def _meta(change):
    import numpy as np

    def edit(members):
        members["meta"] = np.array(json.dumps(change(json.loads(str(members["meta"])))))

    return edit


@pytest.mark.parametrize(
    "edit",
    [
        _meta(lambda meta: {k: v for k, v in meta.items() if k != "source"}),
        _meta(lambda meta: meta | {"arms": "right"}),
        _meta(lambda meta: meta | {"pairs": [[1]]}),
        _meta(lambda meta: []),
        lambda members: members["xs_mm"].__setitem__(0, float("nan")),
    ],
    ids=["no-source", "arms-a-string", "pair-of-one", "meta-a-list", "nan-coordinate"],
)
def test_a_damaged_database_file_is_one_line(tmp_path, edit):
    path = tmp_path / "db.npz"
    _tampered_database(path, edit)
    with pytest.raises(InputError, match=r"db\.npz: (damaged|not a pickplan) database file|db\.npz: schema"):
        load_npz(path)
