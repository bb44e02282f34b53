"""Output where links are planted: a file is replaced, never written through, and every file is
written or none."""

from __future__ import annotations

import json

import pytest
from conftest import open_scene

from pickplan.cli import main
from pickplan.database.npz import load_npz, save_npz
from pickplan.database.seed_csv import load_published
from pickplan.errors import InputError
from pickplan.files import write_files

PIECES = [((0, 1), (1, 1))]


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
