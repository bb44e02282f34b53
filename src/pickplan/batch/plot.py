"""The batch's summary plot: per planner (and engine), the cases done within each time (the
planning community's cactus plot: a curve further right and lower is better), and the makespans
found against the admissible lower bound, sorted (1 where a plan meets the bound)."""

from __future__ import annotations

import numpy as np

from pickplan.show.style import arm_colour, figure, image_bytes

DONE = ("solved-optimally", "solved", "unsolvable", "built")  # a case that ended with an answer
WIDE = 20  # times spread wider than this factor are drawn on a log scale


def summary_png(rows: list[dict]) -> bytes:
    fig = figure(12, 4.5)
    cactus, ratio = fig.subplots(1, 2)
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(_label(row), []).append(row)
    for n, (label, group) in enumerate(sorted(groups.items())):
        colour = arm_colour(n)
        times = np.sort([r["time_s"] for r in group if r["status"] in DONE])
        cactus.step(np.arange(1, len(times) + 1), times, where="post", color=colour, marker=".", label=label)
        ratios = np.sort([r["makespan"] / r["lower_bound"] for r in group if r["makespan"] and r["lower_bound"]])
        if len(ratios):
            ratio.plot(np.arange(1, len(ratios) + 1), ratios, color=colour, marker=".", label=label)
    times = [r["time_s"] for r in rows if r["status"] in DONE]
    wide = bool(times) and max(times) > WIDE * max(min(times), 1e-3)
    cactus.set(xlabel="cases done", ylabel="wall time of the case (s)", yscale="log" if wide else "linear")
    cactus.set_title(f"{sum(r['status'] in DONE for r in rows)} of {len(rows)} cases done", fontsize=10)
    ratio.axhline(1.0, color="grey", linewidth=0.8, linestyle=":")
    ratio.set(xlabel="cases with a plan, sorted", ylabel="makespan / lower bound")
    ratio.set_title("how far from the lower bound (1: the plan meets it)", fontsize=10)
    for ax in (cactus, ratio):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    return image_bytes(fig, "png")


def _label(row: dict) -> str:
    if row["kind"] == "build":
        return "database builds"
    via = "" if row.get("via") in ("auto", "", None) else f" --via {row['via']}"
    return f"{row['planner']}{' ' + row['engine'] if row['engine'] else ''}{via}"
