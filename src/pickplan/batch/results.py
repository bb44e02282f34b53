"""A batch's results folder: RESULTS/cases/CASE/result.json (the case's row) with the files it made
(plan.json, db.npz), each case written whole as it finishes; and the table of every case recorded
there, results.csv and results.json, with summary.png.

A case counts as done once its result.json is there: it is renamed into place last, after its
files, so that a batch stopped at any moment loses only the cases under way."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable
from pathlib import Path

from pickplan.batch.run import KEPT, Finished
from pickplan.files import write_files

CASES = "cases"
RESULT = "result.json"
SCHEMA = "pickplan.batch/1"
# The table's columns, the first ones those a comparison reads: what ran on what, how it ended,
# the plan's makespan against the admissible lower bound (and a benchmark set's known optimum),
# whether it is proven optimal, the case's
# wall time and peak memory (its process and the planners it ran), and the one-line error.
COLUMNS = (
    "case",
    "kind",
    "scene",
    "planner",
    "engine",
    "status",
    "makespan",
    "lower_bound",
    "optimum",
    "proven",
    "time_s",
    "peak_mb",
    "error",
    "ran",
    "exit_code",
    "time_limit_s",
    "memory_limit_mb",
    "via",
    "encoding",
    "host",
    "sha256",
)
TABLE = ("results.csv", "results.json", "summary.png")


def recorded(out: str | Path) -> dict[str, dict]:
    """The rows of the cases recorded in the results folder, by case."""
    rows = {}
    for path in sorted((Path(out) / CASES).glob(f"*/{RESULT}")):
        try:
            row = json.loads(path.read_text())
        except (OSError, ValueError):  # (not pickplan's: the case runs again)
            continue
        if isinstance(row, dict) and row.get("case") == path.parent.name:
            rows[row["case"]] = row
    return rows


def record(out: str | Path, finished: Finished) -> None:
    """Write the case's files and then its result.json, replacing what a run before left."""
    folder = Path(out) / CASES / finished.case.id
    for name in KEPT:
        if name not in finished.files:
            (folder / name).unlink(missing_ok=True)
    write_files(folder, {**finished.files, RESULT: json.dumps(finished.row, indent=1) + "\n"})


def write_table(out: str | Path, rows: Iterable[dict]) -> list[Path]:
    """results.csv, results.json and summary.png of the rows, sorted by input, planner and engine."""
    from pickplan.batch.plot import summary_png

    rows = sorted(rows, key=lambda r: (r["kind"], r["scene"], r["planner"], r["engine"], r["case"]))
    text = io.StringIO()
    writer = csv.DictWriter(text, COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: "" if v is None else v for k, v in row.items()} for row in rows)
    table = {"schema": SCHEMA, "columns": list(COLUMNS), "cases": [{k: row.get(k) for k in COLUMNS} for row in rows]}
    files = {"results.csv": text.getvalue(), "results.json": json.dumps(table, indent=1) + "\n"}
    return write_files(out, files | {"summary.png": summary_png(rows)})
