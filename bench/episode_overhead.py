"""What an episode costs over the physics it simulates: for the catapult over random designs and for
each example mechanism, the episode's wall time (build and settling included) over two floors
measured on the same steps in the same run:

- the physics floor: a bare loop of the profile, the task's controller (the balancer's), and
  ``Simulation.step`` (the motors' firmware law, the crease forces and ``mj_step``) over the
  episode's steps, settling included: nothing a run could leave out;
- MuJoCo's share of it: the time inside ``mj_step`` in that loop, on the same states: what the
  model would cost if its crease forces and motors ran inside MuJoCo.

Goal: the episode within 1.15 x the physics floor. Each design is timed episode first, then its
two floors, so load from other work on the machine falls on all three alike.

    MUJOCO_GL=egl .venv/bin/python bench/episode_overhead.py [--designs 40] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import mujoco  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from origami_ros.designs.catapult import CATAPULT  # noqa: E402
from origami_ros.pattern import load_pattern  # noqa: E402
from origami_ros.resources import patterns_dir  # noqa: E402
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.sim import Simulation, run_episode  # noqa: E402
from origami_ros.sim.controllers import controller_for  # noqa: E402

GOAL = 1.15


def timed_episode(make_pattern, until_decided: bool) -> tuple[float, float, int, int, Simulation]:
    """(episode wall s, of which building s, settling steps, episode steps, the Simulation)."""
    start = time.perf_counter()
    pattern = make_pattern()
    built = build_model(pattern)
    sim = Simulation(built, settle=False)
    build_s = time.perf_counter() - start
    if pattern.task.settled_start:
        sim.settle()
    report = run_episode(sim, until_decided=until_decided, controller=controller_for(pattern))
    wall = time.perf_counter() - start
    settle_steps = 0 if sim.settling is None else int(round(sim.settling.seconds / sim.model.opt.timestep))
    return wall, build_s, settle_steps, report.steps, sim


def floors(sim: Simulation, steps: int) -> tuple[float, float]:
    """(wall s of ``steps`` bare physics steps from the start pose, of which inside mj_step s)."""
    sim.reset()
    controller = controller_for(sim.pattern)
    inside = 0.0
    clock = time.perf_counter
    start = clock()
    for _ in range(steps):
        sim.apply_profile()
        if controller is not None:
            controller(sim)
        sim._drive_motors()
        if sim.creases is not None:
            sim.creases.apply(sim.fold_target)
        before = clock()
        mujoco.mj_step(sim.model, sim.data)
        inside += clock() - before
    return clock() - start, inside


def measure(make_pattern, until_decided: bool) -> dict:
    wall, build, settle_steps, steps, sim = timed_episode(make_pattern, until_decided)
    total = settle_steps + steps
    physics, inside = floors(sim, total)
    return {"wall": wall, "build": build, "steps": total, "physics": physics, "mujoco": inside}


def row(label: str, runs: list[dict]) -> str:
    wall = sum(r["wall"] for r in runs)
    physics = sum(r["physics"] for r in runs)
    mujoco_s = sum(r["mujoco"] for r in runs)
    build = sum(r["build"] for r in runs)
    steps = sum(r["steps"] for r in runs)
    ratio = wall / physics
    return (f"{label:<22} {len(runs):>4} {steps:>8} {1e3 * wall / len(runs):>9.1f} {100 * build / wall:>7.1f} "
            f"{ratio:>9.3f} {(wall - build) / physics:>9.3f} {wall / mujoco_s:>9.3f} {physics / mujoco_s:>9.3f} "
            f"{1e6 * physics / steps:>8.1f}  "
            f"{'goal met' if ratio <= GOAL else 'goal missed'}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=40, help="random catapult designs (default 40)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cpus visible, load average {os.getloadavg()[0]:.2f}; goal: episode <= {GOAL} x the "
          "physics floor\n")
    header = (f"{'scene':<22} {'runs':>4} {'steps':>8} {'ms/run':>9} {'build%':>7} {'/physics':>9} {'no build':>9} "
              f"{'/mj_step':>9} {'phys/mj':>9} {'us/step':>8}")
    print(header)
    rng = np.random.default_rng(args.seed)
    (t_lo, t_hi), (l_lo, l_hi) = CATAPULT.bounds
    designs = [(float(rng.uniform(t_lo, t_hi)), float(rng.uniform(l_lo, l_hi))) for _ in range(args.designs)]
    measure(lambda: catapult(*designs[0]), True)  # compiled kernels loaded, caches warm
    runs = [measure(lambda d=d: catapult(*d), True) for d in designs]
    print(row(f"catapult x {args.designs}", runs), flush=True)
    for path in sorted(patterns_dir().glob("*.yaml")):
        pattern = load_pattern(path)
        until = pattern.task.kind == "throw"
        print(row(path.stem, [measure(lambda p=pattern: p, until) for _ in range(3)]), flush=True)
    print("\n/physics: the episode (build included) over the bare physics loop of the same steps; no build: the "
          "same without the build;\n/mj_step: the episode over the time inside mj_step; phys/mj: the physics floor "
          "over it (the crease forces, motors and profile on top of MuJoCo's step);\nus/step: the physics floor "
          "per step; build%: the episode's share spent making the pattern and compiling the model")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
