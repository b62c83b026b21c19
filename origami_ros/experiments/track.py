"""Measure a throw from a side video, as the paper did (``origami track``), with OpenCV (no ROS).

The camera looks level at the throw's plane, so the plane is imaged at one scale (``pixels_per_m``:
given, or from two image points a known distance apart, e.g. two tape marks). Then:

1. Detection: each frame's pixels of the sphere's colour (HSV: hue within HUE_TOLERANCE, saturated
   and bright enough), cleaned by a morphological opening; blobs whose area fits a sphere of
   ``sphere_radius_m`` (from a quarter of its disc to a streak BLUR_AREA_FACTOR times it) and that
   the frame's edge does not cut are candidates, at their centroid; one smaller than the sphere's disc
   whose enclosing circle is the sphere's (partly hidden behind the sheet) at that circle's centre.
2. Tracking: candidates are linked frame to frame by proximity (within MAX_SPEED_M_S); the sphere is
   the track that travels furthest. Anything of the same colour that stays put (clutter) loses.
3. Flight: a ballistic path (u linear in t, v quadratic with the known gravity, 9.81 m/s^2 x
   pixels_per_m) through the last MIN_FLIGHT_FRAMES frames before the ground, grown backward frame
   by frame while each earlier frame lies within NOISE_MULTIPLE times the centroids' scatter (about
   the path of the frames already in it) of it: the sphere rolling off the arm moves almost
   ballistically already, so a fixed tolerance would take frames from before its release.
4. Release: where the velocity of the frames before the flight (a quadratic fit) meets the flight's:
   at release the velocity is continuous and only the acceleration jumps, so the two velocities
   cross there, between two frames. When the sphere is not seen before its flight (on this catapult
   the sheet hides it on the arm), half a frame before the first flight frame. Launch speed and
   angle are the flight's velocity then; the release's uncertainty of half a frame is the launch
   speed's main error (gravity changes the vertical speed by 9.81 m/s^2 x 8 ms = 8 cm/s at 60 fps).
5. Landing: where the flight's path reaches the ground with the sphere's centre one radius above it
   (``ground_y_px``, given, or where the sphere rolls once it is down); the distance is counted from
   ``origin_px`` (default: the sphere's first tracked position), horizontally.

Refusals, each a sentence in ``refusals``: no moving sphere of that colour; too few flight frames to fit;
the sphere left the frame before it landed (the launch is still measured); the ground not seen.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .jsonable import finite

GRAVITY_M_S2 = 9.81
HUE_TOLERANCE = 12            # OpenCV hue units (0..179): about 24 deg of hue either side
MIN_SATURATION, MIN_VALUE = 90, 60
BLUR_AREA_FACTOR = 8.0        # a 60 fps streak of a 1.6 m/s sphere is about 3 diameters long
MAX_SPEED_M_S = 3.0           # faster than any throw of this catapult (about 1.6 m/s at landing)
MAX_GAP_FRAMES = 3            # a detection may be missing this many frames within a track
FIT_TOLERANCE_PX = 2.5        # no frame of a flight lies further than this from its path (a blurred
                              # streak's centroid scatters by 1.6 px at 60 fps)
MIN_FLIGHT_FRAMES = 4
NOISE_MULTIPLE = 3.0          # an earlier frame is still in flight within 3 scatters of the path
MIN_TOLERANCE_PX = 1.0        # ... and never closer than a pixel (MJPG's blocks, a partly hidden outline)
ROLLING_FRAMES = 3            # frames on the ground that show where it is, when it is not given
PRE_RELEASE_FRAMES = 4
PARTIAL_AREA = 0.85           # a blob under 85 % of the sphere's disc is a partly hidden sphere
CIRCLE_MATCH = 0.15           # a blob's enclosing circle within 15 % of the sphere's radius is the sphere's outline
BORDER_PX = 2.0               # a sphere within its radius and this of the image edge is leaving it


@dataclass(frozen=True)
class TrackResult:
    """What the video shows. times_s: (K,) of the tracked frames (frame / fps). pixels: (K, 2) (u, v)
    centroids. launch_speed_m_s, launch_angle_deg (above horizontal), release_s: None when refused.
    landing_distance_m, landing_s: None when refused. refusals, notes: sentences."""

    video: str
    fps: float
    frames: int
    pixels_per_m: float
    times_s: tuple[float, ...]
    pixels: tuple[tuple[float, float], ...]
    origin_px: tuple[float, float] | None
    ground_y_px: float | None
    launch_speed_m_s: float | None
    launch_angle_deg: float | None
    release_s: float | None
    landing_distance_m: float | None
    landing_s: float | None
    flight_frames: int
    refusals: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    fit: dict = field(default_factory=dict)

    @property
    def refusal(self) -> str:
        return "; ".join(self.refusals)


def scale_from_two_points(u1: float, v1: float, u2: float, v2: float, metres: float) -> float:
    """pixels_per_m from two image points ``metres`` apart in the throw's plane; ValueError if degenerate."""
    if not (metres > 0 and math.isfinite(metres)):
        raise ValueError(f"--two-points: the distance must be > 0 m, got {metres}")
    pixels = math.hypot(u2 - u1, v2 - v1)
    if pixels < 10:
        raise ValueError(f"--two-points: the points are {pixels:.1f} px apart; pick two marks at least 10 px apart")
    return pixels / metres


def _hue(rgb: tuple[int, int, int]) -> int:
    import cv2

    pixel = np.uint8([[list(rgb[::-1])]])          # BGR
    return int(cv2.cvtColor(pixel, cv2.COLOR_BGR2HSV)[0, 0, 0])


def detect(frame_bgr: np.ndarray, hue: int, radius_px: float) -> list[tuple[float, float, float]]:
    """Candidates (u, v, area px) of the sphere's colour and size in one frame."""
    import cv2

    hsv = cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2HSV)
    h = hsv[:, :, 0].astype(int)
    distance = np.minimum(np.abs(h - hue), 180 - np.abs(h - hue))
    mask = ((distance <= HUE_TOLERANCE) & (hsv[:, :, 1] >= MIN_SATURATION) & (hsv[:, :, 2] >= MIN_VALUE)
            ).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask)
    disc = math.pi * radius_px ** 2
    height, width = mask.shape
    out = []
    for k in range(1, count):
        area = float(stats[k, cv2.CC_STAT_AREA])
        x, y, w, h = (int(stats[k, c]) for c in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH,
                                                  cv2.CC_STAT_HEIGHT))
        if not 0.25 * disc <= area <= BLUR_AREA_FACTOR * disc:
            continue
        if x == 0 or y == 0 or x + w == width or y + h == height:
            continue                     # cut by the frame's edge: its centroid is not the sphere's centre
        u, v = float(centroids[k, 0]), float(centroids[k, 1])
        if area < PARTIAL_AREA * disc:
            # a sphere partly hidden (behind the sheet) keeps its outline on the visible side: while
            # more than half of it shows, the smallest circle around the blob is the sphere itself
            # (a whole sphere keeps its centroid, which is less noisy than the outline's extremes)
            points = np.column_stack(np.nonzero(labels[y:y + h, x:x + w] == k))[:, ::-1] + (x, y)
            (cu, cv_), r = cv2.minEnclosingCircle(points.astype(np.float32))
            if abs(r - radius_px) <= CIRCLE_MATCH * radius_px:
                u, v = float(cu), float(cv_)
        out.append((u, v, area))
    return out


def _link(detections: list[list[tuple[float, float, float]]], gate_px: float) -> list[list[tuple[int, float, float]]]:
    """Tracks of (frame, u, v): each candidate joins the nearest track last seen within MAX_GAP_FRAMES
    and ``gate_px`` per frame of gap, else starts one."""
    tracks: list[list[tuple[int, float, float]]] = []
    for k, candidates in enumerate(detections):
        taken: set[int] = set()
        for u, v, _ in sorted(candidates, key=lambda c: -c[2]):
            best, best_d = None, math.inf
            for i, track in enumerate(tracks):
                last_k, lu, lv = track[-1]
                gap = k - last_k
                if i in taken or not 1 <= gap <= MAX_GAP_FRAMES + 1:
                    continue
                d = math.hypot(u - lu, v - lv)
                if d <= gate_px * gap and d < best_d:
                    best, best_d = i, d
            if best is None:
                tracks.append([(k, u, v)])
                taken.add(len(tracks) - 1)
            else:
                tracks[best].append((k, u, v))
                taken.add(best)
    return tracks


def _travel(track: list[tuple[int, float, float]]) -> float:
    p = np.array([(u, v) for _, u, v in track])
    return float(np.max(np.linalg.norm(p - p[0], axis=1))) if len(p) > 1 else 0.0


def _ballistic(t: np.ndarray, p: np.ndarray, g_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Least squares of u = u0 + a t, v = v0 + b t + g t^2 / 2: ((u0, a), (v0, b)) and residuals (K,)."""
    design = np.stack([np.ones_like(t), t], axis=1)
    cu, *_ = np.linalg.lstsq(design, p[:, 0], rcond=None)
    cv, *_ = np.linalg.lstsq(design, p[:, 1] - 0.5 * g_px * t ** 2, rcond=None)
    fit_u = design @ cu
    fit_v = design @ cv + 0.5 * g_px * t ** 2
    return np.array([cu, cv]), np.hypot(p[:, 0] - fit_u, p[:, 1] - fit_v)


def track_video(path: str | Path, pixels_per_m: float, *, color_rgb: tuple[int, int, int],
                sphere_radius_m: float = 0.01, fps: float | None = None, ground_y_px: float | None = None,
                origin_px: tuple[float, float] | None = None) -> TrackResult:
    """Track the sphere through ``path``; OSError when the video cannot be read, ValueError for bad options."""
    import cv2

    if not (pixels_per_m > 0 and math.isfinite(pixels_per_m)):
        raise ValueError(f"--scale must be > 0 pixels per metre, got {pixels_per_m}")
    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        raise OSError(f"{path}: OpenCV cannot open this video")
    rate = float(fps or capture.get(cv2.CAP_PROP_FPS) or 0.0)
    if not rate > 0:
        raise ValueError(f"{path}: the video does not say its frame rate; pass --fps")
    hue = _hue(color_rgb)
    radius_px = sphere_radius_m * pixels_per_m
    detections, size = [], None
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        size = frame.shape[1], frame.shape[0]
        detections.append(detect(frame, hue, radius_px))
    capture.release()
    frames = len(detections)
    if frames == 0:
        raise OSError(f"{path}: no frames could be read")
    empty = TrackResult(str(path), rate, frames, pixels_per_m, (), (), origin_px, ground_y_px, None, None, None, None,
                        None, 0)
    tracks = _link(detections, MAX_SPEED_M_S * pixels_per_m / rate + 2 * radius_px)
    moving = [t for t in tracks if _travel(t) > 3 * radius_px]
    if not moving:
        return _with(empty, refusals=(f"no moving sphere of colour {color_rgb} (about {2 * radius_px:.0f} px across) "
                                      f"in the video",))
    track = max(moving, key=_travel)
    k = np.array([f for f, _, _ in track])
    t = k / rate
    p = np.array([(u, v) for _, u, v in track])
    refusals, notes = [], []
    if len([c for c in tracks if _travel(c) > 3 * radius_px]) > 1:
        notes.append(f"{len(moving) - 1} other moving blob(s) of that colour were left out")
    origin = origin_px
    if origin is None:
        origin = (float(p[0, 0]), float(p[0, 1]))
        if k[0] > 1:
            notes.append(f"the sphere is first seen in frame {k[0]}: the distance counts from there "
                         f"(pass --origin-px for its start)")
    g_px = GRAVITY_M_S2 * pixels_per_m
    width, height = size
    # the ground: given, or where the sphere rolls once it is down (the lowest level it keeps)
    centre_ground = None if ground_y_px is None else ground_y_px - radius_px
    if centre_ground is None:
        # from its lowest point (the impact) on, a sphere that rolls on keeps its centre a radius up
        after = p[int(np.argmax(p[:, 1])):, 1]
        if len(after) >= ROLLING_FRAMES and np.ptp(after) <= 2 * FIT_TOLERANCE_PX:
            centre_ground = float(np.median(after))
            notes.append(f"ground from the sphere rolling on it: centre at row {centre_ground:.1f}")
    down = np.flatnonzero(p[:, 1] >= centre_ground - 1.0) if centre_ground is not None else np.zeros(0, int)
    # the flight: grow a ballistic fit backward from the last frame before the ground
    last = int(down[0]) - 1 if down.size else len(p) - 1
    leaving = bool(down.size == 0 and (p[-1, 0] < radius_px + BORDER_PX or p[-1, 0] > width - radius_px - BORDER_PX
                                       or p[-1, 1] < radius_px + BORDER_PX or p[-1, 1] > height - radius_px - BORDER_PX
                                       or k[-1] < frames - 1))
    first = last - MIN_FLIGHT_FRAMES + 1
    if first < 0 or np.any(np.diff(k[first:last + 1]) > 1):
        refusals.append(f"too few free-flight frames ({max(0, last + 1)}) to fit a trajectory: a higher frame rate "
                        f"or a longer view is needed")
        return _with(empty, times_s=tuple(t), pixels=tuple(map(tuple, p)), origin_px=origin, refusals=tuple(refusals),
                     notes=tuple(notes), ground_y_px=ground_y_px)
    coef, res = _ballistic(t[first:last + 1], p[first:last + 1], g_px)
    if np.max(res) > FIT_TOLERANCE_PX:
        refusals.append(f"the last {MIN_FLIGHT_FRAMES} frames before the ground do not follow a ballistic path "
                        f"(off by {np.max(res):.1f} px): not a free flight")
        return _with(empty, times_s=tuple(t), pixels=tuple(map(tuple, p)), origin_px=origin, refusals=tuple(refusals),
                     notes=tuple(notes), ground_y_px=ground_y_px)
    # an earlier frame joins the flight while it lies within NOISE_MULTIPLE times the centroids' scatter
    # about the path of the frames already in it (a clean 240 fps video scatters by a few tenths of a
    # pixel, a blurred 60 fps one by a pixel or more)
    def tolerance(residuals: np.ndarray) -> float:
        scatter = math.sqrt(float(np.sum(residuals ** 2)) / max(1, 2 * len(residuals) - 4))
        return min(FIT_TOLERANCE_PX, max(MIN_TOLERANCE_PX, NOISE_MULTIPLE * scatter))

    while first > 0 and k[first] - k[first - 1] == 1:
        trial, grown = _ballistic(t[first - 1:last + 1], p[first - 1:last + 1], g_px)
        if grown[0] > tolerance(res) or np.max(grown) > FIT_TOLERANCE_PX:
            break
        first, coef, res = first - 1, trial, grown
    (u0, a), (v0, b) = coef
    # release: where the pre-flight velocity (a quadratic fit of the frames before) meets the flight's
    pre = slice(max(0, first - PRE_RELEASE_FRAMES), first)
    release = t[first]
    if first - pre.start >= 3 and np.all(np.diff(k[pre.start:first + 1]) == 1):
        tp, pp = t[pre], p[pre]
        qu, qv = np.polyfit(tp, pp[:, 0], 2), np.polyfit(tp, pp[:, 1], 2)
        # velocity difference, linear in t: alpha + beta t per coordinate
        alpha = np.array([qu[1] - a, qv[1] - b])
        beta = np.array([2 * qu[0], 2 * qv[0] - g_px])
        if np.dot(beta, beta) > 0:
            release = float(np.clip(-np.dot(alpha, beta) / np.dot(beta, beta), t[first - 1], t[first]))
    else:
        # the sphere was not seen just before its flight (the sheet hides it on the arm): it left the
        # sheet after the last frame that did not show it in flight, so half a frame before the first
        before = t[first - 1] if first > 0 and k[first] - k[first - 1] == 1 else t[first] - 1.0 / rate
        release = 0.5 * (before + t[first])
        notes.append("the sphere is not seen before its flight: the release is placed half a frame before the "
                     "first flight frame (uncertain by half a frame)")
    du, dv = a, b + g_px * release
    speed = math.hypot(du, dv) / pixels_per_m
    angle = math.degrees(math.atan2(-dv, abs(du)))
    landing = landing_s = None
    if centre_ground is None:
        refusals.append("the ground is not seen (the sphere never rests on it in view): pass --ground-y"
                        if not leaving else "the sphere left the frame before it landed: landing distance not measured")
    elif leaving or not down.size:
        refusals.append("the sphere left the frame before it landed: landing distance not measured")
    else:
        # v0 + b t + g t^2 / 2 = centre_ground: the later root
        c = v0 - centre_ground
        disc = b * b - 2 * g_px * c
        if disc < 0:
            refusals.append("the fitted flight never reaches the ground level")
        else:
            landing_s = float((-b + math.sqrt(disc)) / g_px)
            landing = abs(u0 + a * landing_s - origin[0]) / pixels_per_m
    return TrackResult(str(path), rate, frames, pixels_per_m, tuple(float(x) for x in t), tuple(map(tuple, p.tolist())),
                       origin, ground_y_px, speed, angle, float(release), landing, landing_s, last - first + 1,
                       tuple(refusals), tuple(notes),
                       {"u0_px": float(u0), "u_rate_px_s": float(a), "v0_px": float(v0), "v_rate_px_s": float(b),
                        "gravity_px_s2": g_px, "centre_ground_px": centre_ground})


def _with(result: TrackResult, **changes) -> TrackResult:
    from dataclasses import replace

    return replace(result, **changes)


def write_track(result: TrackResult, out: str | Path) -> Path:
    """track.json and overlay.png (the path on the video's frame of the highest flight point) in ``out``."""
    import cv2

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = asdict(result)
    data["refusal"] = result.refusal
    (out / "track.json").write_text(json.dumps(finite(data), indent=2))
    capture = cv2.VideoCapture(result.video)
    pick = int(round(result.times_s[int(np.argmin([v for _, v in result.pixels]))] * result.fps)) if result.pixels else 0
    frame = None
    for k in range(pick + 1):
        ok, image = capture.read()
        if not ok:
            break
        frame = image
    capture.release()
    if frame is not None:
        for u, v in result.pixels:
            cv2.circle(frame, (int(round(u)), int(round(v))), 2, (0, 0, 255), -1)
        fit = result.fit
        if fit and result.release_s is not None:
            end = result.landing_s if result.landing_s is not None else result.times_s[-1]
            ts = np.linspace(result.release_s, end, 60)
            pts = np.stack([fit["u0_px"] + fit["u_rate_px_s"] * ts,
                            fit["v0_px"] + fit["v_rate_px_s"] * ts + 0.5 * fit["gravity_px_s2"] * ts ** 2], axis=1)
            cv2.polylines(frame, [np.round(pts).astype(np.int32)], False, (255, 255, 0), 1)
            if result.landing_s is not None:
                cv2.drawMarker(frame, tuple(int(round(c)) for c in pts[-1]), (0, 255, 255), cv2.MARKER_CROSS, 12, 2)
        if result.origin_px is not None:
            cv2.drawMarker(frame, tuple(int(round(c)) for c in result.origin_px), (255, 0, 255),
                           cv2.MARKER_TILTED_CROSS, 10, 2)
        cv2.imwrite(str(out / "overlay.png"), frame)
    return out / "track.json"
