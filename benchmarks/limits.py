"""How exactly `pickplan solve --time-limit S` keeps to S: the wall time of the whole command
(interpreter start, imports, loading, rendering, planning, checking, writing, exit) against
the limit, on tasks no planner finishes within it.

    python benchmarks/limits.py --limits 1 2 5 --planners optimal fast anytime

The scenes: the published 10-part instance extended to 14 parts in mode 4 (beyond the
allocation proof's 12 parts: anytime runs LAMA and SymK, optimal SymK), and a 10-part
instance in mode 4 on the computed YuMi database where the arms start close together
(benchmarks/core.py's crowded instances: the allocation proof takes tens of seconds).
Each row: the command's wall time, its overshoot (wall - limit), the exit code, and the time
the command takes with no planning at all (`pickplan pddl`, the same start, imports, loading
and rendering): below that no limit can be kept.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import pickplan

sys.path.insert(0, str(Path(__file__).resolve().parent))
from core import database_spec, fmt, machine_info, random_scene  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EXTRA_PARTS = [  # four more parts the published database's arms reach in mode 4
    {"name": "p11", "pick_mm": [500, -50], "place_mm": [300, -50]},
    {"name": "p12", "pick_mm": [400, -150], "place_mm": [600, 150]},
    {"name": "p13", "pick_mm": [500, 150], "place_mm": [300, 50]},
    {"name": "p14", "pick_mm": [300, 350], "place_mm": [500, 350]},
]


def scenes(folder: Path) -> dict[str, Path]:
    published = yaml.safe_load((EXAMPLES / "published_10parts.yaml").read_text())
    published |= {"mode": 4, "pieces": published["pieces"] + EXTRA_PARTS}
    paths = {"published 14 parts, mode 4": folder / "published14.yaml"}
    paths["published 14 parts, mode 4"].write_text(yaml.safe_dump(published))
    spec = database_spec("yumi")
    crowded = random_scene(pickplan.load_database(spec), 10, np.random.default_rng([1, 10, 0]), spec, crowded=True)
    paths["crowded 10 parts, mode 4 (yumi)"] = folder / "crowded10.json"
    paths["crowded 10 parts, mode 4 (yumi)"].write_text(
        crowded.model_copy(update={"mode": 4}).model_dump_json(by_alias=True)
    )
    return paths


def wall(argv: list[str]) -> tuple[float, int]:
    start = time.perf_counter()
    code = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    return time.perf_counter() - start, code


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--limits", type=float, nargs="+", default=[1, 2, 5])
    parser.add_argument("--planners", nargs="+", default=["optimal", "fast", "anytime"])
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    cli = [sys.executable, "-m", "pickplan.cli"]
    print({k: v for k, v in machine_info().items()})
    print("| scene | planner | limit s | wall s | over s | exit | no planning s |\n|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="pickplan-limits-") as tmp:
        for name, path in scenes(Path(tmp)).items():
            for _ in range(args.repeat):
                baseline, _ = wall([*cli, "pddl", str(path), "-o", f"{tmp}/pddl"])
                for planner in args.planners:
                    for limit in args.limits:
                        argv = [*cli, "solve", str(path), "-o", f"{tmp}/out", "--planner", planner]
                        seconds, code = wall([*argv, "--time-limit", f"{limit:g}"])
                        print(
                            f"| {name} | {planner} | {limit:g} | {fmt(seconds)} | {fmt(seconds - limit)} | {code} | "
                            f"{fmt(baseline)} |",
                            flush=True,
                        )


if __name__ == "__main__":
    main()
