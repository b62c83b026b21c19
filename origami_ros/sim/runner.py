"""Run an episode of a pattern's task under the stability guard and report what happened."""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..model import names
from .guard import Divergence, GuardLimits, StabilityGuard
from .simulation import Simulation

# A thrown object counts as launched once it rises this far (m) above its start: a sphere that
# merely rolls off the arm never does, and scores no distance.
LAUNCH_HEIGHT_M = 0.01
# With until_decided, a throw that has not risen this long (s) after the actuation ends never will
# (on 60 random catapult designs, 0.1 s and 0.3 s gave identical distances).
NOT_LAUNCHED_AFTER_S = 0.1


@dataclass(frozen=True)
class RunReport:
    """What a run did.

    seconds: simulated time, s. wall_time_s: s. steps_per_second and real_time_factor: measured.
    max_edge_strain: largest |l/l0 - 1| seen. max_penetration_m: deepest contact seen, m.
    objects: final (3,) positions per object, m. metrics: task read-outs (SI units).
    trajectory: {object: (S, 4) rows of (t, x, y, z)} when recorded.
    """

    pattern: str
    seconds: float
    steps: int
    wall_time_s: float
    steps_per_second: float
    real_time_factor: float
    stable: bool
    divergence: Divergence | None
    max_edge_strain: float
    max_penetration_m: float
    objects: dict
    metrics: dict
    warnings: dict
    trajectory: dict = field(default_factory=dict)

    def summary(self) -> str:
        lines = [
            f"pattern            {self.pattern}",
            f"simulated          {self.seconds:.3f} s in {self.steps} steps, wall {self.wall_time_s:.3f} s",
            f"speed              {self.steps_per_second:,.0f} steps/s, real-time factor {self.real_time_factor:.2f}",
            f"stable             {'yes' if self.stable else 'NO: ' + str(self.divergence)}",
            f"largest edge strain {100 * self.max_edge_strain:.3f} %",
            f"deepest penetration {1000 * self.max_penetration_m:.3f} mm",
            "mujoco warnings    " + (", ".join(f"{name} x {count}" for name, count in self.warnings.items())
                                     if self.warnings else "none"),
        ]
        for name, pos in self.objects.items():
            lines.append(f"object {name:<11} ended at ({pos[0]:+.4f}, {pos[1]:+.4f}, {pos[2]:+.4f}) m")
        for key, value in self.metrics.items():
            lines.append(f"{key:<19}{value:.4f}" if isinstance(value, float) else f"{key:<19}{value}")
        return "\n".join(lines)


class _TaskMonitor:
    """Per-step bookkeeping for a task's metric, with vectorised contact checks."""

    def __init__(self, sim: Simulation):
        self.sim = sim
        task = sim.pattern.task
        self.kind = task.kind
        self.object = task.object
        self.start_centroid = sim.sheet_centroid()
        self.start_extent = float(np.ptp(sim.flex_vertices()[:, 2]))
        self.max_extent = self.start_extent
        if self.object is not None:
            self.start = sim.object_position(self.object)
            self.gid = sim.model.geom(names.object_body(self.object)).id
            self.ground = sim.model.geom(names.GROUND).id
            self.max_height = float(self.start[2])
            self.first_ground: np.ndarray | None = None
            self.launched = False
            self.thrown = False
            self.on_top_time = 0.0

    def update(self) -> None:
        sim, d = self.sim, self.sim.data
        if self.kind == "fold":
            self.max_extent = max(self.max_extent, float(np.ptp(sim.flex_vertices()[:, 2])))
        if self.object is None:
            return
        pos = sim.object_position(self.object)
        self.max_height = max(self.max_height, float(pos[2]))
        n = d.ncon
        touching_ground = touching_sheet = False
        if n:
            g1 = d.contact.geom1[:n]
            g2 = d.contact.geom2[:n]
            near = d.contact.dist[:n] < 1e-4
            mine = ((g1 == self.gid) | (g2 == self.gid)) & near
            touching_ground = bool(np.any(mine & ((g1 == self.ground) | (g2 == self.ground))))
            flex = d.contact.flex[:n]
            touching_sheet = bool(np.any(mine & ((flex[:, 0] >= 0) | (flex[:, 1] >= 0))))
        if self.kind == "throw":
            if pos[2] - self.start[2] > LAUNCH_HEIGHT_M:
                self.launched = True
            if touching_ground and self.first_ground is None:
                self.first_ground = pos.copy()
                # only a sphere that flew before it first touched the ground was thrown
                self.thrown = self.launched
        if self.kind == "balance" and touching_sheet and not touching_ground:
            self.on_top_time += sim.model.opt.timestep

    def decided(self) -> bool:
        """True once the task's metric can no longer change: the object has touched the ground
        (thrown or rolled off), or the actuation ended NOT_LAUNCHED_AFTER_S ago and it never rose."""
        if self.kind != "throw":
            return False
        if self.first_ground is not None:
            return True  # landed, or rolled off onto the ground unlaunched: either way settled
        return not self.launched and self.sim.time > self.sim.track.duration + NOT_LAUNCHED_AFTER_S

    def metrics(self) -> dict:
        sim = self.sim
        out: dict = {}
        if self.kind == "throw":
            landed = self.first_ground is not None
            distance = float(np.linalg.norm((self.first_ground - self.start)[:2])) if landed else 0.0
            out.update(distance_m=distance if self.thrown else 0.0, launched=self.launched, landed=landed,
                       peak_height_m=self.max_height - float(self.start[2]))
        elif self.kind == "lift":
            pos = sim.object_position(self.object)
            out.update(peak_lift_m=self.max_height - float(self.start[2]),
                       final_lift_m=float(pos[2] - self.start[2]))
        elif self.kind == "roll":
            pos = sim.object_position(self.object)
            out.update(rolled_m=float(np.linalg.norm((pos - self.start)[:2])))
        elif self.kind == "balance":
            out.update(time_on_top_s=self.on_top_time)
        elif self.kind == "locomotion":
            out.update(forward_m=float(sim.sheet_centroid()[0] - self.start_centroid[0]))
        elif self.kind == "fold":
            out.update(height_gain_m=self.max_extent - self.start_extent)
        return out


def run_episode(sim: Simulation, seconds: float | None = None, *, follow_profile: bool = True,
                limits: GuardLimits | None = None, record_every: int = 0,
                on_step: Callable[[Simulation], None] | None = None,
                controller: Callable[[Simulation], None] | None = None,
                until_decided: bool = False) -> RunReport:
    """Reset and run for ``seconds`` (default: the pattern's task length) under the guard.

    follow_profile: drive the pattern's scripted targets. controller: called before each step
    (closed-loop control, e.g. the balancer). record_every: keep object positions every N steps.
    on_step: called after each step (rendering). A divergence stops the run and is reported.
    until_decided: stop as soon as the task's metric is settled (a thrown sphere has landed),
    which is what sweeps and the optimizer want; stability tests run the full length.
    """
    seconds = float(seconds if seconds is not None else sim.pattern.task.seconds)
    sim.reset()
    guard = StabilityGuard(sim, limits)
    monitor = _TaskMonitor(sim)
    steps = int(round(seconds / sim.model.opt.timestep))
    max_strain = sim.edge_strain()
    max_pen = sim.penetration()
    trajectory: dict[str, list] = {o.name: [] for o in sim.pattern.objects} if record_every else {}
    divergence = None
    start = wallclock.perf_counter()
    done = 0
    for step in range(steps):
        if follow_profile:
            sim.apply_profile()
        if controller is not None:
            controller(sim)
        sim.step()
        done = step + 1
        divergence = guard.check(step)
        if divergence is not None:
            break
        monitor.update()
        max_strain = max(max_strain, guard.last_strain)
        if until_decided and monitor.decided():
            break
        max_pen = max(max_pen, sim.penetration())
        if record_every and step % record_every == 0:
            for name in trajectory:
                trajectory[name].append((sim.time, *sim.object_position(name)))
        if on_step is not None:
            on_step(sim)
    wall = wallclock.perf_counter() - start
    objects = {o.name: sim.object_position(o.name) for o in sim.pattern.objects}
    metrics = monitor.metrics() if divergence is None else {}
    return RunReport(
        pattern=sim.pattern.name, seconds=sim.time, steps=done, wall_time_s=wall,
        steps_per_second=done / wall if wall > 0 else float("inf"),
        real_time_factor=sim.time / wall if wall > 0 else float("inf"),
        stable=divergence is None, divergence=divergence, max_edge_strain=max_strain,
        max_penetration_m=max_pen, objects=objects, metrics=metrics, warnings=sim.warnings(),
        trajectory={k: np.array(v) for k, v in trajectory.items()},
    )
