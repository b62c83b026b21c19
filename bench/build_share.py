"""Where a catapult evaluation's time goes: the pattern, the model builder (panels, mesh, masses,
MJCF text), MuJoCo's compile, the Simulation's set-up, the settling and the episode, over random
designs (CPU time of this process, so other work on the machine does not count).

    MUJOCO_GL=egl .venv/bin/python bench/build_share.py [--designs 40]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import mujoco  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from origami_ros.designs.catapult import CATAPULT  # noqa: E402
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.sim import Simulation, run_episode  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    (t_lo, t_hi), (l_lo, l_hi) = CATAPULT.bounds
    designs = [(float(rng.uniform(t_lo, t_hi)), float(rng.uniform(l_lo, l_hi))) for _ in range(args.designs)]
    parts = dict.fromkeys(("pattern", "builder", "compile", "set-up", "settling", "episode"), 0.0)
    clock = time.process_time
    run_episode(Simulation.from_pattern(catapult(*designs[0])), until_decided=True)  # kernels loaded
    for theta, length in designs:
        t0 = clock()
        pattern = catapult(theta, length)
        t1 = clock()
        built = build_model(pattern)
        t2 = clock()
        mujoco.MjModel.from_xml_string(built.xml)  # the compile alone, timed apart from the set-up
        t3 = clock()
        sim = Simulation(built, settle=False)
        t4 = clock()
        sim.settle()
        t5 = clock()
        run_episode(sim, until_decided=True)
        t6 = clock()
        for key, seconds in zip(parts, (t1 - t0, t2 - t1, t3 - t2, (t4 - t3) - (t3 - t2), t5 - t4, t6 - t5)):
            parts[key] += seconds
    total = sum(parts.values())
    print(f"{args.designs} random catapult designs, {1e3 * total / args.designs:.1f} ms CPU each\n")
    for key, seconds in parts.items():
        print(f"{key:<9} {1e3 * seconds / args.designs:8.2f} ms {100 * seconds / total:6.1f} %")
    build = parts["pattern"] + parts["builder"] + parts["compile"] + parts["set-up"]
    print(f"\nbuild and compile: {100 * build / total:.1f} % of an evaluation (compile {100 * parts['compile'] / total:.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
