"""Constrained Delaunay triangulation of every panel (the paper's Algorithm 1, second half).

Each panel's boundary (its creases and boundary lines) goes to ``triangle`` as fixed segments.
Collinear consecutive key points are nudged into the panel for the triangulator only; the result
refers to the original key-point indices and coordinates. An optional refinement adds interior
vertices only (triangle's ``Y`` switch keeps segments unsplit), so neighbouring panels still meet
at exactly the key points of their shared crease.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import triangle as tr

from ..pattern.errors import PatternError, Problem
from ..pattern.types import CreasePattern
from ..pattern.geometry import COLLINEAR_SIN, PERTURB_FRACTION, diameter, isclose_default, points_in_polygon
from ..pattern.panels import Panel, detect_panels


@dataclass(frozen=True)
class Refinement:
    """Mesh refinement for the accuracy study.

    max_area_m2: largest triangle area (m^2); min_angle_deg: smallest angle triangle should keep.
    """

    max_area_m2: float
    min_angle_deg: float = 25.0

    def switches(self) -> str:
        """Triangle's switches. Numbers are written positionally: triangle reads ``a2e-06`` as ``a2``."""
        angle = np.format_float_positional(float(self.min_angle_deg), trim="-")
        area = np.format_float_positional(float(self.max_area_m2), trim="-")
        return f"q{angle}a{area}Y"

    def lattice_spacing(self) -> float:
        """Side (m) of the equilateral triangle whose area is max_area_m2."""
        return float(np.sqrt(4.0 * self.max_area_m2 / np.sqrt(3.0)))


@dataclass(frozen=True)
class PanelMesh:
    """One panel's triangles.

    cycle: key-point indices, counter-clockwise. vertices: every mesh vertex of the panel (indices
    into SheetMesh.vertex_names), key points first. triangles: (T, 3) int64 indices into the sheet's
    vertices, counter-clockwise in the flat plane. area: m^2.
    """

    name: str
    cycle: tuple[int, ...]
    vertices: tuple[int, ...]
    triangles: np.ndarray
    area: float


@dataclass(frozen=True)
class SheetMesh:
    """The whole sheet: key points (indices 0..K-1, pattern order) then refinement vertices.

    flat: (V, 2) float64 flat coordinates, m. position: (V, 3) float64 start positions, m.
    vertex_names: (V,) names; refinement vertices are named ``<panel>_v<i>``.
    """

    vertex_names: tuple[str, ...]
    flat: np.ndarray
    position: np.ndarray
    key_point_count: int
    panels: tuple[PanelMesh, ...]

    @property
    def triangles(self) -> np.ndarray:
        """(T, 3) every triangle of the sheet."""
        return np.concatenate([p.triangles for p in self.panels]) if self.panels else np.zeros((0, 3), int)

    def edges(self) -> np.ndarray:
        """(E, 2) unique undirected edges of all triangles, sorted pairs."""
        t = self.triangles
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        return np.unique(np.sort(e, axis=1), axis=0)


def perturb_collinear(polygon: np.ndarray) -> np.ndarray:
    """Push each key point that is collinear with its neighbours a little into the panel.

    polygon: (N, 2) counter-clockwise, m. Returns a copy (N, 2). The nudge turns a straight angle
    into a slightly reflex one, so the triangulator never forms the zero-area ear at that point.
    """
    out = polygon.copy()
    n = len(polygon)
    size = diameter(polygon)
    pts = polygon.tolist()
    for k in range(n):
        (px, py), (hx, hy), (nx, ny) = pts[k - 1], pts[k], pts[(k + 1) % n]
        ax, ay, bx, by = hx - px, hy - py, nx - hx, ny - hy
        # surely not straight: skip the numpy form below, which cost most of the meshing besides
        # triangle itself (the cross is its own to the bit; the norms are np.linalg.norm's within a
        # few ulp, allowed for a millionfold)
        norms = math.sqrt(ax * ax + ay * ay) * math.sqrt(bx * bx + by * by)
        if abs(ax * by - ay * bx) > COLLINEAR_SIN * norms * (1.0 + 1e-9):
            continue
        prev, here, nxt = polygon[k - 1], polygon[k], polygon[(k + 1) % n]
        a, b = here - prev, nxt - here
        cross = a[0] * b[1] - a[1] * b[0]
        if abs(cross) <= COLLINEAR_SIN * np.linalg.norm(a) * np.linalg.norm(b):
            direction = nxt - prev
            inward = np.array([-direction[1], direction[0]]) / np.linalg.norm(direction)
            out[k] = here + PERTURB_FRACTION * size * inward
    return out


def _triangulate_panel(panel: Panel, flat: np.ndarray, refinement: Refinement | None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Return (triangles (T, 3) in local cycle numbering, extra flat vertices (S, 2))."""
    polygon = flat[list(panel.cycle)]
    nudged = perturb_collinear(polygon)
    n = len(polygon)
    segments = np.array([(k, (k + 1) % n) for k in range(n)], dtype=np.int32)
    switches = "pQ" + (refinement.switches() if refinement else "")
    vertices = nudged
    if refinement is not None:
        # with Y (boundary kept unsplit) triangle stops refining as soon as a new vertex would
        # encroach on the boundary, so seed the interior with a lattice at the target size first
        vertices = np.concatenate([nudged, _interior_lattice(polygon, nudged, refinement.lattice_spacing())])
    result = tr.triangulate({"vertices": vertices, "segments": segments}, switches)
    tris = np.asarray(result.get("triangles", np.zeros((0, 3))), dtype=np.int64)
    verts = np.asarray(result["vertices"], dtype=float)
    for _ in range(12 if refinement is not None else 0):
        # triangle leaves some over-large triangles whose circumcentres would encroach on the fixed
        # boundary; split those without a boundary edge at their centroids
        big = _oversized_inner(tris, verts, n, refinement.max_area_m2)
        if not len(big):
            break
        vertices = np.concatenate([verts, verts[tris[big]].mean(axis=1)])
        result = tr.triangulate({"vertices": vertices, "segments": segments}, switches)
        tris = np.asarray(result.get("triangles", np.zeros((0, 3))), dtype=np.int64)
        verts = np.asarray(result["vertices"], dtype=float)
    if len(verts) < n or not isclose_default(verts[:n], nudged).all():  # np.allclose
        raise PatternError(Problem(f"panel '{panel.name}'", "the triangulator moved its key points; "
                                                           "the panel outline is not a simple polygon",
                                   (("panel", panel.name),)))
    extra = verts[n:]
    # interior vertices were placed against the nudged outline; they stay inside the true one
    return tris, extra


def _oversized_inner(tris: np.ndarray, verts: np.ndarray, n: int, max_area: float) -> np.ndarray:
    """Indices of triangles (T, 3) over verts (V, 2) larger than max_area (m^2) with no edge on the
    outline, whose vertices are the first n."""
    p = verts[tris]
    areas = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                         - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    a, b = tris, np.roll(tris, -1, axis=1)
    on_outline = (a < n) & (b < n) & ((np.abs(a - b) == 1) | (np.abs(a - b) == n - 1))
    return np.flatnonzero((areas > max_area) & ~on_outline.any(axis=1))


def _interior_lattice(polygon: np.ndarray, nudged: np.ndarray, spacing: float) -> np.ndarray:
    """Points (S, 2) of a triangular lattice with the given spacing (m) strictly inside a panel.

    polygon: (N, 2) the panel, m; nudged: (N, 2) its outline as triangulated. Points keep half a
    spacing from both outlines, so no thin triangles form against the fixed boundary segments.
    """
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    rows = np.arange(lo[1], hi[1] + spacing, spacing * np.sqrt(3.0) / 2.0)
    cols = np.arange(lo[0], hi[0] + spacing, spacing)
    if len(rows) * len(cols) > 4_000_000:
        raise PatternError(Problem("refinement", f"max_area_m2 gives about {len(rows) * len(cols)} vertices per "
                                                 "panel; choose a larger max area"))
    xx, yy = np.meshgrid(cols, rows)
    xx = xx + (np.arange(len(rows))[:, None] % 2) * spacing / 2.0
    points = np.stack([xx.ravel(), yy.ravel()], axis=1)
    keep = points_in_polygon(points, polygon) & points_in_polygon(points, nudged)
    points = points[keep]
    for outline in (polygon, nudged):
        starts, ends = outline, np.roll(outline, -1, axis=0)
        if len(points):
            ab = ends - starts
            rel = points[:, None, :] - starts[None]
            t = np.clip(np.einsum("pnk,nk->pn", rel, ab) / np.einsum("nk,nk->n", ab, ab), 0.0, 1.0)
            gap = np.linalg.norm(rel - t[..., None] * ab[None], axis=-1).min(axis=1)
            points = points[gap > 0.5 * spacing]
    return points


def mesh_pattern(pattern: CreasePattern, refinement: Refinement | None = None,
                 panels: tuple[Panel, ...] | None = None) -> SheetMesh:
    """Triangulate every panel; raise PatternError for anything that cannot be meshed.

    panels: what ``validate_pattern`` (or ``detect_panels``) returned for this pattern; None detects them.
    """
    panels = panels if panels is not None else detect_panels(pattern)
    flat = np.array([kp.flat for kp in pattern.key_points], dtype=float).reshape(-1, 2)
    position = np.array([kp.position for kp in pattern.key_points], dtype=float).reshape(-1, 3)
    names = list(pattern.key_point_names)
    extra_flat: list[np.ndarray] = []
    extra_pos: list[np.ndarray] = []
    meshes: list[PanelMesh] = []
    next_index = len(names)
    problems: list[Problem] = []
    for panel in panels:
        tris, extra = _triangulate_panel(panel, flat, refinement)
        local_to_global = list(panel.cycle)
        if len(extra):
            to_3d = _affine_flat_to_3d(flat[list(panel.cycle)], position[list(panel.cycle)])
            for s, point in enumerate(extra):
                names.append(f"{panel.name}_v{s}")
                extra_flat.append(point)
                extra_pos.append(to_3d(point))
                local_to_global.append(next_index)
                next_index += 1
        global_tris = np.asarray(local_to_global, dtype=np.int64)[tris]
        all_flat = np.concatenate([flat, np.asarray(extra_flat).reshape(-1, 2)])
        p = all_flat[global_tris]
        areas = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                       - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
        if len(global_tris) == 0 or np.any(areas <= 0):
            problems.append(Problem(f"panel '{panel.name}'", "meshes into degenerate triangles; its key points "
                                                             "are nearly collinear", (("panel", panel.name),)))
            continue
        meshes.append(PanelMesh(panel.name, panel.cycle, tuple(local_to_global), global_tris, panel.area))
    if problems:
        raise PatternError(problems)
    return SheetMesh(
        vertex_names=tuple(names),
        flat=np.concatenate([flat, np.asarray(extra_flat).reshape(-1, 2)]),
        position=np.concatenate([position, np.asarray(extra_pos).reshape(-1, 3)]),
        key_point_count=len(pattern.key_points),
        panels=tuple(meshes),
    )


def _affine_flat_to_3d(flat: np.ndarray, position: np.ndarray):
    """Least-squares affine map from a panel's flat (N, 2) to start positions (N, 3)."""
    a = np.hstack([flat, np.ones((len(flat), 1))])
    coeffs, *_ = np.linalg.lstsq(a, position, rcond=None)
    return lambda point: np.array([point[0], point[1], 1.0]) @ coeffs
