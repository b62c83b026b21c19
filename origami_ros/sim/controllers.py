"""Closed-loop controllers that a pattern's task needs (the balancer's); open-loop tasks need none."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..model import names
from ..pattern.types import CreasePattern
from .simulation import Simulation

Controller = Callable[[Simulation], None]

# The balance controller tilts the panel with this name; its key points give the top's centre.
TOP_PANEL = "top"


@dataclass(frozen=True)
class BalanceGains:
    """PD gains of the balance law, mapping the sphere's state to a commanded slope of the top.

    kp: 1/m, commanded slope (m of rise per m across the top) per metre of sphere offset from the
    top's centre. kd: s/m, commanded slope per m/s of sphere velocity (the top barely translates).
    max_slope: dimensionless cap on the commanded slope, so one step never asks for a steep tilt.
    """

    kp: float = 3.0
    kd: float = 1.0
    max_slope: float = 0.25


class BalanceController:
    """PD balance law for a legged platform: raise the side of the top the sphere sits on.

    Each step it measures the sphere's horizontal offset e (m) and velocity v (m/s) relative to the
    centroid of the top panel's key points, forms the slope vector g = kp e + kd v (dimensionless,
    capped at max_slope), and adds g . r_a (m) to each actuator's scripted target, where r_a is the
    horizontal lever (m) from the top's centre to that actuator's key point. A rise on the sphere's
    side makes the top slope back toward the centre; the velocity term damps the roll. The law is
    stateless, so repeated episodes are bit-identical.
    """

    def __init__(self, pattern: CreasePattern, ball: str, gains: BalanceGains = BalanceGains()):
        self.pattern = pattern
        self.ball = ball
        self.gains = gains
        top = next(p for p in pattern.panels if p.name == TOP_PANEL)
        self._top_bodies = tuple(names.key_point_body(k) for k in top.key_points)
        self._lever_points = tuple(names.key_point_body(a.key_point) for a in pattern.actuators)
        self._ids: tuple[np.ndarray, np.ndarray] | None = None

    def _body_ids(self, sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
        # resolved once per model; ids depend only on the compiled model, not on the state
        if self._ids is None:
            self._ids = (np.array([sim.model.body(b).id for b in self._top_bodies]),
                         np.array([sim.model.body(b).id for b in self._lever_points]))
        return self._ids

    def __call__(self, sim: Simulation) -> None:
        top_ids, lever_ids = self._body_ids(sim)
        centre = sim.data.xpos[top_ids].mean(axis=0)
        offset = (sim.object_position(self.ball) - centre)[:2]
        # the top's own speed is millimetres per second against the sphere's centimetres: ignored
        velocity = sim.object_velocity(self.ball)[:2]
        slope = self.gains.kp * offset + self.gains.kd * velocity
        # the norm and the levers' rises in plain products and sums, not BLAS's dot and matrix
        # product, whose rounding (fused multiply-adds or not) follows the CPU: so a run is the same
        # on every machine, and the compiled callback of ``sim.chunks`` takes the same steps
        norm = math.sqrt(slope[0] * slope[0] + slope[1] * slope[1])
        if norm > self.gains.max_slope:
            slope *= self.gains.max_slope / norm
        levers = sim.data.xpos[lever_ids][:, :2] - centre[:2]
        targets = sim.targets()
        # the pattern's scripted targets (already applied this step) are the baseline
        targets[: len(lever_ids)] += levers[:, 0] * slope[0] + levers[:, 1] * slope[1]
        lo = np.array([c.ctrl_range[0] for c in sim.controls])
        hi = np.array([c.ctrl_range[1] for c in sim.controls])
        sim.set_targets(np.clip(targets, lo, hi))


def controller_for(pattern: CreasePattern) -> Controller | None:
    """The controller a pattern's task calls for, or None when its profile drives it.

    Each task kind says which (``sim.tasks``): a ``balance`` task with an object and a panel named
    ``top`` gets a BalanceController over its actuators; every other kind gets None.
    """
    from .tasks import task_class  # tasks builds on this module's controllers

    return task_class(pattern).controller_for(pattern)
