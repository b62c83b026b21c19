"""The catapult study's wall time on this checkout against an earlier revision, back to back.

Checks the earlier revision out into a temporary git worktree, then runs the same ``origami``
command (a sweep of a grid, or CMA-ES runs) with each code base in turn, alternating ``--repeats``
times so that load from other work falls on both alike, each into a fresh result folder, and prints
the wall times and their ratio, and whether the two found the same designs and distances. Both run
in this Python environment (the earlier code is put first on PYTHONPATH), so only the code differs.

    MUJOCO_GL=egl .venv/bin/python bench/before_after.py --before REV sweep --grid 12x10 --workers 2
    MUJOCO_GL=egl .venv/bin/python bench/before_after.py --before REV optimize --runs 3 --generations 20 --workers 2
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "bench"))
from timing import revision_tree  # noqa: E402  (bench/timing.py beside this script)


def timed(source: Path, command: list[str], out: Path) -> float:
    """Wall s of ``origami COMMAND --out OUT`` run from the code at ``source``."""
    env = dict(os.environ, PYTHONPATH=str(source), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "origami_ros.cli", *command, "--out", str(out)], env=env, check=True,
                   cwd=source, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def results(out: Path) -> list[tuple] | None:
    """What a run found, wall times left out: the sweep's rows or CMA-ES's candidates (None: neither)."""
    if (out / "sweep.csv").exists():
        with open(out / "sweep.csv", newline="") as f:
            return sorted((r["fold_angle_deg"], r["arm_length_m"], r["distance_m"], r["stable"], r["launched"])
                          for r in csv.DictReader(f))
    if (out / "optimize.json").exists():
        data = json.loads((out / "optimize.json").read_text())
        return [(c["fold_angle_deg"], c["arm_length_m"], c["distance_m"], c["stable"], c["launched"])
                for run in data["runs"] for g in run["generations"] for c in g["candidates"]]
    return None


def compare(before: list[tuple] | None, after: list[tuple] | None) -> str:
    """One line: whether both found the same (distances to 1e-9 m)."""
    if before is None or after is None or len(before) != len(after):
        return "results: not comparable"
    far = [(b, a) for b, a in zip(before, after)
           if b[:2] != a[:2] or b[3:] != a[3:] or abs(float(b[2]) - float(a[2])) > 1e-9]
    best = max(float(a[2]) for a in after)
    return (f"results: {len(after)} designs, {len(far)} differ (distance beyond 1e-9 m, or stable/launched); "
            f"{sum(float(a[2]) > 0 for a in after)} throw, the best {100 * best:.1f} cm")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", required=True, help="the earlier git revision")
    parser.add_argument("--repeats", type=int, default=1, help="alternating runs of each (default 1)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the origami subcommand and its options")
    args = parser.parse_args()
    if not args.command:
        parser.error("give the origami subcommand to time, e.g. sweep --grid 12x10 --workers 2")
    with tempfile.TemporaryDirectory() as tmp, revision_tree(args.before) as before:
        times: dict[str, list[float]] = {"before": [], "after": []}
        for k in range(args.repeats):
            for label, source in (("before", before), ("after", REPO)):
                wall = timed(source, args.command, Path(tmp) / f"{label}{k}")
                times[label].append(wall)
                print(f"{label:<7} run {k + 1}: {wall:8.1f} s", flush=True)
            print(compare(results(Path(tmp) / f"before{k}"), results(Path(tmp) / f"after{k}")), flush=True)
    b, a = statistics.median(times["before"]), statistics.median(times["after"])
    print(f"\norigami {' '.join(args.command)}\nbefore ({args.before}) {b:.1f} s, after {a:.1f} s: "
          f"{b / a:.2f} x faster (median of {args.repeats}; load average {os.getloadavg()[0]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
