"""How a planner run ended, and what it returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from pickplan.plan.model import SearchStatistics

# The counts every search reports (plan.model.SearchStatistics), under these keys in SearchResult.stats too.
COUNTS = ("ground_actions", "expanded", "generated", "search_s")


class Outcome(str, Enum):
    SOLVED_OPTIMALLY = "solved-optimally"
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # proven: no plan exists
    NO_PLAN = "no-plan"  # an incomplete planner gave up
    TIMEOUT = "timeout"
    OUT_OF_MEMORY = "out-of-memory"
    ERROR = "error"


@dataclass
class SearchResult:
    outcome: Outcome
    actions: list[str] | None  # ground actions of the plan, in order; None without a plan
    engine: str
    config: str
    time_s: float
    # JSON-ready, plan.json's planner.stats (plan.model.PlannerStats): "searches", each search that ran
    # (search_entry()); the route's own counts: ground_actions, expanded, translate_s (+ _cpu_s), search_s, peaks, ...
    stats: dict = field(default_factory=dict)
    log: str = ""


def search_entry(search: str, **counts) -> dict:
    """One search's entry of stats["searches"]: the counts of COUNTS it knows."""
    return SearchStatistics(search=search, **counts).model_dump()


def searches_of(*stats: dict) -> list[dict]:
    """The searches of stages run one after another (their stats), in order."""
    return [entry for one in stats for entry in one.get("searches", [])]
