"""The crease forces of one catapult step: the numpy and MuJoCo formulation (test/test_creases.py's
reference, which the per-step code was until the kernels) against the compiled kernel
(sim/kernels.py), interleaved in one run, best of 7, with MuJoCo's own step for scale.

    MUJOCO_GL=egl .venv/bin/python bench/crease_kernel.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "test"))

import mujoco  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from origami_ros.sim import Simulation  # noqa: E402
from test_creases import _reference_forces  # noqa: E402

CALLS = 2000


def per_call_us(fn) -> float:
    start = time.perf_counter()
    for _ in range(CALLS):
        fn()
    return 1e6 * (time.perf_counter() - start) / CALLS


def main() -> int:
    sim = Simulation.from_pattern(catapult(160.0, 0.18))
    sim.step(400, follow_profile=True)  # the arm in motion, the sphere on it
    state = sim.state()
    best = {"numpy and MuJoCo calls": float("inf"), "compiled kernel": float("inf"), "mj_step": float("inf")}
    for _ in range(7):
        for label, fn in (("numpy and MuJoCo calls", lambda: _reference_forces(sim.creases)),
                          ("compiled kernel", lambda: sim.creases.apply(0.0)),
                          ("mj_step", lambda: mujoco.mj_step(sim.model, sim.data))):
            mujoco.mj_setState(sim.model, sim.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            best[label] = min(best[label], per_call_us(fn))
    print(f"catapult (160 deg, 0.18 m), {len(sim.creases.table.line)} hinge edges, best of 7 x {CALLS} calls\n")
    for label, us in best.items():
        print(f"{label:<24} {us:8.1f} us a step")
    print(f"\ncompiled: {best['numpy and MuJoCo calls'] / best['compiled kernel']:.0f} x faster; the crease forces "
          f"now cost {best['compiled kernel'] / best['mj_step']:.2f} of MuJoCo's step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
