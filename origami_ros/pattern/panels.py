"""Panel detection (the paper's Algorithm 1, first half) on the planar graph of the pattern.

The original tool enumerates simple paths to find the smallest cycle around a click, which is
exponential in the number of key points. Here the faces of the planar straight-line graph are
traced once with half-edges (each key point's lines sorted by angle; next edge = the one just
clockwise of the reverse edge), O(E log E). A seed point's smallest enclosing cycle is then the
bounded face cycle of least area that contains it, and its key points come out counter-clockwise
with every boundary key point kept (no convex hull).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import PatternError, Problem
from .geometry import (
    COLLINEAR_SIN,
    MIN_AREA_FRACTION,
    ON_LINE_M,
    SAME_POINT_M,
    diameter,
    distances_to_segments,
    points_in_polygon,
    segment_crossings,
    signed_area,
)
from .types import CreasePattern, PanelSpec


@dataclass(frozen=True)
class Panel:
    """A detected panel.

    cycle: key-point indices (into pattern.key_points), counter-clockwise in the flat plane.
    area: m^2 in the flat plane. creases: number of the cycle's edges that are creases.
    """

    name: str
    cycle: tuple[int, ...]
    area: float
    creases: int


@dataclass(frozen=True)
class PlanarGraph:
    """The pattern's lines as a planar graph with its traced face cycles.

    points: (K, 2) flat key-point positions in m. edges: {frozenset(i, j): line index}.
    cycles: each traced face as key-point indices; areas: their signed areas (m^2), positive for
    bounded faces traced counter-clockwise, negative for the outer boundary of a component.
    """

    points: np.ndarray
    edges: dict
    cycles: tuple[tuple[int, ...], ...]
    areas: tuple[float, ...]

    @cached_property
    def lookup(self) -> "_Lookup":
        """Arrays for locating panel seeds, built once per graph (the editor detects every panel of
        a pattern against one shared graph)."""
        return _lookup(self)

    def bounded_faces(self) -> list[tuple[tuple[int, ...], float]]:
        return [(c, a) for c, a in zip(self.cycles, self.areas) if a > 0]


def build_graph(pattern: CreasePattern) -> PlanarGraph:
    """Trace every face of the pattern's planar graph (lines must already be known not to cross)."""
    index = {kp.name: i for i, kp in enumerate(pattern.key_points)}
    points = np.array([kp.flat for kp in pattern.key_points], dtype=float).reshape(-1, 2)
    edges: dict = {}
    neighbours: dict[int, list[int]] = {i: [] for i in range(len(points))}
    for li, line in enumerate(pattern.lines):
        a, b = index[line.start], index[line.end]
        key = frozenset((a, b))
        if key in edges or a == b:
            continue
        edges[key] = li
        neighbours[a].append(b)
        neighbours[b].append(a)
    # each vertex's neighbours sorted counter-clockwise by angle
    rank: dict[tuple[int, int], int] = {}
    for v, ns in neighbours.items():
        ns.sort(key=lambda w: math.atan2(points[w, 1] - points[v, 1], points[w, 0] - points[v, 0]))
        for k, w in enumerate(ns):
            rank[(v, w)] = k
    visited: set[tuple[int, int]] = set()
    cycles: list[tuple[int, ...]] = []
    areas: list[float] = []
    for start in sorted(rank):
        if start in visited:
            continue
        cycle = []
        u, v = start
        while (u, v) not in visited:
            visited.add((u, v))
            cycle.append(u)
            ns = neighbours[v]
            # the edge just clockwise of (v -> u) keeps the face on the left
            w = ns[(rank[(v, u)] - 1) % len(ns)]
            u, v = v, w
        cycles.append(tuple(cycle))
        areas.append(signed_area(points[list(cycle)]))
    return PlanarGraph(points, edges, tuple(cycles), tuple(areas))


def check_lines(pattern: CreasePattern) -> list[Problem]:
    """Crossings, T-junctions, overlaps and dangling lines, each naming the lines involved."""
    problems: list[Problem] = []
    index = {kp.name: i for i, kp in enumerate(pattern.key_points)}
    if not pattern.lines:
        return [Problem("lines", "the pattern has no lines")]
    pts = np.array([kp.flat for kp in pattern.key_points], dtype=float)
    ids = np.array([(index[ln.start], index[ln.end]) for ln in pattern.lines], dtype=int)
    starts, ends = pts[ids[:, 0]], pts[ids[:, 1]]
    names = [f"lines[{i}] ({ln.start}-{ln.end})" for i, ln in enumerate(pattern.lines)]
    # a line between two key points at one place has no direction: name it before any crossing test
    short = np.linalg.norm(ends - starts, axis=1) < SAME_POINT_M
    for li in np.flatnonzero(short):
        a, b = pattern.lines[li].start, pattern.lines[li].end
        problems.append(Problem(names[li], f"has zero length: key points {a} and {b} are at the same place "
                                           f"({starts[li][0]:.4g}, {starts[li][1]:.4g}); merge them",
                                (("line", int(li)), ("key_point", a), ("key_point", b))))
    keep = np.flatnonzero(~short)
    for i, j, at in segment_crossings(starts[keep], ends[keep], ids[keep]):
        problems.append(_crossing_problem(pattern, names, ids, pts, int(keep[i]), int(keep[j]), at))
    if problems:
        return problems
    degree = np.zeros(len(pts), dtype=int)
    for a, b in ids:
        degree[a] += 1
        degree[b] += 1
    for li, (a, b) in enumerate(ids):
        for end in (a, b):
            if degree[end] == 1:
                problems.append(Problem(names[li], f"dangles: key point {pattern.key_points[end].name} has no other "
                                                   "line, so this line closes no region",
                                        (("line", li), ("key_point", pattern.key_points[end].name))))
    if problems:
        return problems
    graph = build_graph(pattern)
    for cycle in graph.cycles:
        n = len(cycle)
        halves = {(cycle[k], cycle[(k + 1) % n]) for k in range(n)}
        # an edge traversed both ways in one face lies inside a single region: a bridge
        for u, v in sorted(h for h in halves if h[0] < h[1] and (h[1], h[0]) in halves):
            li = graph.edges[frozenset((u, v))]
            problems.append(Problem(names[li], "bounds the same region on both sides (a dangling or "
                                               "bridging line); every line must separate two regions",
                                    (("line", li),)))
    return problems


def _crossing_problem(pattern: CreasePattern, names: list[str], ids: np.ndarray, pts: np.ndarray,
                      i: int, j: int, at: np.ndarray) -> Problem:
    """Say how lines i and j meet: an overlap, a T-junction at a key point, or a plain crossing.

    ids: (M, 2) key-point indices of every line's ends; pts: (K, 2) flat key points, m; at: (2,) m.
    """
    ri, rj = pts[ids[i, 1]] - pts[ids[i, 0]], pts[ids[j, 1]] - pts[ids[j, 0]]
    cross = abs(float(ri[0] * rj[1] - ri[1] * rj[0]))
    where = f"({at[0]:.4g}, {at[1]:.4g})"
    both = (("line", i), ("line", j))
    if cross <= COLLINEAR_SIN * float(np.linalg.norm(ri) * np.linalg.norm(rj)):
        return Problem(names[i], f"overlaps {names[j]} around {where}: collinear lines may only meet at a "
                                 "key point", both)
    for line, other in ((i, j), (j, i)):
        for end in ids[other]:
            if float(np.linalg.norm(pts[end] - at)) < SAME_POINT_M and end not in ids[line]:
                return Problem(names[line], f"meets {names[other]} at its key point "
                                            f"{pattern.key_points[end].name} {where}, away from this line's key "
                                            f"points (a T-junction): split {names[line]} at "
                                            f"{pattern.key_points[end].name}",
                               both + (("key_point", pattern.key_points[end].name),))
    on_key_point = [pattern.key_points[k].name for k in range(len(pts))
                    if float(np.linalg.norm(pts[k] - at)) < SAME_POINT_M and k not in ids[i] and k not in ids[j]]
    hint = "" if not on_key_point else f" (key point {on_key_point[0]} lies there: split both lines at it)"
    return Problem(names[i], f"crosses {names[j]} at {where} away from their key points{hint}",
                   both + tuple(("key_point", k) for k in on_key_point[:1]), (float(at[0]), float(at[1])))


def check_explicit_panels(pattern: CreasePattern) -> list[Problem]:
    """Shape problems of panels given by key points: zero area or a self-intersecting order.

    Run before the line checks, so a collinear or crossed key-point list is named as the panel it is,
    alongside the overlapping or crossing lines it implies. Unknown key points are left to the caller.
    """
    index = {kp.name: i for i, kp in enumerate(pattern.key_points)}
    points = np.array([kp.flat for kp in pattern.key_points], dtype=float).reshape(-1, 2)
    problems: list[Problem] = []
    for spec in pattern.panels:
        names = spec.key_points
        if not names or len(names) < 3 or len(set(names)) != len(names) or any(n not in index for n in names):
            continue
        cycle = tuple(index[n] for n in names)
        problem = _shape_problem(points[list(cycle)], names, spec.name)
        if problem:
            problems.append(problem)
    return problems


def _panel_problem(panel: str, what: str, refs: tuple = (), at: tuple[float, float] | None = None) -> Problem:
    return Problem(f"panel '{panel}'", what, (("panel", panel),) + refs, at)


def _shape_problem(polygon: np.ndarray, names: tuple[str, ...], panel: str) -> Problem | None:
    """Zero area or self-intersection of panel's key-point polygon (N, 2); None if it is simple."""
    n = len(polygon)
    if not _surely_off_any_line(polygon):
        centred = polygon - polygon.mean(axis=0)
        normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
        if float(np.max(np.abs(centred @ normal))) <= ON_LINE_M:
            return _panel_problem(panel, f"has zero area (key points {', '.join(names)} are collinear)")
    ids = np.array([(k, (k + 1) % n) for k in range(n)])
    hits = segment_crossings(polygon, np.roll(polygon, -1, axis=0), ids)
    if hits:
        a, b, at = hits[0]
        return _panel_problem(panel, f"key points {', '.join(names)} in this order make a self-intersecting polygon: "
                                     f"edge {names[a]}-{names[(a + 1) % n]} crosses edge {names[b]}-"
                                     f"{names[(b + 1) % n]} at ({at[0]:.4g}, {at[1]:.4g})",
                              at=(float(at[0]), float(at[1])))
    size = diameter(polygon)
    if abs(signed_area(polygon)) <= MIN_AREA_FRACTION * size * size:
        return _panel_problem(panel, f"has zero area (key points {', '.join(names)} are nearly collinear)")
    return None


def _surely_off_any_line(polygon: np.ndarray) -> bool:
    """Whether points (N, 2), m, lie so far from every line that ``_shape_problem``'s SVD test cannot
    call them collinear, decided from the 2 x 2 scatter matrix in plain floats (the SVD cost more than
    the rest of a panel's checks).

    The SVD test takes the largest distance from the best-fit line; it is at least the root mean
    square distance, sqrt(lambda_min / N), lambda_min the scatter's smaller eigenvalue. Asking that
    to exceed twice ON_LINE_M, with lambda_min's round-off (about 1e-16 of the trace) allowed for a
    thousandfold, leaves every polygon the test could call collinear to the test itself.
    """
    pts = polygon.tolist()
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    a = sum((p[0] - mx) * (p[0] - mx) for p in pts)
    b = sum((p[0] - mx) * (p[1] - my) for p in pts)
    c = sum((p[1] - my) * (p[1] - my) for p in pts)
    smallest = 0.5 * (a + c) - math.sqrt((0.5 * (a - c)) ** 2 + b * b)
    return smallest - 1e-13 * (a + c) > n * (2.0 * ON_LINE_M) ** 2


@dataclass(frozen=True)
class _Lookup:
    """Arrays for locating seeds and checking regions, built once per detection.

    starts, ends: (E, 2) line ends, m. faces: bounded face cycles, smallest area first;
    face_boxes: (F, 4) xmin, ymin, xmax, ymax, m; face_of: directed edge (u, v) -> face position.
    """

    starts: np.ndarray
    ends: np.ndarray
    faces: tuple[tuple[int, ...], ...]
    face_boxes: np.ndarray
    face_of: dict


def _lookup(graph: PlanarGraph) -> _Lookup:
    pairs = np.array([tuple(e) for e in graph.edges], dtype=int).reshape(-1, 2)
    faces = sorted(graph.bounded_faces(), key=lambda fa: fa[1])
    cycles = tuple(c for c, _ in faces)
    boxes = np.array([np.concatenate([graph.points[list(c)].min(axis=0), graph.points[list(c)].max(axis=0)])
                      for c in cycles]).reshape(-1, 4)
    face_of = {}
    for f, c in enumerate(cycles):
        for k in range(len(c)):
            face_of[(c[k], c[(k + 1) % len(c)])] = f
    return _Lookup(graph.points[pairs[:, 0]], graph.points[pairs[:, 1]], cycles, boxes, face_of)


def detect_panels(pattern: CreasePattern, graph: PlanarGraph | None = None) -> tuple[Panel, ...]:
    """Resolve every PanelSpec to a counter-clockwise key-point cycle; raise PatternError on any problem."""
    graph = graph or build_graph(pattern)
    index = {kp.name: i for i, kp in enumerate(pattern.key_points)}
    crease_edges = {frozenset((index[ln.start], index[ln.end])) for ln in pattern.lines if ln.kind == "crease"}
    lookup = graph.lookup
    problems: list[Problem] = []
    panels: list[Panel] = []
    seen: dict[frozenset, str] = {}
    for spec in pattern.panels:
        if spec.seed is not None:
            cycle, problem = _face_at(spec, pattern, graph, lookup)
        else:
            cycle, problem = _explicit_cycle(spec, pattern, graph, index, lookup)
        if problem:
            problems.append(problem)
            continue
        polygon = graph.points[list(cycle)]
        area = signed_area(polygon)
        size = diameter(polygon)
        if abs(area) <= MIN_AREA_FRACTION * size * size:
            problems.append(_panel_problem(spec.name, f"has zero area (key points {_names(pattern, cycle)} are "
                                                      "collinear)"))
            continue
        if area < 0:
            cycle = tuple(reversed(cycle))
            area = -area
        lo, hi = polygon.min(axis=0), polygon.max(axis=0)
        near = np.flatnonzero(np.all((graph.points > lo) & (graph.points < hi), axis=1))
        # not np.isin: its set-up cost ten times this filter of a few indices
        near = np.array([k for k in near.tolist() if k not in cycle], dtype=np.intp)
        inside = [pattern.key_points[k].name for k in near[points_in_polygon(graph.points[near], polygon)]]
        if inside:
            problems.append(_panel_problem(spec.name, f"region {_names(pattern, cycle)} holds key points "
                                                      f"{', '.join(inside)} inside it (an island or hole): connect "
                                                      "them to its boundary with lines"))
            continue
        n = len(cycle)
        creases = sum(frozenset((cycle[k], cycle[(k + 1) % n])) in crease_edges for k in range(n))
        if creases == 0:
            problems.append(_panel_problem(spec.name, f"region {_names(pattern, cycle)} has no crease on its "
                                                      "boundary; a panel must border at least one crease"))
            continue
        key = frozenset(cycle)
        if key in seen:
            problems.append(_panel_problem(spec.name, f"is the same region as panel '{seen[key]}'"))
            continue
        seen[key] = spec.name
        panels.append(Panel(spec.name, _start_lowest(cycle), area, creases))
    if problems:
        raise PatternError(problems)
    return tuple(panels)


def _start_lowest(cycle: tuple[int, ...]) -> tuple[int, ...]:
    """Rotate a cycle to start at its lowest index, so equal panels compare equal."""
    k = cycle.index(min(cycle))
    return cycle[k:] + cycle[:k]


def _names(pattern: CreasePattern, cycle: tuple[int, ...]) -> str:
    return ", ".join(pattern.key_points[k].name for k in cycle)


def _face_at(spec: PanelSpec, pattern: CreasePattern, graph: PlanarGraph, lookup: _Lookup
             ) -> tuple[tuple[int, ...], Problem | None]:
    """The smallest bounded face around the seed, or the problem."""
    seed = np.asarray(spec.seed, dtype=float)
    if len(lookup.starts) and float(np.min(distances_to_segments(seed, lookup.starts, lookup.ends))) < ON_LINE_M:
        return (), _panel_problem(spec.name, f"seed point ({seed[0]:g}, {seed[1]:g}) lies on a line; click inside a "
                                             "region")
    boxes = lookup.face_boxes
    candidates = np.flatnonzero((boxes[:, 0] < seed[0]) & (seed[0] < boxes[:, 2])
                                & (boxes[:, 1] < seed[1]) & (seed[1] < boxes[:, 3]))
    # faces are sorted by area, so the first face that holds the seed is the smallest
    best = next((int(f) for f in candidates
                 if points_in_polygon(seed[None], graph.points[list(lookup.faces[f])])[0]), None)
    if best is None:
        return (), _panel_problem(spec.name, f"seed point ({seed[0]:g}, {seed[1]:g}) is inside no closed region: the "
                                             "lines around it do not close, or it lies outside the sheet")
    cycle = lookup.faces[best]
    if len(set(cycle)) != len(cycle):
        twice = next(k for k in cycle if cycle.count(k) > 1)
        return (), _panel_problem(spec.name, f"its region {_names(pattern, cycle)} touches itself at key point "
                                             f"{pattern.key_points[twice].name} (not a simple polygon); add a line "
                                             "to split it", (("key_point", pattern.key_points[twice].name),))
    return cycle, None


def _explicit_cycle(spec: PanelSpec, pattern: CreasePattern, graph: PlanarGraph, index: dict, lookup: _Lookup
                    ) -> tuple[tuple[int, ...], Problem | None]:
    """The listed key points as a cycle, checked to be exactly one region of the pattern, or the problem."""
    names = spec.key_points or ()
    unknown = [n for n in names if n not in index]
    if unknown:
        return (), _panel_problem(spec.name, f"unknown key points {', '.join(unknown)}")
    if len(names) < 3:
        return (), _panel_problem(spec.name, f"needs at least 3 key points, got {len(names)}")
    if len(set(names)) != len(names):
        return (), _panel_problem(spec.name, "lists a key point twice (self-intersecting)")
    cycle = tuple(index[n] for n in names)
    n = len(cycle)
    missing = [f"{names[k]}-{names[(k + 1) % n]}" for k in range(n)
               if frozenset((cycle[k], cycle[(k + 1) % n])) not in graph.edges]
    if missing:
        return (), _panel_problem(spec.name, f"edges {', '.join(missing)} are not lines of the pattern (the region "
                                             "does not close)")
    polygon = graph.points[list(cycle)]
    shape = _shape_problem(polygon, names, spec.name)
    if shape:
        return (), shape
    ccw = cycle if signed_area(polygon) > 0 else tuple(reversed(cycle))
    faces = {lookup.face_of.get((ccw[k], ccw[(k + 1) % n])) for k in range(n)}
    if len(faces) == 1 and None not in faces and len(lookup.faces[faces.pop()]) == n:
        return cycle, None
    # not one face: a line runs through the region (key points inside are reported by the caller)
    own = {frozenset((cycle[k], cycle[(k + 1) % n])) for k in range(n)}
    mids = 0.5 * (lookup.starts + lookup.ends)
    hits = points_in_polygon(mids, polygon)
    inner = sorted(li for pos, (edge, li) in enumerate(graph.edges.items()) if hits[pos] and edge not in own)
    if inner:
        lines = ", ".join(f"lines[{li}] ({pattern.lines[li].start}-{pattern.lines[li].end})" for li in inner)
        return (), _panel_problem(spec.name, f"{lines} run inside the region {', '.join(names)}: give each region "
                                             "between them as its own panel", tuple(("line", li) for li in inner))
    return cycle, None
