"""The experiment loop on the emulator, as a user with two motors runs it: `origami trial --mode
hardware --emulate` for two designs with given distances, then `origami compare` and `origami
calibrate`. The typed distances are the simulation's own plus a 2.5 cm tape offset, so the comparison
has a known answer and the calibration a known truth. Also the paper's table from its own numbers."""

from __future__ import annotations

import json
import math

import pytest
import yaml

from origami_ros.experiments.calibrate import Predictor
from origami_ros.experiments.compare import DesignComparison, rank_agreement
from ros_harness import domain_for_this_run
from test_experiments_trial import origami

DESIGNS = ({"fold_angle_deg": 160.0, "arm_length_m": 0.18}, {"fold_angle_deg": 157.0, "arm_length_m": 0.13})
OFFSET_M = 0.025


def test_trial_compare_and_calibrate_on_the_emulator(tmp_path):
    domain = domain_for_this_run(170)
    predictor = Predictor("fast")
    simulated = [predictor.distance(d, {}) for d in DESIGNS]
    assert all(s > 0.1 for s in simulated)
    trials = []
    for k, (design, sim) in enumerate(zip(DESIGNS, simulated)):
        typed = [f"{100 * (sim + OFFSET_M + e):.2f}" for e in (-0.003, 0.003)]
        folder = tmp_path / f"design{k}"
        done = origami(["trial", "--mode", "hardware", "--emulate", "--design",
                        *(f"{n}={v}" for n, v in design.items()), "--throws", "2", "--distances", *typed,
                        "--out", str(folder)], domain)
        assert done.returncode == 0, done.stderr
        trials.append(str(folder))

    done = origami(["compare", *trials, "--out", str(tmp_path / "compare"), "--preset", "fast"], domain)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "compare" / "comparison.json").read_text())
    for row, sim in zip(data["designs"], simulated):
        assert row["sim_ideal_m"] == pytest.approx(sim)
        assert row["real_mean_m"] == pytest.approx(sim + OFFSET_M, abs=1e-4)
        assert row["real_std_m"] == pytest.approx(0.006 / math.sqrt(2), abs=1e-4)
        # the emulated horns did what the simulated ones are told: the replay throws as the profile does
        assert row["sim_replay_m"] == pytest.approx(sim, abs=0.01)
        assert row["ideal_diff_pct"] == pytest.approx(100 * OFFSET_M / (sim + OFFSET_M), abs=0.1)
    assert data["rank_agreement"]["ideal"]["spearman"] == pytest.approx(1.0)
    for name in ("horn_angles.png", "distances.png"):
        assert (tmp_path / "compare" / name).stat().st_size > 1000, name
    assert "| design0 | 160.0 | 18.0 |" in (tmp_path / "compare" / "report.md").read_text()

    done = origami(["calibrate", *trials, "--params", "tape_offset_m,sphere_friction", "--out",
                    str(tmp_path / "calibrate"), "--preset", "fast", "--generations", "2", "--popsize", "4"], domain)
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "calibrate" / "calibration.json").read_text())
    offset, friction = result["parameters"]
    assert offset["identifiable"] and abs(offset["value"] - OFFSET_M) < 2 * offset["spread"]
    assert not friction["identifiable"] and friction["value"] is None
    assert result["rms_after_m"] < result["rms_before_m"]
    calibrated = yaml.safe_load((tmp_path / "calibrate" / "calibrated.yaml").read_text())
    assert calibrated["refused"] == ["sphere_friction"]
    assert calibrated["physics"]["tape_offset_m"] == pytest.approx(offset["value"])

    done = origami(["calibrate", trials[0], "--params", "gravity,tape_offset_m", "--out", str(tmp_path / "x")],
                   domain, timeout=60)
    assert done.returncode == 2 and "no physical parameter 'gravity'" in done.stderr
    done = origami(["compare", str(tmp_path), "--out", str(tmp_path / "y")], domain, timeout=60)
    assert done.returncode == 2 and "trial.json" in done.stderr and "Traceback" not in done.stderr


def test_the_papers_table_comes_out_of_its_own_numbers():
    paper = [("initial", 10.84, 30.80, 64.8), ("8th gen", 42.77, 52.90, 19.1), ("optimal", 47.17, 57.00, 17.2)]
    rows = [DesignComparison(label, {}, 3, real / 100, 0.0, sim / 100, "", sim / 100, ()) for label, sim, real, _ in paper]
    assert [round(r.ideal_diff_pct, 1) for r in rows] == [p[3] for p in paper]
    agreement = rank_agreement([p[1] for p in paper], [p[2] for p in paper])
    assert agreement.spearman == pytest.approx(1.0) and agreement.kendall == pytest.approx(1.0)
    swapped = rank_agreement([10.84, 47.17, 42.77], [30.80, 52.90, 57.00])
    assert swapped.spearman == pytest.approx(0.5) and swapped.kendall == pytest.approx(1 / 3)
