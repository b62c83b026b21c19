"""Run an episode of a pattern's task under the stability guard and report what happened."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..pattern.tasks import TaskMetrics
from . import chunks
from .controllers import BalanceController
from .flight import CHECK_EVERY_STEPS, Flight, FlightShortcut
from .guard import Divergence, GuardLimits, StabilityGuard
from .simulation import Settling, Simulation
from .tasks import (
    LAUNCH_HEIGHT_M, BalanceTask, EpisodeTask, FoldTask, LiftTask, LocomotionTask, NoTask, RollTask, ThrowTask,
    task_for,
)

_clock = time.perf_counter  # the wall clock a run's speed is measured with
# the tasks whose read-outs the chunks' callback takes (``chunks.TASK_*``), by exact class: a
# subclass may read more
_CHUNK_TASKS = {NoTask: chunks.TASK_NONE, LocomotionTask: chunks.TASK_NONE, LiftTask: chunks.TASK_OBJECT,
                RollTask: chunks.TASK_OBJECT, ThrowTask: chunks.TASK_THROW, FoldTask: chunks.TASK_FOLD,
                BalanceTask: chunks.TASK_BALANCE}


@dataclass(frozen=True)
class RunReport:
    """What a run did.

    seconds: simulated time, s. wall_time_s: s. steps_per_second and real_time_factor: measured.
    max_edge_strain: largest |l/l0 - 1| seen. max_penetration_m: deepest contact seen, m.
    objects: final (3,) positions per object, m. metrics: the task's read-outs (its kind's
    dataclass, SI units; None when the run diverged).
    trajectory: {object: (S, 4) rows of (t, x, y, z)} when recorded.
    settling: how the start settled before the profile (None when the task starts as built).
    flight: the thrown object's flight handed over to the closed form (None: simulated throughout).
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
    metrics: TaskMetrics | None
    warnings: dict
    trajectory: dict = field(default_factory=dict)
    settling: Settling | None = None
    flight: Flight | None = None

    def metric_values(self) -> dict:
        """The task's read-outs by field name (JSON-ready); empty when the run diverged."""
        return self.metrics.to_dict() if self.metrics is not None else {}

    def summary(self) -> str:
        lines = [
            f"pattern            {self.pattern}",
            f"simulated          {self.seconds:.3f} s in {self.steps} steps, wall {self.wall_time_s:.3f} s",
            f"speed              {self.steps_per_second:,.0f} steps/s, real-time factor {self.real_time_factor:.2f}",
            f"stable             {'yes' if self.stable else 'NO: ' + str(self.divergence)}",
            f"largest edge strain {100 * self.max_edge_strain:.3f} %",
            f"deepest penetration {1000 * self.max_penetration_m:.3f} mm",
            "settled start      " + ("as built" if self.settling is None else self.settling.describe()),
            "flight             " + ("simulated" if self.flight is None else self.flight.describe()),
            "mujoco warnings    " + (", ".join(f"{name} x {count}" for name, count in self.warnings.items())
                                     if self.warnings else "none"),
        ]
        for name, pos in self.objects.items():
            lines.append(f"object {name:<11} ended at ({pos[0]:+.4f}, {pos[1]:+.4f}, {pos[2]:+.4f}) m")
        for key, value in self.metric_values().items():
            lines.append(f"{key:<19}{value:.4f}" if isinstance(value, float) else f"{key:<19}{value}")
        return "\n".join(lines)


class Episode:
    """One episode of a pattern's task, a physics step at a time, under the stability guard.

    ``run_episode`` loops over it; an environment (``origami_ros.envs``) drives it a control
    period at a time. Building it resets ``sim``. follow_profile: drive the pattern's scripted
    targets before each step. controller: called before each step, after the profile.
    record_every: keep object positions every N steps.
    """

    def __init__(self, sim: Simulation, *, follow_profile: bool = True, limits: GuardLimits | None = None,
                 record_every: int = 0, controller: Callable[[Simulation], None] | None = None,
                 closed_form_flight_steps: int = 0):
        """closed_form_flight_steps: hand a thrown object's flight to the closed form
        (``sim.flight``) where the scene allows it, for an episode of this many steps in all
        (0: simulate every flight)."""
        self.sim = sim
        self.follow_profile = follow_profile
        self.controller = controller
        self.record_every = record_every
        sim.reset()
        self.guard = StabilityGuard(sim, limits)
        self.task: EpisodeTask = task_for(sim)
        self.steps = 0
        self.divergence: Divergence | None = None
        self.max_strain = sim.edge_strain()
        self.max_penetration = sim.penetration()
        self.trajectory: dict[str, list] = {o.name: [] for o in sim.pattern.objects} if record_every else {}
        self.wall_time_s = 0.0
        self.total_steps = closed_form_flight_steps
        self.flight: Flight | None = None
        self._shortcut: FlightShortcut | None = None
        if closed_form_flight_steps and isinstance(self.task, ThrowTask) and not record_every:
            shortcut = FlightShortcut(sim, self.task.object, self.guard.limits.max_strain)
            self._shortcut = shortcut if shortcut.eligible else None

    @property
    def finished(self) -> bool:
        """Whether nothing is left to simulate: the flight went to the closed form."""
        return self.flight is not None

    @property
    def stable(self) -> bool:
        return self.divergence is None

    def step(self) -> bool:
        """Advance one physics step and take its read-outs; False (and nothing stepped) once the
        run has diverged, True otherwise."""
        if self.divergence is not None:
            return False
        sim = self.sim
        start = _clock()
        if self.follow_profile:
            sim.apply_profile()
        if self.controller is not None:
            self.controller(sim)
        sim.step()
        index = self.steps
        self.steps = index + 1
        guard = self.guard
        divergence = self.divergence = guard.check(index)
        if divergence is None:
            self.task.update()
            if guard.last_strain > self.max_strain:
                self.max_strain = guard.last_strain
            if guard.last_penetration > self.max_penetration:
                self.max_penetration = guard.last_penetration
            if self.record_every and index % self.record_every == 0:
                for name, rows in self.trajectory.items():
                    rows.append((sim.time, *sim.object_position(name)))
            if self._shortcut is not None and index % CHECK_EVERY_STEPS == 0:
                self._hand_over_flight()
        self.wall_time_s += _clock() - start
        return divergence is None

    def run(self, steps: int, until_decided: bool = False) -> None:
        """Step until ``steps`` steps in all, a divergence, or with ``until_decided`` the task decided
        (or its flight handed to the closed form): in chunks inside MuJoCo where the callback knows
        all of this episode's work (``sim.chunks``), else a step at a time; the same either way."""
        stepper = self._chunk_stepper()
        if stepper is not None:
            wall, start = self.wall_time_s, _clock()
            stepper.episode(self, steps, until_decided, _CHUNK_TASKS[type(self.task)], LAUNCH_HEIGHT_M,
                            CHECK_EVERY_STEPS)
            self.wall_time_s = wall + (_clock() - start)
            return
        decided = self.task.decided
        while self.steps < steps:
            if not self.step() or (until_decided and (decided() or self.finished)):
                break

    def _chunk_stepper(self) -> "chunks.ChunkStepper | None":
        """The sim's chunk stepper where it can run this episode: a task whose read-outs it takes, no
        trajectory to record, no controller but the balancer's."""
        if type(self.task) not in _CHUNK_TASKS or self.record_every:
            return None
        stepper = self.sim.chunk_stepper()
        controller = self.controller
        if stepper is None or controller is None:
            return stepper
        if type(controller) is BalanceController and stepper.balance_supported():
            return stepper
        return None

    def _hand_over_flight(self) -> None:
        """Give the thrown object's flight to the closed form if it is launched, not yet down, and
        out of everything's reach for the rest of it: the task then reads what the flight gives."""
        task = self.task
        if not task.launched or task.first_ground is not None:
            return
        flight = self._shortcut.try_hand_over(self.total_steps - self.steps)
        if flight is None:
            return
        task.max_height = max(task.max_height, flight.peak_height_m)
        if flight.landing is not None:
            task.first_ground = flight.landing
            task.thrown = task.launched
        self.flight = flight

    def report(self) -> RunReport:
        sim, wall = self.sim, self.wall_time_s
        return RunReport(
            pattern=sim.pattern.name, seconds=sim.time, steps=self.steps, wall_time_s=wall,
            steps_per_second=self.steps / wall if wall > 0 else float("inf"),
            real_time_factor=sim.time / wall if wall > 0 else float("inf"),
            stable=self.stable, divergence=self.divergence, max_edge_strain=self.max_strain,
            max_penetration_m=self.max_penetration,
            objects=self._final_positions(),
            metrics=self.task.metrics() if self.stable else None, warnings=sim.warnings(),
            trajectory={k: np.array(v) for k, v in self.trajectory.items()},
            settling=sim.settling, flight=self.flight,
        )

    def _final_positions(self) -> dict[str, np.ndarray]:
        """Each object's position at the end: where the closed-form flight landed the thrown one."""
        out = {o.name: self.sim.object_position(o.name) for o in self.sim.pattern.objects}
        if self.flight is not None and self.flight.landing is not None:
            out[self.task.object] = np.array(self.flight.landing)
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
    which is what sweeps and the optimizer want; stability tests run the full length. Such a run
    also hands a thrown object's flight to the closed form once nothing can reach it (the
    ``closed_form_flight`` effect; the report's ``flight`` says when), unless it renders
    (``on_step``) or records trajectories.
    """
    seconds = float(seconds if seconds is not None else sim.pattern.task.seconds)
    steps = int(round(seconds / sim.model.opt.timestep))
    flight = steps if until_decided and on_step is None and sim.built.effects.closed_form_flight else 0
    episode = Episode(sim, follow_profile=follow_profile, limits=limits, record_every=record_every,
                      controller=controller, closed_form_flight_steps=flight)
    if on_step is None:
        episode.run(steps, until_decided)
        return episode.report()
    step, decided = episode.step, episode.task.decided
    for _ in range(steps):
        if not step() or (until_decided and (decided() or episode.finished)):
            break
        if on_step is not None:
            on_step(sim)
    return episode.report()
