"""Planar geometry on the crease-pattern plane; every geometric tolerance lives here, with its reason."""

from __future__ import annotations

import math

import numpy as np

# Two key points closer than this (m) are the same point: 10 um is far below any printable feature
# and far above float round-off on a 1 m sheet.
SAME_POINT_M = 1e-5
# A point this close (m) to a line's interior lies on it (a T-junction the user must split).
ON_LINE_M = 1e-6
# Two directions a, b whose |cross| / (|a| |b|) is below this are collinear: consecutive key points for
# meshing, and two meeting lines (an overlap, not a crossing). 1e-9 rad is round-off on a 1 m sheet
# drawn in float64 and far below any angle a pattern draws on purpose.
COLLINEAR_SIN = 1e-9
# Two segments whose |cross| / (|r| |s|) is below this are parallel when intersecting them: solving for
# the crossing would divide by about zero. Far stricter than COLLINEAR_SIN so that steep real crossings
# are still solved; parallel pairs are then tested for overlap with ON_LINE_M.
PARALLEL_SIN = 1e-12
# Collinear key points are pushed into the panel by this fraction of the panel's diameter before
# triangulation only; 1e-4 keeps triangle's predicates robust without visible distortion.
PERTURB_FRACTION = 1e-4
# A panel whose area is below this fraction of its squared diameter is degenerate (zero area).
MIN_AREA_FRACTION = 1e-8
# Merged key points (closed loops) must start within this distance (m) of each other.
MERGE_DISTANCE_M = 1e-3
# A key point closer than this (m) to a motor's axis cannot be moved by turning the motor: 0.1 mm is far
# below any horn arm (centimetres) and far above round-off.
ON_AXIS_M = 1e-4
# An axis vector shorter than this is no direction (zero up to round-off); axes are normalised after.
ZERO_VECTOR = 1e-9
# A quaternion whose norm is further than this from 1 is not a rotation: 1e-3 accepts four-digit values
# typed by hand and refuses unnormalised ones.
UNIT_QUATERNION_TOL = 1e-3
# A profile target may lie this far (m or rad) outside its range: degrees in a file become radians with
# round-off, and a target written at the limit must stay accepted.
RANGE_ROUND_OFF = 1e-9

# 3D coordinates (FOLD) further than this fraction of the pattern's size from their best plane are a
# folded form, not a crease pattern: 1e-7 of the size is round-off in exported files, not a fold.
PLANAR_FRACTION = 1e-7
# A best-fit plane normal within this (per component) of a coordinate axis is that axis: the fit's
# round-off would otherwise tilt an axis-aligned sheet by ~1e-16 rad.
AXIS_ALIGNED_ATOL = 1e-9
# SVG: endpoints closer than this fraction of the bounding-box diagonal are one key point (drawing
# tools write coordinates to about 4 significant digits).
SNAP_FRACTION = 1e-4
# SVG: a dangling end within this fraction of the diagonal snaps to the nearest key point or line (a
# hand-drawn line that stops just short); further away it stays a drawing error.
DANGLE_FRACTION = 1e-2

# Fold order (pattern.fold_order):
# opposite creases whose directions differ from a straight line by less than this (rad) are one line.
STRAIGHT_RAD = 1e-3
# A line that must fold first has to reach flat: its targets within this (rad) of 180 deg; the
# line folding after it needs its two targets equal and opposite within the same.
FLAT_RAD = math.radians(1.0)
# Two crossing lines whose angle differs from 90 deg by less than this (rad) cross at right angles.
RIGHT_ANGLE_RAD = 1e-3


# Sets up to this size are searched pair by pair (a 64 x 64 matrix is cheaper than a grid; most panels
# have a handful of key points); larger ones through the convex hull or the grid of ``near_pairs``.
SMALL_SET = 64
# Up to this many segments or points, plain Python floats beat numpy's per-call overhead (a panel's
# outline has 3 to 6); above it the vectorised paths win.
SCALAR_SET = 12


def isclose_default(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """np.isclose(x, y) with its default tolerances (rtol 1e-5, atol 1e-8, NaN unequal), elementwise
    with broadcasting: its own formula without its argument handling, which cost 50 us a call."""
    with np.errstate(invalid="ignore"):
        return ((np.abs(x - y) <= 1e-08 + 1e-05 * np.abs(y)) & np.isfinite(y)) | (x == y)


def signed_area(polygon: np.ndarray) -> float:
    """Shoelace area of a closed polygon (N, 2) in m^2; positive when counter-clockwise."""
    x, y = polygon[:, 0], polygon[:, 1]
    # each coordinate's next around the polygon (np.roll's values, at a fifth of its call cost)
    x_next, y_next = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))
    return 0.5 * float(np.dot(x, y_next) - np.dot(x_next, y))


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test of many points (M, 2) against one polygon (N, 2) at once; returns (M,) bool.

    Ray casting, vectorised over the points (a loop over the N edges only).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    n = len(polygon)
    for i in range(n):
        x1, y1 = float(polygon[i][0]), float(polygon[i][1])
        x2, y2 = float(polygon[(i + 1) % n][0]), float(polygon[(i + 1) % n][1])
        if y1 == y2:
            continue
        spans = (y1 > y) != (y2 > y)
        x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= spans & (x < x_cross)
    return inside


def distances_to_segments(point: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance (m) from one point (2,) to each of M segments given by starts, ends (M, 2); returns (M,)."""
    ab = ends - starts
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", point - starts, ab) / denom, 0.0, 1.0)
    return np.linalg.norm(point - (starts + t[:, None] * ab), axis=1)


def diameter(points: np.ndarray) -> float:
    """Largest distance (m) between any two of points (N, 2): convex hull, then rotating calipers.

    O(N log N) time and O(N) memory, where the all-pairs distance matrix of a 10,000-point panel
    boundary would take 1.6 GB.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) <= SCALAR_SET:
        pts = points.tolist()
        if all(math.isfinite(x) and math.isfinite(y) for x, y in pts):
            # the all-pairs distances below in plain floats: the same sqrt(dx^2 + dy^2) per pair
            return max((math.sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]))
                        for k, a in enumerate(pts) for b in pts[k + 1:]), default=0.0)
    if len(points) <= SMALL_SET:
        return float(np.max(np.linalg.norm(points[:, None] - points[None], axis=-1), initial=0.0))
    hull = _convex_hull(points)
    n = len(hull)
    if n < 2:
        return 0.0
    if n == 2:
        return math.dist(hull[0], hull[1])
    best, j = 0.0, 1
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        ex, ey = b[0] - a[0], b[1] - a[1]
        # advance the antipodal point while it moves away from edge a-b
        while True:
            c, d = hull[j], hull[(j + 1) % n]
            if abs(ex * (d[1] - a[1]) - ey * (d[0] - a[0])) > abs(ex * (c[1] - a[1]) - ey * (c[0] - a[0])):
                j = (j + 1) % n
            else:
                break
        best = max(best, math.dist(a, hull[j]), math.dist(b, hull[j]))
    return best


def _convex_hull(points: np.ndarray) -> list[tuple[float, float]]:
    """Counter-clockwise convex hull of points (N, 2) without collinear points (Andrew's monotone chain)."""
    pts = [tuple(p) for p in np.unique(points, axis=0).tolist()]
    if len(pts) <= 2:
        return pts

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return lower[:-1] + upper[:-1]


def near_pairs(starts: np.ndarray, ends: np.ndarray, pad: float) -> np.ndarray:
    """Index pairs (P, 2), i < j, of segments that may come within pad (m) of each other.

    starts, ends: (M, 2) segment endpoints (a point is a segment of zero length). A superset of the
    pairs whose distance is at most pad, found with a uniform grid instead of all M^2 pairs: the cell
    side h is the mean segment length (at least 4 pad), each segment is sampled every h/2 and each
    sample enters the cells its box of half-side h/4 + pad overlaps (one to four), so every cell a
    segment passes within pad of holds it. The samples number about 3 M whatever the lengths, so
    time and memory are O(M log M + P), P the pairs sharing a cell. Up to SMALL_SET segments, all pairs.
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 2)
    ends = np.asarray(ends, dtype=float).reshape(-1, 2)
    m = len(starts)
    if m < 2:
        return np.zeros((0, 2), dtype=np.int64)
    if m <= SMALL_SET:
        return np.stack(np.triu_indices(m, 1), axis=1).astype(np.int64)
    lengths = np.linalg.norm(ends - starts, axis=1)
    span = float(np.max(np.abs(np.concatenate([starts, ends])))) or 1.0
    # 1e-12 of the coordinates' size keeps cell indices within int64 whatever the lengths
    h = max(float(lengths.mean()), 4.0 * pad, 1e-12 * span)
    counts = np.ceil(lengths / (0.5 * h)).astype(np.int64) + 1
    owner = np.repeat(np.arange(m), counts)
    first = np.cumsum(counts) - counts
    t = (np.arange(len(owner)) - first[owner]) / np.maximum(counts[owner] - 1, 1)
    samples = starts[owner] + t[:, None] * (ends - starts)[owner]
    reach = 0.25 * h + pad
    lo = np.floor((samples - reach) / h).astype(np.int64)
    hi = np.floor((samples + reach) / h).astype(np.int64)
    cells, owners = [], []
    for dx in (0, 1):
        for dy in (0, 1):
            keep = (lo[:, 0] + dx <= hi[:, 0]) & (lo[:, 1] + dy <= hi[:, 1])
            cells.append(np.stack([lo[keep, 0] + dx, lo[keep, 1] + dy], axis=1))
            owners.append(owner[keep])
    cell = np.concatenate(cells)
    who = np.concatenate(owners)
    # one entry per (cell, segment), grouped by cell
    order = np.lexsort((who, cell[:, 1], cell[:, 0]))
    cell, who = cell[order], who[order]
    fresh = np.ones(len(who), dtype=bool)
    fresh[1:] = np.any(cell[1:] != cell[:-1], axis=1) | (who[1:] != who[:-1])
    cell, who = cell[fresh], who[fresh]
    new_cell = np.ones(len(who), dtype=bool)
    new_cell[1:] = np.any(cell[1:] != cell[:-1], axis=1)
    group_start = np.flatnonzero(new_cell)
    group_size = np.diff(np.append(group_start, len(who)))
    # every entry pairs with the later entries of its cell
    group_of = np.repeat(np.arange(len(group_start)), group_size)
    later = group_start[group_of] + group_size[group_of] - 1 - np.arange(len(who))
    left = np.repeat(np.arange(len(who)), later)
    step = np.arange(len(left)) - np.repeat(np.cumsum(later) - later, later) + 1
    i, j = who[left], who[left + step]
    # sort and drop repeats (np.unique hashes int64 keys, several times slower here)
    key = np.sort(np.minimum(i, j) * m + np.maximum(i, j))
    key = key[np.append(True, key[1:] != key[:-1])] if len(key) else key
    return np.stack([key // m, key % m], axis=1)


def segment_crossings(starts: np.ndarray, ends: np.ndarray, endpoint_ids: np.ndarray
                      ) -> list[tuple[int, int, np.ndarray]]:
    """Pairs of segments that meet anywhere but at a shared endpoint.

    starts, ends: (M, 2) segment endpoints in m; endpoint_ids: (M, 2) key-point indices of the
    endpoints, so segments sharing a key point are only reported when they overlap. Segments of zero
    length are skipped (callers report them as such). Returns (i, j, point), i < j, sorted, with point
    (2,) where they meet. Candidates come from ``near_pairs``, so a boundary of 10,000 key points is
    checked in O(M log M).
    """
    starts = np.asarray(starts, dtype=float).reshape(-1, 2)
    ends = np.asarray(ends, dtype=float).reshape(-1, 2)
    ids = np.asarray(endpoint_ids).reshape(-1, 2)
    if len(starts) <= SCALAR_SET:
        a, b = starts.tolist(), ends.tolist()
        if all(math.isfinite(c) for seg in a + b for c in seg):
            return _few_segment_crossings(a, b, ids.tolist())
    pairs = near_pairs(starts, ends, ON_LINE_M)
    if not len(pairs):
        return []
    lo = np.minimum(starts, ends) - ON_LINE_M
    hi = np.maximum(starts, ends) + ON_LINE_M
    i, j = pairs[:, 0], pairs[:, 1]
    boxes = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
    i, j = i[boxes], j[boxes]
    shared = ((ids[i, :, None] == ids[j, None, :]).any(axis=(1, 2)))
    hit, at = segment_intersections(starts[i], ends[i], starts[j], ends[j], shared)
    return [(int(a), int(b), p) for a, b, p in zip(i[hit], j[hit], at[hit])]


def _few_segment_crossings(starts: list, ends: list, ids: list) -> list[tuple[int, int, np.ndarray]]:
    """``segment_crossings`` for a few finite segments (lists of [x, y] and [id, id]) in plain floats.

    The same pairs, box test and arithmetic as ``segment_intersections``, operation for operation
    (every +, -, *, / and sqrt of float64 rounds alike in numpy and Python), so the same hits and
    points to the bit; numpy's per-call overhead on a panel's 3 to 6 edges cost 20 times the work.
    """
    out = []
    m = len(starts)
    boxes = [(min(p[0], q[0]) - ON_LINE_M, min(p[1], q[1]) - ON_LINE_M, max(p[0], q[0]) + ON_LINE_M,
              max(p[1], q[1]) + ON_LINE_M) for p, q in zip(starts, ends)]
    for i in range(m):
        bi = boxes[i]
        for j in range(i + 1, m):
            bj = boxes[j]
            if not (bi[0] <= bj[2] and bi[1] <= bj[3] and bj[0] <= bi[2] and bj[1] <= bi[3]):
                continue
            shared = ids[i][0] in ids[j] or ids[i][1] in ids[j]
            point = _pair_intersection(starts[i], ends[i], starts[j], ends[j], shared)
            if point is not None:
                out.append((i, j, np.array(point)))
    return out


def _pair_intersection(p1: list, p2: list, q1: list, q2: list, shared: bool) -> tuple[float, float] | None:
    """One pair of ``segment_intersections`` in plain floats: the point (x, y), or None for no hit."""
    r0, r1, s0, s1 = p2[0] - p1[0], p2[1] - p1[1], q2[0] - q1[0], q2[1] - q1[1]
    qp0, qp1 = q1[0] - p1[0], q1[1] - p1[1]
    len_r, len_s = math.sqrt(r0 * r0 + r1 * r1), math.sqrt(s0 * s0 + s1 * s1)
    proper = len_r > ON_LINE_M and len_s > ON_LINE_M
    if not proper:
        return None
    denom = r0 * s1 - r1 * s0
    scale = max(max(len_r, len_s), 1e-12)
    parallel = abs(denom) < PARALLEL_SIN * scale * scale
    if not parallel:
        t = (qp0 * s1 - qp1 * s0) / denom
        u = (qp0 * r1 - qp1 * r0) / denom
        tol_t, tol_u = ON_LINE_M / len_r, ON_LINE_M / len_s
        inside = -tol_t <= t and t <= 1 + tol_t and -tol_u <= u and u <= 1 + tol_u
        at_ends = (t <= tol_t or t >= 1 - tol_t) and (u <= tol_u or u >= 1 - tol_u)
        if inside and not (shared and at_ends):
            return (p1[0] + t * r0, p1[1] + t * r1)
        return None
    rr = len_r * len_r
    t0 = (qp0 * r0 + qp1 * r1) / rr
    t1 = ((q2[0] - p1[0]) * r0 + (q2[1] - p1[1]) * r1) / rr
    lo, hi = max(0.0, min(t0, t1)), min(1.0, max(t0, t1))
    collinear = abs(qp0 * r1 - qp1 * r0) <= ON_LINE_M * len_r
    if collinear and (hi - lo) * len_r > ON_LINE_M:
        mid = 0.5 * (lo + hi)
        return (p1[0] + mid * r0, p1[1] + mid * r1)
    return None


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def segment_intersections(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray, shared: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Where each pair of segments p1-p2, q1-q2 (P, 2 each, m) meets other than at a shared endpoint.

    shared: (P,) bool, the two segments share a key point. Returns (hit (P,) bool, point (P, 2)):
    a crossing or touching point within ON_LINE_M, or for collinear segments the middle of their
    overlap when it is longer than ON_LINE_M. A pair with a segment shorter than ON_LINE_M never hits:
    a zero-length segment has no direction to cross with (it is a problem of its own).
    """
    p1, p2, q1, q2 = (np.asarray(v, dtype=float).reshape(-1, 2) for v in (p1, p2, q1, q2))
    shared = np.asarray(shared, dtype=bool).reshape(-1)
    r, s, qp = p2 - p1, q2 - q1, q1 - p1
    len_r, len_s = np.linalg.norm(r, axis=1), np.linalg.norm(s, axis=1)
    proper = (len_r > ON_LINE_M) & (len_s > ON_LINE_M)
    denom = _cross(r, s)
    scale = np.maximum(np.maximum(len_r, len_s), 1e-12)
    parallel = np.abs(denom) < PARALLEL_SIN * scale * scale
    safe_denom = np.where(parallel, 1.0, denom)
    safe_r, safe_s = np.where(proper, len_r, 1.0), np.where(proper, len_s, 1.0)
    t = _cross(qp, s) / safe_denom
    u = _cross(qp, r) / safe_denom
    tol_t, tol_u = ON_LINE_M / safe_r, ON_LINE_M / safe_s
    inside = (-tol_t <= t) & (t <= 1 + tol_t) & (-tol_u <= u) & (u <= 1 + tol_u)
    at_ends = ((t <= tol_t) | (t >= 1 - tol_t)) & ((u <= tol_u) | (u >= 1 - tol_u))
    crossing = proper & ~parallel & inside & ~(shared & at_ends)
    point = p1 + t[:, None] * r
    # parallel: overlapping only if collinear and the overlap is longer than a point
    rr = safe_r * safe_r
    t0 = np.einsum("ij,ij->i", qp, r) / rr
    t1 = np.einsum("ij,ij->i", q2 - p1, r) / rr
    lo, hi = np.maximum(0.0, np.minimum(t0, t1)), np.minimum(1.0, np.maximum(t0, t1))
    collinear = np.abs(_cross(qp, r)) <= ON_LINE_M * safe_r
    overlap = proper & parallel & collinear & ((hi - lo) * safe_r > ON_LINE_M)
    point = np.where(overlap[:, None], p1 + (0.5 * (lo + hi))[:, None] * r, point)
    return crossing | overlap, point


def _segment_intersection(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray,
                          shared: set[int]) -> np.ndarray | None:
    """Where two segments meet other than at a shared endpoint, else None (``segment_intersections``
    for one pair; shared: the key points they share)."""
    hit, point = segment_intersections(p1, p2, q1, q2, np.array([bool(shared)]))
    return point[0] if hit[0] else None


def close_pairs(points: np.ndarray, distance: float) -> np.ndarray:
    """Index pairs (P, 2), i < j, sorted, of points (N, 2) closer than distance (m); O(N log N)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    pairs = near_pairs(points, points, distance)
    if not len(pairs):
        return pairs
    near = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1) < distance
    return pairs[near]


def merge_close_points(points: np.ndarray, distance: float) -> np.ndarray:
    """For each of points (N, 2) the index of the point it merges into: the lowest index of its cluster.

    A cluster is the points linked by chains of pairs closer than distance (m), so the result does not
    depend on the order in which pairs are found. Returns (N,) int.
    """
    n = len(points)
    parent = list(range(n))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for a, b in close_pairs(points, distance).tolist():
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([root(k) for k in range(n)], dtype=np.int64)
