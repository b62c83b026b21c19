"""Where a catapult evaluation's time goes: the pattern, the model builder (panels, mesh, masses,
MJCF text), MuJoCo's compile, the Simulation's set-up, the settling and the episode, over random
designs (CPU time of this process, so other work on the machine does not count). Then what a kept
``mujoco.MjSpec`` would save of the compile: the default catapult compiled from its MJCF text, parsed
alone, and compiled and recompiled from a spec kept between designs (fastest of 30 each).

    MUJOCO_GL=egl .venv/bin/python bench/build_share.py [--designs 40]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import mujoco  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from timing import random_designs  # noqa: E402  (bench/timing.py beside this script)
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.sim import Simulation, run_episode  # noqa: E402


def mjspec_costs(repeats: int = 30) -> dict[str, float]:
    """CPU s, fastest of ``repeats``, of compiling the default catapult four ways: from its MJCF text
    (what Simulation does), the parse alone, and a kept MjSpec's compile and recompile."""
    xml = build_model(catapult()).xml
    spec = mujoco.MjSpec.from_string(xml)
    model = spec.compile()
    data = mujoco.MjData(model)
    ways = {"MjModel.from_xml_string(xml)": lambda: mujoco.MjModel.from_xml_string(xml),
            "MjSpec.from_string(xml), the parse": lambda: mujoco.MjSpec.from_string(xml),
            "spec.compile() of a kept spec": spec.compile,
            "spec.recompile(model, data)": lambda: spec.recompile(model, data)}
    best = {}
    for name, way in ways.items():
        times = []
        for _ in range(repeats):
            start = time.process_time()
            way()
            times.append(time.process_time() - start)
        best[name] = min(times)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    designs = random_designs(args.designs, args.seed)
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
    print("\nthe default catapult's compile, fastest of 30:")
    for name, seconds in mjspec_costs().items():
        print(f"  {name:<38} {1e3 * seconds:6.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
