"""The model builder's fast paths give what their straightforward forms give, to the bit.

Each fast path is checked against the form it replaced (numpy on the whole set, the SVD test, the
step-by-step rise, np.allclose per joint) on random input, degenerate cases included: collinear and
overlapping segments, shared and repeated key points, zero-length segments, self-intersecting orders.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from origami_ros.designs import catapult
from origami_ros.model.mjcf import build_model
from origami_ros.pattern import geometry, panels
from origami_ros.pattern.errors import PatternError
from origami_ros.pattern.types import PanelSpec
from origami_ros.sim import creases

# the module itself (``origami_ros.designs.catapult`` the attribute is the function)
catapult_module = importlib.import_module("origami_ros.designs.catapult")


def _random_segments(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """m segments between few key points on a coarse grid, so that shared ends, collinear overlaps,
    T-junctions and zero-length segments all occur, plus some off-grid noise."""
    grid = rng.integers(0, 4, size=(m + 3, 2)).astype(float) * 0.01
    grid[rng.random(len(grid)) < 0.3] += rng.normal(0.0, 1e-7, size=2)
    ids = rng.integers(0, len(grid), size=(m, 2))
    return grid[ids[:, 0]], grid[ids[:, 1]], ids


def _same_crossings(a: list, b: list) -> bool:
    return [(i, j, p.tobytes()) for i, j, p in a] == [(i, j, p.tobytes()) for i, j, p in b]


def test_few_segment_crossings_match_the_vectorised_form(monkeypatch):
    rng = np.random.default_rng(7)
    cases = [_random_segments(rng, int(rng.integers(1, geometry.SCALAR_SET + 1))) for _ in range(1500)]
    fast = [geometry.segment_crossings(*c) for c in cases]
    monkeypatch.setattr(geometry, "SCALAR_SET", 0)
    slow = [geometry.segment_crossings(*c) for c in cases]
    assert sum(len(s) for s in slow) > 500  # the cases do cross, overlap and touch
    assert all(_same_crossings(f, s) for f, s in zip(fast, slow))


def test_small_diameter_matches_the_vectorised_form(monkeypatch):
    rng = np.random.default_rng(8)
    sets = [rng.normal(0.0, 10.0 ** rng.uniform(-6, 0), size=(int(rng.integers(0, 13)), 2)) for _ in range(500)]
    sets += [np.zeros((3, 2)), np.array([[0.0, 0.0], [np.nan, 1.0]]), np.array([[0.0, np.inf], [1.0, 1.0]])]
    with np.errstate(invalid="ignore"):  # inf - inf in the sets that fall back to numpy
        fast = [geometry.diameter(p) for p in sets]
        monkeypatch.setattr(geometry, "SCALAR_SET", 0)
        slow = [geometry.diameter(p) for p in sets]
    assert np.array_equal(np.array(fast), np.array(slow), equal_nan=True)


def _svd_collinear(polygon: np.ndarray) -> bool:
    centred = polygon - polygon.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    return float(np.max(np.abs(centred @ normal))) <= geometry.ON_LINE_M


def test_the_scatter_shortcut_only_skips_polygons_the_svd_calls_spread():
    rng = np.random.default_rng(9)
    skipped = kept = 0
    for _ in range(3000):
        n = int(rng.integers(3, 7))
        along = rng.uniform(-1, 1, size=n) * 10.0 ** rng.uniform(-5, -1)
        off = rng.normal(0.0, geometry.ON_LINE_M * 10.0 ** rng.uniform(-1, 1.5), size=n)
        angle = rng.uniform(0, np.pi)
        d, o = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
        polygon = rng.uniform(-1, 1, size=2) + along[:, None] * d + off[:, None] * o
        if panels._surely_off_any_line(polygon):
            skipped += 1
            assert not _svd_collinear(polygon)
        else:
            kept += 1
    assert skipped > 100 and kept > 100  # both sides of the shortcut are exercised
    assert not panels._surely_off_any_line(np.array([[0.0, 0.0], [np.nan, 1.0], [1.0, 0.0]]))


def _messages(pattern) -> list[str]:
    problems = panels.check_explicit_panels(pattern)
    try:
        panels.detect_panels(pattern)
    except PatternError as error:
        problems = problems + list(error.problems)
    return [f"{p.where}: {p.what} {p.refs} {p.at}" for p in problems]


def _bad_catapults() -> list:
    """Catapult patterns whose panels list their key points wrongly: crossed orders, collinear,
    repeated and too few key points, a key point moved onto another."""
    base = catapult()
    cases = []
    for keys in (("v1", "v4", "v2", "v5"), ("v1", "v5", "v2", "v4"), ("v1", "v10", "v5"), ("v2", "v2", "v3"),
                 ("v1", "v2"), ("v1", "v2", "v3", "v4", "v5"), ("v6", "v8", "v7")):
        spec = PanelSpec("body_right", key_points=keys)
        cases.append(base.__class__(**{**base.__dict__, "panels": (spec,) + base.panels[1:]}))
    kps = list(base.key_points)
    kps[2] = kps[2].__class__(**{**kps[2].__dict__, "flat": kps[1].flat})  # v3 onto v2: zero-area wing
    cases.append(base.__class__(**{**base.__dict__, "key_points": tuple(kps)}))
    return cases


def test_panel_problems_read_the_same_with_the_reference_forms(monkeypatch):
    cases = _bad_catapults()
    fast = [_messages(p) for p in cases]
    monkeypatch.setattr(geometry, "SCALAR_SET", 0)
    monkeypatch.setattr(panels, "_surely_off_any_line", lambda polygon: False)
    slow = [_messages(p) for p in cases]
    assert all(fast) and fast == slow


def _ball_start_step_by_step(v1, tip, panel_corners) -> tuple[float, float, float]:
    """The sphere's start as first written: sample every fan triangle, rise 0.5 mm at a time."""
    u, v = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
    keep = (u + v) <= 1.0
    u, v = u[keep][:, None], v[keep][:, None]
    samples = []
    for corners in panel_corners:
        c = np.asarray(corners, dtype=float)
        for k in range(1, len(c) - 1):
            samples.append(c[0] + u * (c[k] - c[0]) + v * (c[k + 1] - c[0]))
    surface = np.concatenate(samples)
    v1, tip = np.asarray(v1, dtype=float), np.asarray(tip, dtype=float)
    centre = v1 + catapult_module.BALL_AT_ARM_FRACTION * (tip - v1)
    clearance = catapult_module.BALL_RADIUS_M + catapult_module.BALL_CLEARANCE_M
    offset = surface[:, :2] - centre[:2]
    surface = surface[np.sqrt(offset[:, 0] ** 2 + offset[:, 1] ** 2) < clearance]
    while len(surface) and np.min(np.linalg.norm(surface - centre, axis=1)) < clearance:
        centre[2] += 0.0005
    return (0.0, float(centre[1]), float(centre[2]))


def test_ball_start_rises_exactly_as_step_by_step(monkeypatch):
    calls = []
    original = catapult_module._ball_start
    monkeypatch.setattr(catapult_module, "_ball_start", lambda *a: calls.append(a) or original(*a))
    rng = np.random.default_rng(10)
    for _ in range(20):
        catapult(float(rng.uniform(100, 170)), float(rng.uniform(0.08, 0.18)))
    # the same arm over panels moved about: troughs deeper, shallower, or clear of the sphere
    cases = list(calls) + [(v1, tip, [[tuple(np.add(p, rng.normal(0.0, scale, 3))) for p in poly] for poly in pc])
                           for v1, tip, pc in calls for scale in (1e-3, 1e-2, 3e-2)]
    rises = [original(*c)[2] - _ball_start_step_by_step(*c)[2] for c in cases]
    assert rises == [0.0] * len(cases)
    heights = {round(_ball_start_step_by_step(*c)[2], 4) for c in cases}
    assert len(heights) > 10  # the cases rise by different amounts


def test_world_axes_match_allclose_per_joint():
    rng = np.random.default_rng(11)
    axes = np.concatenate([np.eye(3), -np.eye(3), np.eye(3) + rng.normal(0, 1e-6, (3, 3)),
                           np.eye(3) + rng.normal(0, 1e-9, (3, 3)), rng.normal(size=(20, 3)),
                           [[np.nan, 0, 0], [np.inf, 0, 0], [1, 0, 0]]])
    expected = [[a for a in range(3) if np.allclose(axis, np.eye(3)[a])] for axis in axes]
    assert creases._world_axes_of(axes) == expected
    assert sum(bool(e) for e in expected) == 7  # the axes themselves and those within 1e-9


@pytest.mark.parametrize("theta, length", [(100.0, 0.08), (137.3, 0.1234), (170.0, 0.18)])
def test_catapult_model_reads_the_same_through_the_reference_forms(monkeypatch, theta, length):
    fast = build_model(catapult(theta, length)).xml
    monkeypatch.setattr(geometry, "SCALAR_SET", 0)
    monkeypatch.setattr(panels, "_surely_off_any_line", lambda polygon: False)
    monkeypatch.setattr(catapult_module, "_ball_start", _ball_start_step_by_step)
    assert build_model(catapult(theta, length)).xml == fast


def _perturb_collinear_numpy(polygon: np.ndarray) -> np.ndarray:
    """``perturb_collinear`` as first written: numpy's norms at every key point."""
    out = polygon.copy()
    n = len(polygon)
    size = geometry.diameter(polygon)
    for k in range(n):
        prev, here, nxt = polygon[k - 1], polygon[k], polygon[(k + 1) % n]
        a, b = here - prev, nxt - here
        if abs(a[0] * b[1] - a[1] * b[0]) <= geometry.COLLINEAR_SIN * np.linalg.norm(a) * np.linalg.norm(b):
            direction = nxt - prev
            inward = np.array([-direction[1], direction[0]]) / np.linalg.norm(direction)
            out[k] = here + geometry.PERTURB_FRACTION * size * inward
    return out


def test_perturb_collinear_matches_the_numpy_form():
    from origami_ros.mesh.triangulate import perturb_collinear

    rng = np.random.default_rng(12)
    nudged = 0
    for _ in range(1000):
        n = int(rng.integers(3, 8))
        polygon = rng.integers(0, 3, size=(n, 2)).astype(float) * 0.01  # many straight runs
        polygon += rng.normal(0.0, 10.0 ** rng.uniform(-14, -3), size=(n, 2)) * (rng.random((n, 1)) < 0.5)
        with np.errstate(invalid="ignore", divide="ignore"):  # repeated key points: no direction
            fast, slow = perturb_collinear(polygon), _perturb_collinear_numpy(polygon)
        assert fast.tobytes() == slow.tobytes()
        nudged += not np.array_equal(slow, polygon)
    assert nudged > 100


def test_isclose_default_is_numpys():
    rng = np.random.default_rng(13)
    x = np.concatenate([rng.normal(size=200), [np.nan, np.inf, -np.inf, 0.0, 1e-9]])
    y = np.concatenate([x[:100] + rng.normal(0, 1e-6, 100), rng.normal(size=100), [np.nan, np.inf, np.inf, 0, 0]])
    assert np.array_equal(geometry.isclose_default(x, y), np.isclose(x, y))
