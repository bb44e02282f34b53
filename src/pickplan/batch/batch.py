"""Running a batch: the cases not recorded yet, on a pool of local workers or on a Dask cluster,
each case recorded as it finishes and the table written at the end (also when the batch is
stopped: then of the cases done).

Local: a pool of threads (concurrent.futures), each waiting on one case's process at a time
(pickplan.batch.run): the isolation is the process, the threads only start and wait.

A Dask cluster (the optional extra pickplan[cluster]: Dask's distributed): every case is a task
that a worker runs the same way, on the worker's machine; the result and the case's files come
back to this process, which alone writes the results folder. A worker needs pickplan installed
in its Python, and the scene files (and the databases they name) at the same paths as here: a
shared file system. One case runs per worker thread (`dask worker ADDRESS --nthreads 1`, or
more workers per machine). A batch stopped here stops the cases running on the cluster, through
a Dask Event that each running case looks at."""

from __future__ import annotations

import os
import secrets
import threading
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from pickplan.batch.cases import Case
from pickplan.batch.results import record, recorded, write_table
from pickplan.batch.run import Finished, failed, run_case
from pickplan.errors import InputError

CLUSTER_EXTRA = "pip install 'pickplan[cluster]'"
CONNECT_S = 30  # to reach the scheduler before the batch says it cannot


@dataclass
class Report:
    """What a batch did: its cases, how many were recorded before it ran, the statuses of all
    (recorded before or now), and the table's files."""

    cases: int
    skipped: int
    statuses: Counter = field(default_factory=Counter)
    files: list[Path] = field(default_factory=list)

    def summary(self) -> str:
        said = ", ".join(f"{n} {status}" for status, n in self.statuses.most_common())
        before = f"; {self.skipped} recorded before" if self.skipped else ""
        return f"{self.cases} cases: {said}{before}"


def run_batch(
    cases: list[Case],
    out: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    on_result: Callable[[Finished], None] | None = None,
) -> Report:
    """Run the cases not recorded in `out` yet (or whose input file changed since), record each
    as it finishes (on_result hears of it then), and write the table of every case recorded in
    `out`. jobs: cases at once on this machine (default: one per CPU); scheduler: a Dask
    scheduler's address (tcp://host:8786) to run them on instead."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: not a folder; cannot write the results there")
    if jobs is not None and scheduler is not None:
        raise InputError("--jobs: only for the local pool (a Dask cluster runs one case per worker thread)")
    before = recorded(out)
    todo = [case for case in cases if case.id not in before or before[case.id].get("sha256") != case.sha256]

    def finished(result: Finished) -> None:
        record(out, result)
        if on_result is not None:
            on_result(result)

    try:
        if todo and scheduler is not None:
            _on_dask(todo, scheduler, finished)
        elif todo:
            _on_pool(todo, jobs or _cpus(), finished)
    finally:
        rows = recorded(out)
        files = write_table(out, rows.values()) if rows else []
    statuses = Counter(rows[case.id]["status"] for case in cases if case.id in rows)
    return Report(len(cases), len(cases) - len(todo), statuses, files)


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # (not Linux)
        return os.cpu_count() or 1


def _on_pool(cases: list[Case], jobs: int, finished: Callable[[Finished], None]) -> None:
    stop = threading.Event()
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="pickplan-case") as pool:
        futures = [pool.submit(run_case, case, stop.is_set) for case in cases]
        try:
            for future in as_completed(futures):
                finished(future.result())
        except BaseException:
            stop.set()  # (the running cases end, the others never start; the pool waits for them)
            for future in futures:
                future.cancel()
            raise


def _on_dask(cases: list[Case], scheduler: str, finished: Callable[[Finished], None]) -> None:
    try:
        from distributed import Client, Event
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InputError(f"--scheduler: needs Dask's distributed, which is not installed: {CLUSTER_EXTRA}") from None
    try:
        client = Client(scheduler, timeout=f"{CONNECT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None
    with client:
        name = f"pickplan-batch-{secrets.token_hex(8)}"
        stop = Event(name, client=client)
        futures = {
            client.submit(_on_worker, case, name, key=f"{name}-{case.id}", pure=False, retries=0): case
            for case in cases
        }
        try:
            for future in dask_completed(futures):
                try:
                    result = future.result()
                except Exception as exc:  # (the worker died under the case, or was lost)
                    result = failed(futures[future], f"the Dask worker running the case failed: {exc}")
                finished(result)
        except BaseException:
            stop.set()
            client.cancel(list(futures))
            raise


def _on_worker(case: Case, stop: str) -> Finished:
    """A case as a Dask task (on a worker): run until it ends or the batch sets the Event `stop`."""
    from distributed import Event

    return run_case(case, Event(stop).is_set)
