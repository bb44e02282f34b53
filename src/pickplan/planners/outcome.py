"""How a planner run ended, and what it returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum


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
    stats: dict = field(default_factory=dict)  # ground_actions, translate_s (+ _cpu_s), search_s, peaks, expanded
    log: str = ""
