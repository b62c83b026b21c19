"""Simulated throws for the comparison and the calibration: under the ideal profile, or replaying
the horn angles a trial recorded (no ROS).

The replay (``HornReplay``) moves the simulated horns along the recorded angles through
``run_episode``'s ``controller`` hook. A position servo following them as targets was tried first and
dropped: the ideal servo (kp 2 N m/rad) sags 0.1 rad under the sheet's load, so its horns would not
have done what the real ones did.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..designs.catapult import catapult
from ..optimize.objective import DEFAULT_PRESET, Evaluation, failed_throw, score_throw
from ..pattern.materials import DEFAULT_FOLD_SET
from ..pattern.types import CreasePattern
from .bag import JointSeries
from .physics import apply_physics
from .trial import motion_start


@dataclass(frozen=True)
class SimulatedThrow:
    """evaluation: the scored throw. horn_time: (K,) s from the profile's start. horn_angle: (K, N)
    rad, the simulated horns relative to their start, joint_states order."""

    evaluation: Evaluation
    horn_time: np.ndarray
    horn_angle: np.ndarray


def throw_pattern(design: Mapping[str, float], physics: Mapping[str, float] | None = None,
                  fold_set: str = DEFAULT_FOLD_SET) -> CreasePattern:
    """The catapult at ``design`` (theta deg, l m) with physical parameters ``physics`` (``experiments.physics``)."""
    pattern = catapult(float(design["fold_angle_deg"]), float(design["arm_length_m"]), fold_set=fold_set)
    return apply_physics(pattern, physics or {})


class HornReplay:
    """A ``run_episode`` controller that moves the simulated horns as a recording says they moved.

    Before every step it sets each motor joint's angle and speed (MuJoCo's qpos and qvel of the
    horn, which carries its wing rigidly) to the recorded horn's turn since its rest, interpolated
    linearly between samples, added to the simulated horn's settled start; from the profile's start
    (``trial.motion_start``) on. So the horns do exactly what the real ones did, whatever the motor
    model would have made of the command: the difference to the ideal-profile throw is the motors'
    share of a sim-to-real gap, and what remains is the sheet's and the contact's. Overriding the
    horn's state is clean because nothing but the horn's own degree of freedom is overwritten: the
    sheet feels the horn only through the positions and speeds of the wing it carries.

    series: the recorded joint_states, joint names as the pattern's motors.
    """

    def __init__(self, series: JointSeries):
        start = motion_start(series)
        self.names = series.names
        keep = series.time >= start
        self.time = np.concatenate([[0.0], series.time[keep] - start])
        turned = series.position - series.position[0]
        self.angle = np.vstack([np.zeros((1, len(series.names))), turned[keep]])
        self._speed = np.gradient(self.angle, self.time, axis=0) if len(self.time) > 1 else np.zeros_like(self.angle)
        self._layout = None

    def __call__(self, sim) -> None:
        if self._layout is None:
            missing = [n for n in self.names if n not in sim.control_names]
            if missing:
                raise ValueError(f"replay: the simulation has no motor {', '.join(missing)}")
            index = [sim.control_names.index(n) for n in self.names]
            qpos = np.array([sim.model.joint(sim.joint_names[i]).qposadr[0] for i in index])
            dof = np.array([sim.model.joint(sim.joint_names[i]).dofadr[0] for i in index])
            self._layout = (qpos, dof, np.array(sim.data.qpos[qpos]))
        qpos, dof, rest = self._layout
        t = sim.time - sim.profile_start_s
        if t < 0.0:
            return
        for j in range(len(self.names)):
            sim.data.qpos[qpos[j]] = rest[j] + np.interp(t, self.time, self.angle[:, j])
            sim.data.qvel[dof[j]] = np.interp(t, self.time, self._speed[:, j]) if t <= self.time[-1] else 0.0


def simulate_throw(pattern: CreasePattern, design: Mapping[str, float], preset: str = DEFAULT_PRESET,
                   fold_set: str = DEFAULT_FOLD_SET, replay: JointSeries | None = None) -> SimulatedThrow:
    """Build and run ``pattern``'s throw at ``preset``, its horns under the profile or replaying
    ``replay`` (``HornReplay``); a failure is an Evaluation with its reason (``optimize.objective.
    score_throw``'s rule), never an exception."""
    from ..model.presets import resolve
    from ..sim import Simulation, run_episode

    start = time.perf_counter()
    times: list[float] = []
    angles: list[np.ndarray] = []
    try:
        chosen = resolve(None, preset)
        sim = Simulation.from_pattern(pattern, chosen.settings, chosen.refinement)
        motor_index = [sim.control_names.index(m.name) for m in pattern.motors]

        def on_step(s) -> None:
            times.append(s.time - s.profile_start_s)
            angles.append(s.joint_positions()[motor_index])

        report = run_episode(sim, until_decided=True, on_step=on_step,
                             controller=HornReplay(replay) if replay is not None else None)
    except Exception as error:  # noqa: BLE001 - a model that does not build or run is a failed throw
        return SimulatedThrow(failed_throw(design, preset, f"{type(error).__name__}: {error}",
                                           time.perf_counter() - start, fold_set=fold_set),
                              np.zeros(0), np.zeros((0, len(pattern.motors))))
    evaluation = score_throw(design, report, preset, time.perf_counter() - start, fold_set)
    return SimulatedThrow(evaluation, np.array(times), np.array(angles).reshape(len(times), len(pattern.motors)))
