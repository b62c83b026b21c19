"""`origami fold`: folds toward target angles and exits 0 only when they were reached."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from origami_ros.cli import main
from origami_ros.pattern import pattern_from_dict
from origami_ros.sim.folding import fold_pattern

SHEET = {
    "name": "one_crease",
    "key_points": [
        {"name": "a", "x": 0.0, "y": 0.0, "axes": ["x", "y", "z"]},
        {"name": "b", "x": 0.08, "y": 0.0, "axes": ["x", "y", "z"]},
        {"name": "c", "x": 0.08, "y": 0.08, "axes": ["x", "y", "z"]},
        {"name": "d", "x": 0.0, "y": 0.08, "axes": ["x", "y", "z"]},
        {"name": "e", "x": 0.16, "y": 0.0, "axes": ["x", "y", "z"]},
        {"name": "f", "x": 0.16, "y": 0.08, "axes": ["x", "y", "z"]},
    ],
    "lines": [
        {"from": "a", "to": "b", "kind": "boundary"},
        {"from": "b", "to": "c", "kind": "crease", "assignment": "valley", "target_angle_deg": 120.0},
        {"from": "c", "to": "d", "kind": "boundary"}, {"from": "d", "to": "a", "kind": "boundary"},
        {"from": "b", "to": "e", "kind": "boundary"}, {"from": "e", "to": "f", "kind": "boundary"},
        {"from": "f", "to": "c", "kind": "boundary"},
    ],
    "panels": [{"name": "left", "seed": [0.04, 0.04]}, {"name": "right", "seed": [0.12, 0.04]}],
    "material": {"preset": "paper_80gsm"},
}


def _write(tmp_path, data) -> str:
    path = tmp_path / "sheet.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_single_crease_folds_to_the_commanded_fraction_of_its_target():
    report = fold_pattern(pattern_from_dict(SHEET), to=0.75, seconds=2.0)
    assert report.run.stable and report.reached
    assert math.degrees(report.angles_reached[0]) == pytest.approx(90.0, abs=9.0)


def test_fold_exits_zero_when_reached(tmp_path, capsys):
    assert main(["fold", _write(tmp_path, SHEET), "--to", "0.5", "--seconds", "1.5"]) == 0
    assert "target reached" in capsys.readouterr().out


def test_fold_exits_nonzero_with_a_reason_when_not_reached(tmp_path, capsys):
    # a crease far too weak to lift its panel against gravity
    data = copy.deepcopy(SHEET)
    data["lines"][1]["stiffness"] = 1e-5
    assert main(["fold", _write(tmp_path, data), "--to", "1.0", "--seconds", "1.0"]) == 1
    err = capsys.readouterr().err
    assert "target not reached" in err
    assert "--in-air folds without gravity" in err  # folded on the ground: say how to fold as OS does
    assert len(err.strip().splitlines()) == 1


def test_fold_refuses_a_pattern_without_targets(tmp_path, capsys):
    data = copy.deepcopy(SHEET)
    del data["lines"][1]["target_angle_deg"]
    assert main(["fold", _write(tmp_path, data)]) == 2
    assert "no crease has a target angle" in capsys.readouterr().err


def test_the_reason_counts_creases_folded_the_wrong_way():
    from types import SimpleNamespace

    from origami_ros.sim.folding import FoldReport

    commanded = np.radians([90.0, -90.0, 90.0])
    reached = np.radians([80.0, 85.0, -10.0])  # the second and third ended on the other side of flat
    report = FoldReport(0.9, reached, commanded, 0.2, False, SimpleNamespace(stable=True, divergence=None))
    assert report.wrong_side == 2
    assert report.reason.endswith("; 2 of 3 folded the wrong way")
