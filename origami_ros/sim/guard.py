"""A stability guard that watches a run and stops it with a report of when and where it diverged."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .kernels import GUARD_ENERGY, GUARD_NON_FINITE, GUARD_OK, GUARD_SPEED, GUARD_WARNING, guard_scan
from .simulation import Simulation


@dataclass(frozen=True)
class Divergence:
    """Why and where a run was stopped. time: s; step: index; where: the body or flex involved."""

    time: float
    step: int
    reason: str
    where: str

    def __str__(self) -> str:
        return f"diverged at t={self.time:.4f} s (step {self.step}): {self.reason} at {self.where}"


@dataclass(frozen=True)
class GuardLimits:
    """Bounds no healthy gram-scale origami run comes near.

    max_strain: edge |l/l0 - 1| (a panel tearing). max_speed: m/s or rad/s of any degree of
    freedom (the sheet and its payloads move at a few m/s at most). max_kinetic_energy: J.
    """

    max_strain: float = 0.5
    max_speed: float = 200.0
    max_kinetic_energy: float = 50.0


class StabilityGuard:
    """Checks a Simulation after each step; ``check`` returns a Divergence or None."""

    def __init__(self, sim: Simulation, limits: GuardLimits | None = None):
        self.sim = sim
        self.limits = limits or GuardLimits()
        # views into MjData, whose arrays stay where they are for its life
        d = sim.data
        self._qpos, self._qvel, self._energy, self._edges = d.qpos, d.qvel, d.energy, d.flexedge_length
        self._no_rows = (np.zeros(0, dtype=np.int32), np.zeros(0))
        self._counts = sim.warning_counts()
        self._warned = self._counts.copy()
        # 1 / rest length of every flex edge, 1/m (none: a model without flex edges)
        self._inverse_rest = sim._inverse_rest if sim._inverse_rest is not None else np.zeros(0)
        self.last_strain = sim.edge_strain()
        # deepest contact at the last check that passed, m (``Simulation.penetration``)
        self.last_penetration = sim.penetration()

    def check(self, step: int) -> Divergence | None:
        """The Divergence the present state shows at ``step``, else None (and ``last_strain`` updated).

        One compiled pass tests everything (``kernels.guard_scan``); only a run that tripped pays
        for finding where."""
        d, limits = self.sim.data, self.limits
        rows = (d.efc_type, d.efc_pos) if d.ncon else self._no_rows
        verdict, strain, depth = guard_scan(self._qpos, self._qvel, self._energy, self._edges, self._inverse_rest,
                                            self._counts, self._warned, limits.max_speed,
                                            limits.max_kinetic_energy, limits.max_strain, *rows)
        if verdict == GUARD_OK:
            self.last_strain, self.last_penetration = strain, depth
            return None
        sim = self.sim
        if verdict == GUARD_NON_FINITE:
            bad = np.flatnonzero(~np.isfinite(d.qvel)) if not np.all(np.isfinite(d.qvel)) else \
                np.flatnonzero(~np.isfinite(d.qpos))
            return Divergence(sim.time, step, "non-finite state (NaN or infinity)", self._dof_body(int(bad[0])))
        if verdict == GUARD_WARNING:
            name = mujoco.mjtWarning(int(np.argmax(self._counts > self._warned))).name
            return Divergence(sim.time, step, f"MuJoCo warning {name}", self._warning_where(name))
        if verdict == GUARD_SPEED:
            fastest = float(np.abs(d.qvel).max())
            return Divergence(sim.time, step, f"speed {fastest:.3g} exceeds {limits.max_speed:g}",
                              self._dof_body(int(np.argmax(np.abs(d.qvel)))))
        if verdict == GUARD_ENERGY:
            return Divergence(sim.time, step, f"kinetic energy {d.energy[1]:.3g} J exceeds "
                                              f"{limits.max_kinetic_energy:g} J", "the whole model")
        self.last_strain = strain
        return Divergence(sim.time, step, f"edge strain {strain:.3g} exceeds {limits.max_strain:g}",
                          self._worst_edge())

    def _dof_body(self, dof: int) -> str:
        m = self.sim.model
        body = int(m.dof_bodyid[dof])
        return f"body {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)}"

    def _warning_where(self, name: str) -> str:
        w = self.sim.data.warning[int(getattr(mujoco.mjtWarning, name))]
        return f"index {w.lastinfo}"

    def _worst_edge(self) -> str:
        m, d = self.sim.model, self.sim.data
        e = int(np.argmax(np.abs(d.flexedge_length * self.sim._inverse_rest - 1.0)))
        flex = int(np.searchsorted(m.flex_edgeadr, e, side="right") - 1)
        v0, v1 = m.flex_edge[e]
        body0 = m.flex_vertbodyid[m.flex_vertadr[flex] + v0]
        body1 = m.flex_vertbodyid[m.flex_vertadr[flex] + v1]
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_FLEX, flex)
        b0 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body0)
        b1 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body1)
        return f"flex {name}, edge {b0}-{b1}"
