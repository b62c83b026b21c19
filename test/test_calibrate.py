"""The calibration's machinery on a model whose truth is known in closed form (no simulation): CMA-ES
recovers a hidden parameter within its stated spread, the spread is the Fisher one, a parameter with
no effect is refused and kept at its nominal value in the calibrated file. (On the simulation, through
``origami calibrate``: test_experiments_loop.py; the full synthetic-truth run: bench/calibration_synthetic.py.)"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from origami_ros.experiments.calibrate import (
    Observation, calibrate, chi_square, load_physics, noise_of, write_calibration,
)
from origami_ros.experiments.physics import PARAMETERS, apply_physics
from origami_ros.experiments.simulate import throw_pattern

DESIGNS = [{"fold_angle_deg": 156.0 + k, "arm_length_m": 0.12 + 0.01 * k} for k in range(5)]
SLOPE = 2.0             # m of distance per m of arm length in the stand-in model


class LinearModel:
    """distance = SLOPE x l + tape_offset_m + 1e-6 x horn_mass_kg: the offset shifts every design, the
    horn mass does nothing measurable. Counts its calls as the real predictor counts simulations."""

    simulations = 0

    def predictions(self, observations, values):
        self.simulations += len(observations)
        return np.array([SLOPE * o.design["arm_length_m"] + values.get("tape_offset_m", 0.0)
                         + 1e-6 * values.get("horn_mass_kg", 0.005) for o in observations])


def synthetic(offset: float, noise: float, throws: int, seed: int) -> list[Observation]:
    rng = np.random.default_rng(seed)
    return [Observation(d, tuple(SLOPE * d["arm_length_m"] + offset + rng.normal(0.0, noise, throws)))
            for d in DESIGNS]


def test_a_hidden_offset_is_recovered_within_its_spread_and_a_parameter_without_effect_is_refused(tmp_path):
    truth, noise, throws = 0.03, 0.02, 3
    observations = synthetic(truth, noise, throws, seed=4)
    result = calibrate(observations, ["tape_offset_m", "horn_mass_kg"], generations=12, popsize=6, seed=1,
                       noise_m=noise, predictor=LinearModel())
    offset, horn = result.parameters
    assert offset.identifiable and not horn.identifiable
    # Fisher: sigma_p = sigma / sqrt(total throws) for a parameter that shifts every prediction by itself
    assert offset.spread == pytest.approx(noise / math.sqrt(throws * len(DESIGNS)), rel=1e-6)
    assert abs(offset.value - truth) < 3 * offset.spread
    # the least-squares answer of this linear model is the mean residual: CMA-ES gets there
    residual = np.mean([o.mean_m - SLOPE * o.design["arm_length_m"] for o in observations])
    assert offset.value == pytest.approx(residual, abs=0.1 * offset.spread)
    assert horn.value is None and horn.spread is None and "unidentifiable" in horn.note
    assert result.chi2_after < result.chi2_before and result.rms_after_m < result.rms_before_m
    values = result.values()
    assert values["horn_mass_kg"] == PARAMETERS["horn_mass_kg"].nominal
    report = write_calibration(result, tmp_path)
    text = report.read_text()
    assert "horn_mass_kg | 0.005 kg | refused" in text and "Refused" in text
    data = yaml.safe_load((tmp_path / "calibrated.yaml").read_text())
    assert data["refused"] == ["horn_mass_kg"] and data["material"]["preset"] == "petg_prototype"
    assert load_physics(tmp_path / "calibrated.yaml")["tape_offset_m"] == pytest.approx(offset.value)
    # a pattern names the file and takes its material and creases
    from origami_ros.pattern import pattern_from_dict
    from origami_ros.resources import patterns_dir

    catapult = yaml.safe_load((patterns_dir() / "catapult.yaml").read_text())
    catapult["material"] = {"calibrated": "calibrated.yaml"}
    catapult.pop("creases", None)
    named = pattern_from_dict(catapult, str(tmp_path / "catapult.yaml"))
    assert named.material.young == data["material"]["young"]
    assert named.creases.stiffness == data["creases"]["stiffness"]


def test_noise_is_the_pooled_spread_of_the_throws_and_chi_square_weighs_by_throws():
    observations = [Observation(DESIGNS[0], (0.10, 0.12)), Observation(DESIGNS[1], (0.20, 0.20, 0.23))]
    pooled = math.sqrt((2 * 0.01 ** 2 + (0.01 ** 2 + 0.01 ** 2 + 0.02 ** 2)) / 3)
    assert noise_of(observations) == pytest.approx(pooled)
    assert noise_of([Observation(DESIGNS[0], (0.1,))]) == 0.02
    assert chi_square(np.array([0.11, 0.22]), observations, 0.01) == pytest.approx(0 + 3 * 1.0)


def test_parameters_are_refused_outside_their_physical_bounds_and_change_the_model_inside():
    pattern = throw_pattern(DESIGNS[0])
    with pytest.raises(ValueError, match="outside"):
        apply_physics(pattern, {"fold_width_m": 0.01})
    with pytest.raises(ValueError, match="no physical parameter"):
        apply_physics(pattern, {"gravity": 9.8})
    wider = apply_physics(pattern, {"fold_width_m": 0.002})
    # k = D / w: twice the width, half the stiffness; the elastic limit 2 eps w / t doubles
    assert wider.creases.stiffness == pytest.approx(pattern.creases.stiffness / 2)
    assert wider.creases.elastic_limit == pytest.approx(2 * pattern.creases.elastic_limit)
    stiffer = apply_physics(pattern, {"young_pa": 2.1e9})
    assert stiffer.material.young == 2.1e9 and stiffer.creases.stiffness == pytest.approx(
        pattern.creases.stiffness * 1.05)
