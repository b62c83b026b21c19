"""What an episode costs over the physics it simulates: for the catapult over random designs and for
each example mechanism, the episode's wall time (build and settling included) over two floors
measured on the same steps in the same run:

- the physics floor: a bare loop of the profile, the task's controller (the balancer's), and
  ``Simulation.step`` (the motors' firmware law, the crease forces and ``mj_step``) over the
  episode's own steps: the settling's from the pose as built, then the episode's from the settled
  start; nothing a run could leave out;
- the compiled floor: the same steps in chunks inside MuJoCo (``Simulation.step``: the profile, the
  motors and the crease forces in the compiled callback of ``sim.chunks``), no Python per step;
- MuJoCo's share of it: the time inside ``mj_step`` in the bare loop, on the same states.

Goal: the episode within 1.15 x the physics floor. Times are this process's CPU time
(``time.process_time``), so other work on the machine does not count; each design is timed
episode first, then its floors, ``--repeats`` times, and the fastest of each is kept.

    MUJOCO_GL=egl .venv/bin/python bench/episode_overhead.py [--designs 40] [--seed 0] [--png docs/img/episode_overhead.png]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import mujoco  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from timing import random_designs  # noqa: E402  (bench/timing.py beside this script)
from origami_ros.pattern import load_pattern  # noqa: E402
from origami_ros.resources import patterns_dir  # noqa: E402
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.sim import Simulation, run_episode  # noqa: E402
from origami_ros.sim.controllers import controller_for  # noqa: E402

GOAL = 1.15


CLOCK = time.process_time


def timed_episode(make_pattern, until_decided: bool) -> tuple[float, float, int, int, Simulation]:
    """(episode CPU s, of which building s, settling steps, episode steps, the Simulation)."""
    start = CLOCK()
    pattern = make_pattern()
    built = build_model(pattern)
    sim = Simulation(built, settle=False)
    build_s = CLOCK() - start
    if pattern.task.settled_start:
        sim.settle()
    report = run_episode(sim, until_decided=until_decided, controller=controller_for(pattern))
    wall = CLOCK() - start
    settle_steps = 0 if sim.settling is None else int(round(sim.settling.seconds / sim.model.opt.timestep))
    return wall, build_s, settle_steps, report.steps, sim


def _from_as_built(sim: Simulation) -> np.ndarray | None:
    """Reset ``sim`` to its pose as built (before settling), as ``settle`` starts; the settled start
    to put back after (None: it has none)."""
    settled = getattr(sim, "_settled_state", None)
    sim._settled_state = None
    sim.reset()
    return settled


def floor_loop(sim: Simulation, settle_steps: int, steps: int, time_mj_step: bool) -> float:
    """CPU s of the bare physics steps of the episode's own two phases: ``settle_steps`` from the pose
    as built with every target held (the settling), then ``steps`` from the settled start with the
    profile and controller (the episode). With time_mj_step, only the time inside mj_step (the
    clock read around each call then lands outside what is summed)."""
    controller = controller_for(sim.pattern)
    m, d = sim.model, sim.data
    inside = 0.0
    start = CLOCK()
    for phase, count in (("settle", settle_steps), ("episode", steps)):
        if phase == "settle":
            settled = _from_as_built(sim)
        else:
            sim._settled_state = settled
            sim.reset()
        for _ in range(count):
            if phase == "episode":
                sim.apply_profile()
                if controller is not None:
                    controller(sim)
            sim._drive_motors()
            if sim.creases is not None:
                sim.creases.apply(sim.fold_target)
            if time_mj_step:
                before = CLOCK()
                mujoco.mj_step(m, d)
                inside += CLOCK() - before
            else:
                mujoco.mj_step(m, d)
    return inside if time_mj_step else CLOCK() - start


def compiled_floor(sim: Simulation, settle_steps: int, steps: int) -> float:
    """CPU s of the same two phases in chunks inside MuJoCo (``Simulation.step``, which runs the
    profile, the motors and the crease forces in the compiled callback): the physics with no Python
    per step; NaN where the model steps the per-step way (a closed-loop controller, RK4, staged
    folds)."""
    if controller_for(sim.pattern) is not None or sim.chunk_stepper() is None:
        return float("nan")
    start = CLOCK()
    settled = _from_as_built(sim)
    sim.step(settle_steps)
    sim._settled_state = settled
    sim.reset()
    sim.step(steps, follow_profile=True)
    return CLOCK() - start


def floors(sim: Simulation, settle_steps: int, steps: int) -> tuple[float, float, float]:
    """(CPU s of the bare physics loop, of which inside mj_step s, of the compiled floor)."""
    return (floor_loop(sim, settle_steps, steps, False), floor_loop(sim, settle_steps, steps, True),
            compiled_floor(sim, settle_steps, steps))


def measure(make_pattern, until_decided: bool, repeats: int) -> dict:
    """The fastest of ``repeats`` interleaved timings of the episode and of its floors."""
    runs = []
    for _ in range(repeats):
        wall, build, settle_steps, steps, sim = timed_episode(make_pattern, until_decided)
        total = settle_steps + steps
        physics, inside, compiled = floors(sim, settle_steps, steps)
        runs.append((wall, build, physics, inside, compiled))
    wall, build, physics, inside, compiled = (min(column) for column in zip(*runs))
    return {"wall": wall, "build": build, "steps": total, "physics": physics, "mujoco": inside,
            "compiled": compiled}


def ratios(runs: list[dict]) -> tuple[float, float, float]:
    """(episode over the physics floor, the same without the build, the floor over mj_step alone)."""
    wall, physics = sum(r["wall"] for r in runs), sum(r["physics"] for r in runs)
    build, mujoco_s = sum(r["build"] for r in runs), sum(r["mujoco"] for r in runs)
    return wall / physics, (wall - build) / physics, physics / mujoco_s


def compiled_ratios(runs: list[dict]) -> tuple[float, float, float]:
    """(episode over the compiled floor, the same without the build, the compiled floor over mj_step)."""
    wall, compiled = sum(r["wall"] for r in runs), sum(r["compiled"] for r in runs)
    build, mujoco_s = sum(r["build"] for r in runs), sum(r["mujoco"] for r in runs)
    return wall / compiled, (wall - build) / compiled, compiled / mujoco_s


def plot(path: str, rows: list[tuple[str, tuple[float, ...]]]) -> None:
    """Bars per scene: the episode over its physics floor with and without the build, over the
    compiled floor with it, and the goal. rows: (label, ratios() + compiled_ratios())."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [label for label, _ in rows]
    y = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(7, 0.45 * len(rows) + 2.0))
    ax.barh(y - 0.27, [r[0] for _, r in rows], 0.27, label="episode / physics floor (build included)")
    ax.barh(y, [r[1] for _, r in rows], 0.27, label="episode / physics floor (build left out)")
    ax.barh(y + 0.27, [r[3] for _, r in rows], 0.27, label="episode / compiled floor (build included)")
    ax.axvline(GOAL, color="red", lw=1, label=f"goal {GOAL} x")
    ax.axvline(1.0, color="black", lw=0.8)
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    ax.set_xlabel("CPU time over the physics floor of the same steps")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    ax.set_xlim(0, max(2.0, max(max(r[0], r[3]) for _, r in rows if np.isfinite(r[3])) + 0.1))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def row(label: str, runs: list[dict]) -> str:
    wall, build = sum(r["wall"] for r in runs), sum(r["build"] for r in runs)
    physics, mujoco_s = sum(r["physics"] for r in runs), sum(r["mujoco"] for r in runs)
    steps = sum(r["steps"] for r in runs)
    ratio, no_build, physics_over_mujoco = ratios(runs)
    over_compiled, over_compiled_no_build, compiled_over_mujoco = compiled_ratios(runs)
    return (f"{label:<22} {len(runs):>4} {steps:>8} {1e3 * wall / len(runs):>9.1f} {100 * build / wall:>7.1f} "
            f"{ratio:>9.3f} {no_build:>9.3f} {over_compiled:>9.3f} {over_compiled_no_build:>9.3f} "
            f"{wall / mujoco_s:>9.3f} {physics_over_mujoco:>9.3f} {compiled_over_mujoco:>9.3f} "
            f"{1e6 * physics / steps:>8.1f}  {'goal met' if ratio <= GOAL else 'goal missed'}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=40, help="random catapult designs (default 40)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3, help="timings of each, the fastest kept (default 3)")
    parser.add_argument("--png", help="also plot the ratios into this PNG")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cpus visible, load average {os.getloadavg()[0]:.2f}; goal: episode <= {GOAL} x the "
          "physics floor\n")
    header = (f"{'scene':<22} {'runs':>4} {'steps':>8} {'ms/run':>9} {'build%':>7} {'/physics':>9} {'no build':>9} "
              f"{'/compiled':>9} {'no build':>9} {'/mj_step':>9} {'phys/mj':>9} {'comp/mj':>9} {'us/step':>8}")
    print(header)
    designs = random_designs(args.designs, args.seed)
    measure(lambda: catapult(*designs[0]), True, 1)  # compiled kernels loaded, caches warm
    runs = [measure(lambda d=d: catapult(*d), True, args.repeats) for d in designs]
    print(row(f"catapult x {args.designs}", runs), flush=True)
    plotted = [(f"catapult x {args.designs}", ratios(runs) + compiled_ratios(runs))]
    for path in sorted(patterns_dir().glob("*.yaml")):
        pattern = load_pattern(path)
        until = pattern.task.kind == "throw"
        runs = [measure(lambda p=pattern: p, until, args.repeats)]
        print(row(path.stem, runs), flush=True)
        plotted.append((path.stem, ratios(runs) + compiled_ratios(runs)))
    print("\n/physics: the episode (build included) over the bare physics loop of the same steps; no build: the "
          "same without the build;\n/compiled: the episode over the same physics in chunks inside MuJoCo (no Python "
          "per step; nan: a model that steps the per-step way);\n/mj_step: the episode over the time inside mj_step; "
          "phys/mj and comp/mj: the two floors over it (the crease forces, motors and profile on top of MuJoCo's "
          "step);\nus/step: the physics floor per step; build%: the episode's share spent making the pattern and "
          "compiling the model")
    if args.png:
        plot(args.png, plotted)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
