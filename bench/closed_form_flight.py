"""The closed-form flight against the simulated one: on random catapult designs, and on the kicked
sphere of test/test_flight.py, where the sphere flies out of the sheet's reach.

For each design, the same episode (until decided) with the ``closed_form_flight`` effect and with
every effect simulated (``all_effects``): how many flights were handed over, the largest
difference in distance, the steps not simulated, and the wall time of both, in this one run.

    MUJOCO_GL=egl .venv/bin/python bench/closed_form_flight.py [--designs 200] [--preset reference]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "test"))
sys.path.insert(0, str(REPO / "bench"))

from origami_ros.designs import catapult  # noqa: E402
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.model.presets import resolve  # noqa: E402
from origami_ros.pattern import pattern_from_dict  # noqa: E402
from origami_ros.sim import Simulation, run_episode  # noqa: E402
from test_flight import Kicker, kicked_scene  # noqa: E402
from timing import random_designs  # noqa: E402  (bench/timing.py beside this script)


def pair(pattern, preset: str, controller_factory=None) -> tuple:
    """(closed report, full report, closed wall s, full wall s) of one pattern."""
    chosen = resolve(pattern, preset)
    out = []
    for all_effects in (False, True):
        start = time.perf_counter()
        sim = Simulation(build_model(pattern, chosen.settings, chosen.refinement, all_effects=all_effects))
        report = run_episode(sim, until_decided=True,
                             controller=controller_factory() if controller_factory else None)
        out += [report, time.perf_counter() - start]
    return out[0], out[2], out[1], out[3]


def summarize(label: str, runs: list[tuple]) -> None:
    handed = [c for c, _, _, _ in runs if c.flight is not None]
    diffs = [abs(c.metric_values().get("distance_m", 0.0) - f.metric_values().get("distance_m", 0.0))
             for c, f, _, _ in runs]
    skipped = sum(c.flight.steps_skipped for c in handed)
    steps = sum(f.steps for _, f, _, _ in runs)
    closed_s, full_s = sum(r[2] for r in runs), sum(r[3] for r in runs)
    thrown = sum(1 for _, f, _, _ in runs if f.metric_values().get("distance_m", 0.0) > 0)
    print(f"{label:<28} {len(runs):>5} {thrown:>6} {len(handed):>7} {max(diffs):>12.3g} "
          f"{100 * skipped / max(steps, 1):>9.1f} {full_s / closed_s:>9.3f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=200)
    parser.add_argument("--preset", default="reference")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cpus visible, load average {os.getloadavg()[0]:.2f}; preset {args.preset}\n")
    print(f"{'scene':<28} {'runs':>5} {'thrown':>6} {'handed':>7} {'max |dd| m':>12} {'skipped%':>9} {'speed-up':>9}")
    kicked = pattern_from_dict(kicked_scene())
    pair(kicked, args.preset, Kicker)  # compiled kernels loaded before anything is timed
    summarize("kicked sphere (test scene)", [pair(kicked, args.preset, Kicker) for _ in range(3)])
    runs = []
    for k, design in enumerate(random_designs(args.designs, args.seed)):
        runs.append(pair(catapult(*design), args.preset))
        if (k + 1) % 20 == 0:
            print(f"  ... {k + 1} of {args.designs} designs", file=sys.stderr, flush=True)
    summarize(f"catapult x {args.designs}", runs)
    print("\nhanded: flights given to the closed form; max |dd|: largest distance difference against the "
          "simulated flight;\nskipped%: the share of the full runs' steps not simulated; speed-up: full over "
          "closed wall time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
