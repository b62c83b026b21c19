"""Real crease patterns from other tools fold to at least 80 % of their target angles within 3 s.

The command is 90 % of each crease's target; getting 90 % of the way there means reaching at
least 81 % of the target, without NaN, MuJoCo warnings, torn panels or a crease on the wrong side.
The sheets fold in the air (no gravity, no contact), as in Origami Simulator, whose library most of
them come from; on the ground several stop short (docs/corpus.md). The pattern that does not yet
fold is listed in NOT_YET_FOLDING with what happens; it is measured by bench/corpus_fold.py rather
than here, since one fold of it costs about 15 minutes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dense_modes import largest_rate
from origami_ros.pattern.formats import load_any
from origami_ros.pattern.types import FOLD_CONTROL, Keyframe
from origami_ros.sim import Simulation
from origami_ros.sim.folding import (DRIVE_DAMPING_RATIO, DRIVE_OMEGA_DT, MIN_JUDGED_ANGLE, REACHED_FRACTION,
                                     SEED_FRACTION, fold_pattern, seed_commanded_branch)

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "corpus"
FOLDING = ["origamisimulator/simpleVertex.svg", "origamisimulator/squareBase.svg", "origamisimulator/birdBase.svg",
           "origamisimulator/miura-ori.svg", "origamisimulator/waterbomb.svg", "origamisimulator/hypar.svg",
           "fold/diagonal-cp.fold"]
NOT_YET_FOLDING = {
    "origamisimulator/BoxPleatPyramid.fold": "stable and warning-free (test_large_pattern.py) but frustrated: its "
                                             "grid vertices fold about one line at a time, so folding every crease "
                                             "at once gets 57 % of the way in 3 s, with 312 creases pushed to the "
                                             "wrong side (bench/corpus_fold.py --large, about 15 min)",
}


@pytest.mark.parametrize("name", FOLDING)
def test_corpus_pattern_folds_to_80_percent_of_its_targets(name):
    path = CORPUS / name
    if not path.exists():
        pytest.skip(f"corpus not found at {CORPUS}")
    report = fold_pattern(load_any(path), to=0.9, seconds=3.0, in_air=True)
    assert report.run.stable, report.reason
    assert report.run.warnings == {}
    assert report.run.max_edge_strain < 0.05
    assert report.fraction >= REACHED_FRACTION, report.reason
    # no crease ends on the wrong side of flat: unseeded, 20 of the waterbomb's did
    assert report.wrong_side == 0, f"{report.wrong_side} creases folded the wrong way"


def _scheduled(name: str) -> Simulation:
    """The corpus pattern ``name`` as a Simulation with a fold schedule (skips without the corpus)."""
    path = CORPUS / name
    if not path.exists():
        pytest.skip(f"corpus not found at {CORPUS}")
    return Simulation.from_pattern(dataclasses.replace(load_any(path), profile=(
        Keyframe(0.0, {FOLD_CONTROL: 0.0}), Keyframe(1.0, {FOLD_CONTROL: 1.0}))))


@pytest.mark.parametrize("name", FOLDING)
def test_corpus_drive_stays_inside_explicit_stepping(name):
    creases = _scheduled(name).creases
    weights, dampers = creases.stability_limited_drive(DRIVE_OMEGA_DT, DRIVE_DAMPING_RATIO)
    dt = creases.model.opt.timestep
    # by a dense eigen-solve, independent of the drive's own power iteration
    assert largest_rate(creases, weights) * dt ** 2 <= DRIVE_OMEGA_DT ** 2 * 1.01
    # unbounded, hypar's dampers reached 33 / timestep and tore it apart within seven steps
    assert largest_rate(creases, dampers) * dt <= 2 * DRIVE_DAMPING_RATIO * DRIVE_OMEGA_DT * 1.01


def test_every_corpus_pattern_is_accounted_for():
    if not CORPUS.exists():
        pytest.skip(f"corpus not found at {CORPUS}")
    on_disk = {str(p.relative_to(CORPUS)) for p in CORPUS.rglob("*") if p.suffix in (".svg", ".fold")}
    refused_at_import = {"fold/simple.fold", "fold/squaretwist.fold"}  # folded forms: test_corpus_import.py
    assert on_disk == set(FOLDING) | set(NOT_YET_FOLDING) | refused_at_import


@pytest.mark.parametrize("name", FOLDING + ["origamisimulator/BoxPleatPyramid.fold"])
def test_the_seed_starts_every_crease_its_own_way_except_on_the_box_pleat(name):
    sim = _scheduled(name)
    seed_commanded_branch(sim, SEED_FRACTION)
    creases = sim.creases
    judged = np.abs(creases.table.target) >= MIN_JUDGED_ANGLE  # NaN compares False
    started = np.sign(creases.angles()[judged]) != np.sign(creases.table.target[judged])
    if name in NOT_YET_FOLDING:
        # grid vertices that fold both their lines: no flat-panel start suits every crease
        assert started.sum() > 0.1 * judged.sum()
    else:
        assert started.sum() == 0
