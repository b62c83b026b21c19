"""Videos of simulated throws from a side camera, with their truth: what ``origami track`` is tested on.

A throw of the catapult is simulated once for its truth (where the sphere started, where it first
touched the ground, its velocity when it last touched the sheet) and its extent, then again for the
frames: MuJoCo's offscreen renderer through a pinhole camera on the -x side, level, looking along +x
at the throw's plane (x = 0, the catapult's symmetry plane). For a point in that plane the image is
an exact scale: ``pixels_per_m`` = f / D with f = (H / 2) / tan(fovy / 2) and D the camera's
distance to the plane. The sphere is drawn green (it is blue in the model, like nothing else here),
so a colour picks it out; the sheet keeps its salmon.

Options that make the video harder, as a real one can be: ``clutter`` (coloured boxes and spheres
behind the throw, some of the sphere's own colour, drawn into the scene only: the physics is
untouched), ``blur`` (each frame the mean of BLUR_SUBFRAMES renders spread over the frame's
interval, centred on its time: an open shutter at 1/fps), ``lookat_shift_m`` (the camera aimed
elsewhere along the throw, so the sphere can leave the frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..optimize.objective import DEFAULT_PRESET
from .simulate import throw_pattern

SPHERE_RGBA = (0.1, 0.8, 0.2, 1.0)
SPHERE_RGB_255 = (26, 204, 51)
BLUR_SUBFRAMES = 5
AFTER_LANDING_S = 0.1           # the video goes on this long after the first ground contact
BEFORE_RELEASE_S = 0.1           # ... and starts this long before the sphere leaves the sheet
# shadows and reflections off: a third of the render time on the CPU, and a real side view of a
# desk has neither the model's light nor its mirror floor
RENDER_FLAGS_OFF = ("mjRND_SHADOW", "mjRND_REFLECTION")


@dataclass(frozen=True)
class ThrowTruth:
    """From the simulation. distance_m: horizontal, start to first ground contact. launch_speed_m_s,
    launch_angle_deg (above horizontal, positive up): the sphere's velocity at its last contact with
    the sheet (release_s, s). start_m, landing_m: (y, z) in the throw plane, m."""

    distance_m: float
    launch_speed_m_s: float
    launch_angle_deg: float
    release_s: float
    landing_s: float
    start_m: tuple[float, float]
    landing_m: tuple[float, float]


@dataclass(frozen=True)
class RenderedThrow:
    """A video file and what is known about it: fps, pixels_per_m (in the throw plane), ground_y_px
    (the image row of the ground plane in the throw plane), start_px (u, v: the sphere's start, which
    the sheet hides from a side camera), video_start_s (sim time of frame 0), truth (sim times)."""

    path: Path
    fps: float
    pixels_per_m: float
    ground_y_px: float
    start_px: tuple[float, float]
    video_start_s: float
    truth: ThrowTruth
    frames: int


def _run(sim, on_step) -> None:
    from ..sim.runner import Episode

    episode = Episode(sim)
    landed_at = None
    limit = int(round((sim.pattern.task.seconds + AFTER_LANDING_S) / sim.model.opt.timestep))
    for _ in range(limit):
        if not episode.step():
            raise RuntimeError(f"the throw diverged: {episode.divergence}")
        on_step(sim)
        if landed_at is None and episode.task.decided():
            landed_at = sim.time
        if landed_at is not None and sim.time >= landed_at + AFTER_LANDING_S:
            return


def throw_truth(sim) -> ThrowTruth:
    """Simulate ``sim``'s throw and measure the truth (contacts of the sphere geom, each step)."""
    from ..model import names

    ball = sim.model.geom(names.object_body("ball")).id
    ground = sim.model.geom(names.GROUND).id
    rows = []

    def on_step(s) -> None:
        n = s.data.ncon
        pairs = np.asarray(s.data.contact.geom[:n]) if n else np.zeros((0, 2), dtype=int)
        others = {int(a if b == ball else b) for a, b in pairs if ball in (a, b)}
        rows.append((s.time, *s.object_position("ball"), *s.object_velocity("ball"),
                     bool(others - {ground}), ground in others))

    _run(sim, on_step)
    a = np.array(rows, dtype=float)
    start = a[0, 1:4]
    grounded = np.flatnonzero(a[:, 8] > 0)
    if grounded.size == 0:
        raise RuntimeError("the sphere never touched the ground")
    land = int(grounded[0])
    on_sheet = np.flatnonzero(a[:land, 7] > 0)
    if on_sheet.size == 0:
        raise RuntimeError("the sphere never touched the sheet")
    release = int(on_sheet[-1]) + 1
    vy, vz = a[release, 5], a[release, 6]
    return ThrowTruth(float(np.linalg.norm(a[land, 1:3] - start[:2])), float(math.hypot(vy, vz)),
                      float(math.degrees(math.atan2(vz, abs(vy)))), float(a[release, 0]), float(a[land, 0]),
                      (float(start[1]), float(start[2])), (float(a[land, 2]), float(a[land, 3])))


@dataclass(frozen=True)
class VideoSpec:
    """One video of a throw: its file (.avi, MJPG), frame rate and the options of the module docstring."""

    path: Path
    fps: float
    clutter: bool = False
    blur: bool = False
    lookat_shift_m: float = 0.0
    seed: int = 0


class _Video:
    """One VideoSpec being rendered: camera, frame times, writer."""

    def __init__(self, spec: VideoSpec, sim, truth: ThrowTruth, width: int, height: int):
        import cv2
        import mujoco

        self.spec = spec
        # frame the throw: from the start to the landing, the launch height above
        y0, y1 = sorted((truth.start_m[0], truth.landing_m[0]))
        top = max(truth.start_m[1], 0.05) + 0.05
        span = max(y1 - y0 + 0.12, (top + 0.02) * width / height)
        fovy = float(sim.model.vis.global_.fovy)
        distance = 0.5 * span * height / width / math.tan(math.radians(fovy) / 2.0)
        lookat = np.array([0.0, 0.5 * (y0 + y1) + spec.lookat_shift_m, 0.5 * top])
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = lookat
        self.camera.distance = distance
        self.camera.azimuth, self.camera.elevation = 0.0, 0.0      # along +x, level: image right is world -y
        self.pixels_per_m = 0.5 * height / math.tan(math.radians(fovy) / 2.0) / distance
        self.ground_y_px = 0.5 * height + lookat[2] * self.pixels_per_m
        self.start_px = (0.5 * width - (truth.start_m[0] - lookat[1]) * self.pixels_per_m,
                         0.5 * height - (truth.start_m[1] - lookat[2]) * self.pixels_per_m)
        self.props = _clutter(np.random.default_rng(spec.seed), lookat, span, top) if spec.clutter else []
        spec.path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = cv2.VideoWriter(str(spec.path), cv2.VideoWriter_fourcc(*"MJPG"), float(spec.fps),
                                      (width, height))
        if not self.writer.isOpened():
            raise OSError(f"{spec.path}: OpenCV cannot write an MJPG video here")
        fps = spec.fps
        offsets = ((np.arange(BLUR_SUBFRAMES) - (BLUR_SUBFRAMES - 1) / 2.0) / (BLUR_SUBFRAMES * fps)
                   if spec.blur else np.zeros(1))
        # frame k at t0 + k / fps, its sub-frames spread around it
        self.t0 = max(0.0, truth.release_s - BEFORE_RELEASE_S)
        count = int(math.floor((truth.landing_s + AFTER_LANDING_S - self.t0) * fps)) + 1
        self.times = [[max(0.0, self.t0 + k / fps + o) for o in offsets] for k in range(count)]
        self.pending = sorted((t, i) for i, row in enumerate(self.times) for t in row)
        self.cursor = 0
        self.images: dict[int, list[np.ndarray]] = {}
        self.frames = 0

    def due(self, time_s: float) -> tuple[int, float] | None:
        """(frame, its sub-frame's time s) of the next sub-frame due by ``time_s`` (s), or None."""
        if self.cursor < len(self.pending) and self.pending[self.cursor][0] <= time_s:
            at, frame = self.pending[self.cursor]
            return frame, at
        return None

    def add(self, frame: int, image: np.ndarray) -> None:
        import cv2

        self.cursor += 1
        self.images.setdefault(frame, []).append(image.astype(np.float32))
        if len(self.images[frame]) == len(self.times[frame]):
            mean = np.mean(self.images.pop(frame), axis=0).clip(0, 255).astype(np.uint8)
            self.writer.write(cv2.cvtColor(mean, cv2.COLOR_RGB2BGR))
            self.frames += 1


def render_throw_videos(design: Mapping[str, float], specs: list[VideoSpec], *, preset: str = DEFAULT_PRESET,
                        width: int = 640, height: int = 360) -> list[RenderedThrow]:
    """Simulate ``design``'s throw twice (for its truth, then for the frames of every video at once)
    and write each of ``specs``; their truth."""
    import mujoco

    from ..model.presets import resolve
    from ..model import names
    from ..sim import Simulation

    chosen = resolve(None, preset)
    sim = Simulation.from_pattern(throw_pattern(design), chosen.settings, chosen.refinement)
    truth = throw_truth(sim)
    sim.model.geom_rgba[sim.model.geom(names.object_body("ball")).id] = SPHERE_RGBA
    renderer = mujoco.Renderer(sim.model, height, width)
    videos = [_Video(spec, sim, truth, width, height) for spec in specs]
    # each frame shows the state at its own time, linearly between the two physics steps around it:
    # a frame drawn at the nearest step would be up to half a step off, 0.4 mm at the sphere's 1.6 m/s
    model = sim.model
    shown = mujoco.MjData(model)
    quaternions = [int(model.jnt_qposadr[j]) + 3 for j in range(model.njnt)
                   if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    previous = {"time": None, "qpos": None}

    def on_step(s) -> None:
        before_t, before_q = previous["time"], previous["qpos"]
        previous["time"], previous["qpos"] = s.time, np.array(s.data.qpos)
        if before_t is None:
            return
        for video in videos:
            while (due := video.due(s.time)) is not None:
                frame, at = due
                weight = (at - before_t) / (s.time - before_t) if at > before_t else 0.0
                shown.qpos[:] = before_q + weight * (s.data.qpos - before_q)
                for a in quaternions:
                    shown.qpos[a:a + 4] /= np.linalg.norm(shown.qpos[a:a + 4])
                mujoco.mj_forward(model, shown)
                renderer.update_scene(shown, video.camera)
                for flag in RENDER_FLAGS_OFF:
                    renderer.scene.flags[getattr(mujoco.mjtRndFlag, flag)] = False
                for kind, size, pos, rgba in video.props:
                    _add_geom(renderer.scene, kind, size, pos, rgba)
                video.add(frame, renderer.render())

    try:
        _run(sim, on_step)
    finally:
        renderer.close()
        for video in videos:
            video.writer.release()
    return [RenderedThrow(v.spec.path, float(v.spec.fps), float(v.pixels_per_m), float(v.ground_y_px),
                          (float(v.start_px[0]), float(v.start_px[1])), v.t0, truth, v.frames) for v in videos]


def _clutter(rng: np.random.Generator, lookat: np.ndarray, span: float, top: float) -> list:
    """Boxes and spheres behind the throw's plane (x 0.15 to 0.4 m), random colours, some of them the
    sphere's green: a tracker must tell them by their motion."""
    props = []
    for k in range(24):
        pos = np.array([rng.uniform(0.15, 0.4), lookat[1] + rng.uniform(-0.9, 0.9) * span,
                        rng.uniform(0.0, top + 0.1)])
        rgba = SPHERE_RGBA if k % 6 == 0 else (*rng.uniform(0.1, 1.0, 3), 1.0)
        if k % 2:
            props.append(("sphere", np.array([rng.uniform(0.008, 0.03)] * 3), pos, rgba))
        else:
            props.append(("box", rng.uniform(0.005, 0.04, 3), pos, rgba))
    return props


def _add_geom(scene, kind: str, size: np.ndarray, pos: np.ndarray, rgba) -> None:
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    geom_type = mujoco.mjtGeom.mjGEOM_SPHERE if kind == "sphere" else mujoco.mjtGeom.mjGEOM_BOX
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], geom_type, np.asarray(size, dtype=float),
                        np.asarray(pos, dtype=float), np.eye(3).reshape(-1), np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1
