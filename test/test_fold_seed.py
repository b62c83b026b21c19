"""Folding from the flat sheet: the seed that picks the commanded branch, and a drive that stays
inside explicit stepping's limits on thin facets."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from origami_ros.pattern.formats import load_any
from origami_ros.pattern.types import FOLD_CONTROL, Effects, Keyframe
from dense_modes import largest_rate
from origami_ros.sim import Simulation
from origami_ros.sim.folding import (DRIVE_DAMPING_RATIO, DRIVE_OMEGA_DT, SEED_FRACTION, SEED_MAX_STRAIN,
                                     seed_commanded_branch)

# A waterbomb base: diagonals valley, midlines mountain, in SVG user units (Origami Simulator colours)
WATERBOMB_BASE = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
<rect x="0" y="0" width="100" height="100" stroke="#000000" fill="none"/>
<line x1="0" y1="0" x2="100" y2="100" stroke="#0000ff"/><line x1="100" y1="0" x2="0" y2="100" stroke="#0000ff"/>
<line x1="50" y1="0" x2="50" y2="100" stroke="#ff0000"/><line x1="0" y1="50" x2="100" y2="50" stroke="#ff0000"/>
</svg>"""

# Long thin facets whose crease end points sit far from their wing's foot (obtuse triangles): the
# wing-inertia estimate of a crease's inertia is far too large for them, and dampers sized from it
# would damp at about 4 / timestep, where explicit stepping needs under 2.
SLIVERS = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
<polygon points="0,0 100,0 100,2 0,2" stroke="#000000" fill="none"/>
<line x1="0" y1="2" x2="90" y2="0" stroke="#0000ff"/><line x1="90" y1="0" x2="100" y2="2" stroke="#ff00ff"/>
<line x1="90" y1="0" x2="10" y2="2" stroke="#ff0000"/>
</svg>"""


def _load(tmp_path, text: str, name: str):
    path = tmp_path / f"{name}.svg"
    path.write_text(text)
    return load_any(path)


def _scheduled(pattern) -> Simulation:
    pattern = dataclasses.replace(pattern, effects=Effects(contacts=frozenset(), gravity=False),
                                  profile=(Keyframe(0.0, {FOLD_CONTROL: 0.0}), Keyframe(1.0, {FOLD_CONTROL: 1.0})))
    return Simulation.from_pattern(pattern)


def test_seed_starts_every_targeted_crease_on_its_commanded_side(tmp_path):
    sim = _scheduled(_load(tmp_path, WATERBOMB_BASE, "waterbomb_base"))
    creases = sim.creases
    assert np.all(np.abs(creases.angles()) < 1e-9)  # flat before the seed
    scale = seed_commanded_branch(sim, SEED_FRACTION)
    angles = creases.angles()
    wanted = scale * SEED_FRACTION * creases.table.target
    assert np.all(np.sign(angles) == np.sign(wanted))
    # the seed is small: of the order of what was asked, never a fold of its own
    assert np.max(np.abs(angles)) < 3.0 * np.max(np.abs(wanted))
    assert sim.edge_strain() <= SEED_MAX_STRAIN * 1.0001


def test_seed_survives_reset_and_seeding_twice_gives_the_same_start(tmp_path):
    sim = _scheduled(_load(tmp_path, WATERBOMB_BASE, "waterbomb_base"))
    seed_commanded_branch(sim, SEED_FRACTION)
    first = sim.creases.angles().copy()
    for _ in range(50):
        sim.step()
    sim.reset()
    assert np.allclose(sim.creases.angles(), first)
    # seeding again starts from the flat sheet, not from the last seed
    seed_commanded_branch(sim, SEED_FRACTION)
    assert np.allclose(sim.creases.angles(), first)


def test_seed_is_capped_by_the_strain_it_may_cause(tmp_path):
    sim = _scheduled(_load(tmp_path, WATERBOMB_BASE, "waterbomb_base"))
    # a seed of half the fold would stretch edges far beyond the cap if applied in full
    scale = seed_commanded_branch(sim, 0.5, max_strain=1e-4)
    assert scale < 1.0
    assert 0.9e-4 < sim.edge_strain() <= 1e-4


def test_drive_damping_stays_inside_explicit_stepping_on_thin_facets(tmp_path):
    sim = _scheduled(_load(tmp_path, SLIVERS, "slivers"))
    creases = sim.creases
    weights, dampers = creases.stability_limited_drive(DRIVE_OMEGA_DT, DRIVE_DAMPING_RATIO)
    dt = sim.model.opt.timestep
    # the fixture needs the cap: dampers sized from the wing inertia alone would blow up
    uncapped = 2.0 * DRIVE_DAMPING_RATIO * np.sqrt(weights * creases.wing_inertia())
    assert largest_rate(creases, uncapped) * dt > 2.0
    # checked by a dense eigen-solve, not by the power iteration the drive itself uses
    assert largest_rate(creases, weights) * dt ** 2 <= DRIVE_OMEGA_DT ** 2 * 1.01
    assert largest_rate(creases, dampers) * dt <= 2 * DRIVE_DAMPING_RATIO * DRIVE_OMEGA_DT * 1.01

