"""Calibration on synthetic truth: "measured" throws made by the simulation with hidden parameter
values and 2 cm of noise, fitted by `origami calibrate`'s code, checked on held-out designs.

    MUJOCO_GL=egl .venv/bin/python bench/calibration_synthetic.py [--preset default] [--out DIR]

- Truth: a fold strip 1.6 mm wide (nominal 1 mm), a tape whose zero lies 3 cm behind the sphere's
  start, horns of 8 g (nominal 5 g). Five designs inside the band that throws (docs/catapult_study.md),
  three throws each, each throw the simulated distance plus Gaussian noise of 2 cm (seeded).
- Fit: fold_width_m, tape_offset_m and horn_mass_kg with CMA-ES from the nominal values.
- Check: three held-out designs, "measured" the same way, against the calibrated model's prediction.
Prints the report and writes it (report.md, calibration.json, calibrated.yaml, heldout.json) to --out.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from origami_ros.experiments.calibrate import Observation, Predictor, calibrate, write_calibration

TRUTH = {"fold_width_m": 0.0016, "tape_offset_m": 0.03, "horn_mass_kg": 0.008}
NOISE_M = 0.02
THROWS = 3
FIT = [(156.0, 0.14), (157.0, 0.16), (158.0, 0.18), (159.0, 0.15), (160.0, 0.17)]
HELD_OUT = [(156.5, 0.17), (158.5, 0.13), (161.0, 0.16)]


def measured(predictor: Predictor, designs, rng) -> list[Observation]:
    out = []
    for theta, length in designs:
        design = {"fold_angle_deg": theta, "arm_length_m": length}
        truth = predictor.distance(design, TRUTH)
        out.append(Observation(design, tuple(float(v) for v in truth + rng.normal(0.0, NOISE_M, THROWS))))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--generations", type=int, default=12)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--out", default="results/calibration_synthetic")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    truth_predictor = Predictor(args.preset)
    fit, held_out = measured(truth_predictor, FIT, rng), measured(truth_predictor, HELD_OUT, rng)
    start = time.perf_counter()
    result = calibrate(fit, list(TRUTH), preset=args.preset, generations=args.generations, seed=args.seed,
                       noise_m=NOISE_M,
                       callback=lambda g: print(f"generation {g.generation}: chi-square {-g.best.score:.3f}",
                                                flush=True))
    wall = time.perf_counter() - start
    report = write_calibration(result, args.out)
    print(report.read_text())
    print(f"fit: {wall:.0f} s wall, {result.simulations} simulated throws")
    print("\n| parameter | hidden | fitted | spread | |fitted - hidden| / spread |\n| --- | --- | --- | --- | --- |")
    for p in result.parameters:
        if p.identifiable:
            print(f"| {p.name} | {TRUTH[p.name]:.4g} | {p.value:.4g} | {p.spread:.3g} | "
                  f"{abs(p.value - TRUTH[p.name]) / p.spread:.2f} |")
        else:
            print(f"| {p.name} | {TRUTH[p.name]:.4g} | refused | | |")
    calibrated, nominal = result.values(), {}
    standard_error = NOISE_M / math.sqrt(THROWS)
    rows = []
    print("\n| held-out design | measured mean (cm) | calibrated (cm) | nominal (cm) | |error| / standard error |")
    print("| --- | --- | --- | --- | --- |")
    for o in held_out:
        after = Predictor(args.preset).distance(o.design, calibrated)
        before = truth_predictor.distance(o.design, nominal)
        rows.append({"design": dict(o.design), "measured_mean_m": o.mean_m, "calibrated_m": after, "nominal_m": before})
        print(f"| theta {o.design['fold_angle_deg']:.1f} deg, l {100 * o.design['arm_length_m']:.0f} cm | "
              f"{100 * o.mean_m:.2f} | {100 * after:.2f} | {100 * before:.2f} | "
              f"{abs(after - o.mean_m) / standard_error:.2f} |")
    (Path(args.out) / "heldout.json").write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
