"""Offscreen pictures of a run (PNG) and animations (GIF) with MuJoCo's renderer.

Set MUJOCO_GL=egl (the CLI does) before mujoco is imported to render on the CPU without a screen.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .simulation import Simulation


def default_camera(sim: Simulation) -> mujoco.MjvCamera:
    """A three-quarter view that frames the sheet and its objects."""
    points = [sim.flex_vertices()]
    points += [sim.object_position(o.name)[None] for o in sim.pattern.objects]
    pts = np.concatenate(points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = 0.5 * (lo + hi)
    cam.distance = max(0.08, 2.2 * float(np.linalg.norm(hi - lo)))
    cam.azimuth = 135.0
    cam.elevation = -25.0
    return cam


class Recorder:
    """Collects frames during a run; ``on_step`` goes to run_episode's hook.

    fps: frames per simulated second. width, height: pixels.
    """

    def __init__(self, sim: Simulation, fps: float = 25.0, width: int = 480, height: int = 360,
                 camera: mujoco.MjvCamera | None = None):
        self.sim = sim
        self.renderer = mujoco.Renderer(sim.model, height, width)
        self.camera = camera or default_camera(sim)
        self.period = 1.0 / fps
        self.next_time = 0.0
        self.frames: list[np.ndarray] = []

    def on_step(self, sim: Simulation) -> None:
        if sim.time + 1e-12 >= self.next_time:
            self.frames.append(self.snapshot())
            self.next_time += self.period

    def snapshot(self) -> np.ndarray:
        """(H, W, 3) uint8 picture of the current state."""
        self.renderer.update_scene(self.sim.data, self.camera)
        return self.renderer.render().copy()

    def save(self, path: str | Path) -> Path:
        """Write a GIF of the frames, or a PNG of the last state, by the file's suffix."""
        import imageio.v3 as iio

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() == ".gif":
            frames = self.frames or [self.snapshot()]
            iio.imwrite(path, np.stack(frames), duration=int(1000 * self.period), loop=0)
        elif path.suffix.lower() == ".png":
            iio.imwrite(path, self.snapshot())
        else:
            raise ValueError(f"--render expects a .png or .gif path, got '{path.name}'")
        return path

    def close(self) -> None:
        self.renderer.close()
