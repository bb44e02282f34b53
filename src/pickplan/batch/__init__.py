"""Batch runs: many scenes solved (or cells' databases built), each case a `pickplan` command in a
process of its own under its own time and memory limits, on a local pool or a Dask cluster;
resumable (a case recorded in the results folder is not run again); one table of the results
(results.csv, results.json) and a summary plot.

from pickplan.batch import find_cases, run_batch
cases = find_cases(["examples"], planner="optimal", time_limit_s=60)
report = run_batch(cases, "results")                      # local pool, one case per CPU
report = run_batch(cases, "results", scheduler="tcp://host:8786")   # a Dask cluster
"""

from pickplan.batch.batch import Report, run_batch
from pickplan.batch.cases import Case, build_cases, find_cases
from pickplan.batch.results import COLUMNS, recorded

__all__ = ["COLUMNS", "Case", "Report", "build_cases", "find_cases", "recorded", "run_batch"]
