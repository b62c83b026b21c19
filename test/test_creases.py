"""Crease mechanics checked against physics: statics, rest angle, damping ratio, and the gradient."""

from __future__ import annotations

import math

import numpy as np
import pytest

from origami_ros.pattern import pattern_from_dict
from origami_ros.sim import Simulation
from origami_ros.sim.creases import fold_angles_and_gradients

# A fixed base panel and a flap hinged on the crease x = 0 (from (0, 0) to (0, W)); the flap's far
# corners carry the tip mass, the panels themselves are nearly massless.
W = 0.05          # crease length, m
A = 0.05          # flap width: crease to tip corners, m
TIP_MASS = 0.005  # kg at each far corner
HEIGHT = 0.5      # m above the ground, so the flap swings freely


def flap(stiffness: float, damping: float = 0.0, rest_deg: float | None = None, gravity: bool = True,
         start_deg: float = 0.0) -> dict:
    c, s = math.cos(math.radians(start_deg)), math.sin(math.radians(start_deg))
    tip = lambda y: [A * c, y, HEIGHT + A * s]  # noqa: E731
    line = {"from": "c0", "to": "c1", "kind": "crease", "assignment": "valley", "stiffness": stiffness,
            "damping": damping}
    if rest_deg is not None:
        line["rest_angle_deg"] = rest_deg
    return {
        "name": "flap",
        "key_points": [
            {"name": "b0", "x": -A, "y": 0.0, "z": HEIGHT, "axes": []},
            {"name": "c0", "x": 0.0, "y": 0.0, "z": HEIGHT, "axes": []},
            {"name": "c1", "x": 0.0, "y": W, "z": HEIGHT, "axes": []},
            {"name": "b1", "x": -A, "y": W, "z": HEIGHT, "axes": []},
            {"name": "t0", "x": A, "y": 0.0, "position": tip(0.0), "axes": ["x", "y", "z"], "mass": TIP_MASS},
            {"name": "t1", "x": A, "y": W, "position": tip(W), "axes": ["x", "y", "z"], "mass": TIP_MASS},
        ],
        "lines": [
            {"from": "b0", "to": "c0", "kind": "boundary"}, line,
            {"from": "c1", "to": "b1", "kind": "boundary"}, {"from": "b1", "to": "b0", "kind": "boundary"},
            {"from": "c0", "to": "t0", "kind": "boundary"}, {"from": "t0", "to": "t1", "kind": "boundary"},
            {"from": "t1", "to": "c1", "kind": "boundary"},
        ],
        "panels": [{"name": "base", "seed": [-A / 2, W / 2]}, {"name": "flap", "seed": [A / 2, W / 2]}],
        # stiff faces, so the flap turns as one piece about the crease
        "material": {"areal_density": 1e-6, "young": 2.0e+9, "thickness": 0.002},
        "simulation": {"gravity": [0.0, 0.0, -9.81 if gravity else 0.0], "min_key_point_mass": 1e-7},
    }


def bisect(f, lo: float, hi: float) -> float:
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(lo) * f(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def settle(sim: Simulation, seconds: float) -> np.ndarray:
    angles = []
    while sim.time < seconds:
        sim.step()
        angles.append(sim.fold_angles()[0])
    return np.array(angles)


def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(4, 3))
    vertices = np.array([[0, 1, 2, 3]])
    _, grad = fold_angles_and_gradients(x, vertices)
    h = 1e-6
    for v in range(4):
        for k in range(3):
            xp, xm = x.copy(), x.copy()
            xp[v, k] += h
            xm[v, k] -= h
            numeric = (fold_angles_and_gradients(xp, vertices)[0] - fold_angles_and_gradients(xm, vertices)[0]) / (2 * h)
            assert grad[0, v, k] == pytest.approx(numeric[0], rel=1e-5, abs=1e-7)


def test_valley_is_positive():
    # raising the flap's far edge folds the sheet upward: a valley seen from above
    sim = Simulation.from_pattern(pattern_from_dict(flap(0.0, start_deg=30.0)))
    assert sim.fold_angles()[0] == pytest.approx(math.radians(30.0), abs=1e-9)


def test_tip_mass_settles_where_stiffness_balances_gravity():
    k = 2.0  # N/rad per metre of crease
    sim = Simulation.from_pattern(pattern_from_dict(flap(k, damping=0.02, rest_deg=0.0)))
    angles = settle(sim, 3.0)
    torque_per_rad = k * W
    weight_torque = 2 * TIP_MASS * 9.81 * A
    # the flap droops (a mountain fold, negative): k W |rho| = 2 m g A cos(rho)
    predicted = -bisect(lambda r: torque_per_rad * r - weight_torque * math.cos(r), 0.0, math.pi / 2)
    assert angles[-1] == pytest.approx(predicted, rel=0.05)
    assert np.std(angles[-200:]) < 1e-3  # settled, not oscillating


def test_released_crease_returns_to_its_rest_angle():
    sim = Simulation.from_pattern(pattern_from_dict(flap(1.0, damping=0.01, rest_deg=60.0, gravity=False)))
    angles = settle(sim, 2.0)
    assert angles[0] == pytest.approx(0.0, abs=1e-6)
    assert angles[-1] == pytest.approx(math.radians(60.0), rel=0.02)


def test_step_response_damping_ratio_matches_the_configured_damping():
    k, c = 1.0, 0.004  # N/rad per m, N s/rad per m
    sim = Simulation.from_pattern(pattern_from_dict(flap(k, damping=c, rest_deg=20.0, gravity=False)))
    angles = settle(sim, 1.5) - math.radians(20.0)
    # configured: zeta = c W / (2 sqrt(k W I)), I = 2 m A^2 about the crease
    inertia = 2 * TIP_MASS * A ** 2
    zeta = c * W / (2.0 * math.sqrt(k * W * inertia))
    # measured from the logarithmic decrement over full periods (successive maxima of the error)
    peaks = [i for i in range(1, len(angles) - 1) if angles[i] > angles[i - 1] and
             angles[i] >= angles[i + 1] and angles[i] > 1e-5]
    amplitudes = angles[peaks]
    assert len(amplitudes) >= 4
    delta = np.mean(np.log(amplitudes[:-1] / amplitudes[1:]))
    measured = delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)
    assert 0.05 < zeta < 0.5  # an underdamped response, so the decrement is meaningful
    assert measured == pytest.approx(zeta, rel=0.10)


def _reference_forces(c, fold_fraction: float = 0.0) -> tuple[np.ndarray, float, np.ndarray]:
    """The crease forces of CreaseForces ``c`` now, written out with numpy and MuJoCo's own
    mj_objectVelocity and mj_applyFT, the formulation the compiled kernel must reproduce:
    (qfrc (nv,), damping power W, the fold angles (C,) rad followed through +-180 deg)."""
    import mujoco

    m, d = c.model, c.data
    mujoco.mj_kinematics(m, d)
    rho, grad = fold_angles_and_gradients(c.positions(), c.table.vertices)
    rho = c._last + (rho - c._last + np.pi) % (2 * np.pi) - np.pi
    velocity = np.where(c._slide_dofs >= 0, d.qvel[np.maximum(c._slide_dofs, 0)], 0.0)
    out = np.zeros(6)
    for v in c._general:
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, int(c.body_ids[v]), out, 0)
        velocity[v] = out[3:]
    rate = np.einsum("cvk,cvk->c", grad, velocity[c.table.vertices])
    torque = -(c.weights * (rho - c.rest_angles(fold_fraction)) + c.dampers * rate)
    forces = np.zeros((len(c.body_ids), 3))
    np.add.at(forces, c.table.vertices, torque[:, None, None] * grad)
    qfrc = np.zeros(m.nv)
    mask = c._slide_dofs >= 0
    np.add.at(qfrc, c._slide_dofs[mask], forces[mask])
    for v in c._general:
        mujoco.mj_applyFT(m, d, forces[v], np.zeros(3), d.xpos[c.body_ids[v]], int(c.body_ids[v]), qfrc)
    return qfrc, float(np.sum(c.dampers * rate * rate)), rho


def test_compiled_crease_forces_match_the_numpy_and_mujoco_formulation():
    """On the catapult in motion (vertices on world slides and on the motors' horns both), the
    compiled kernel's generalized forces and damping power equal the reference to rounding."""
    from origami_ros.designs import catapult

    sim = Simulation.from_pattern(catapult(160.0, 0.18))
    assert len(sim.creases._general) and (sim.creases._slide_dofs >= 0).any()  # both kinds of vertex present
    compared = 0
    for step in range(400):
        sim.step(follow_profile=True)
        if step % 40:
            continue
        sim.data.qvel[:] += np.random.default_rng(step).normal(scale=0.05, size=sim.model.nv)
        last = sim.creases._last.copy()
        expected, power, _ = _reference_forces(sim.creases)
        sim.creases._last[:] = last
        sim.creases.apply(0.0)
        scale = np.abs(expected).max()
        assert scale > 0
        np.testing.assert_allclose(sim.data.qfrc_applied, expected, rtol=0, atol=1e-12 * scale)
        assert sim.creases.last_damping_power == pytest.approx(power, rel=1e-10, abs=1e-18)
        compared += 1
    assert compared == 10


def test_a_throw_with_the_compiled_forces_equals_one_with_the_reference_formulation(monkeypatch):
    """End to end: the catapult thrown with the numpy and MuJoCo formulation of the crease forces in
    place of the compiled one lands within 1e-9 m, after the same number of steps."""
    from origami_ros.designs import catapult
    from origami_ros.sim import run_episode
    from origami_ros.sim.creases import CreaseForces

    designs = (158.0, 160.0)
    compiled = [run_episode(Simulation.from_pattern(catapult(theta, 0.18)), until_decided=True) for theta in designs]

    def reference_apply(self, fold_fraction: float = 0.0) -> None:
        qfrc, power, rho = _reference_forces(self, fold_fraction)
        self._last[:] = rho
        self.data.qfrc_applied[:] = qfrc
        self.last_damping_power = power

    monkeypatch.setattr(CreaseForces, "apply", reference_apply)
    for theta, expected in zip(designs, compiled):
        report = run_episode(Simulation.from_pattern(catapult(theta, 0.18)), until_decided=True)
        assert report.steps == expected.steps and report.stable and expected.stable
        assert expected.metrics.distance_m > 0.1
        assert report.metrics.distance_m == pytest.approx(expected.metrics.distance_m, abs=1e-9)
