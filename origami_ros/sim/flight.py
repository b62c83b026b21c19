"""A thrown object's flight in closed form, once nothing can reach it (no ROS).

After its last contact a thrown sphere is moved by gravity alone, so where it lands follows from
projectile motion; simulating the rest of the flight adds nothing but steps. ``FlightShortcut``
hands the flight over to that closed form when, and only when, nothing else can still act on it:

- the model has no drag (MuJoCo's medium density and viscosity are 0, the object's free joint has
  no damping), the object is a sphere centred on its body's centre of mass, and it is the only
  free object;
- it touches nothing now (no contact of its geom, at any distance MuJoCo reports);
- along the whole remaining path, up to where it lands, it stays out of reach of everything else:
  - every other geom it may collide with: a fixed one within its bounding sphere of where it is, one
    on a motor's horn within its distance from the hinge axis plus its bounding radius;
  - the sheet: all of it lies within (1 + max_strain) x its path length along the flex edges from
    any vertex carried by a horn (or fixed), plus that vertex's distance from the hinge, where
    max_strain is the stability guard's limit: a sheet strained further has diverged, and the run
    is reported as such.

The path is the integrator's own: each step v += g h, then x += v h (MuJoCo's semi-implicit update
of a free body under gravity alone, with the model's timestep h), and the landing is the first
step at which the sphere is within ``TOUCHING_M`` of the ground, as ``ThrowTask`` counts it. So the
closed form gives the landing the simulation would have given, to rounding
(``test_flight`` compares them), and the run reports when it handed over.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from ..model import names
from .simulation import TOUCHING_M, Simulation

# a free object's path is checked for hand-over every this many steps after it lost contact: the
# check integrates the whole remaining path, and a hand-over a few steps later changes nothing
# but the steps saved
CHECK_EVERY_STEPS = 10


@dataclass(frozen=True)
class Flight:
    """A flight handed over to the closed form.

    handed_over_s: sim time of the hand-over, s. landed_s: sim time of the landing step, s (None:
    it would not land within the episode). steps_skipped: physics steps not simulated. landing:
    (3,) where the object's centre is at the landing step, m (None if it does not land).
    peak_height_m: the highest its centre gets after the hand-over, m (world z).
    """

    handed_over_s: float
    landed_s: float | None
    steps_skipped: int
    landing: np.ndarray | None
    peak_height_m: float

    def describe(self) -> str:
        """One line for a run's summary."""
        end = f"lands at t={self.landed_s:.4f} s" if self.landed_s is not None else "does not land in time"
        return f"closed form from t={self.handed_over_s:.4f} s ({self.steps_skipped} steps not simulated), {end}"


@njit(cache=True)
def _path(x0: np.ndarray, v0: np.ndarray, gravity: np.ndarray, h: float, steps: int, low: float,
          balls: np.ndarray) -> tuple[int, np.ndarray, bool]:
    """The free path over at most ``steps`` steps: (landing step j >= 1 or -1, (S, 3) centres, clear).

    Row k is the centre the (k + 1)-th step from now reads (its state before that step's update):
    row 0 is x0, the present state's. Between rows, v += g h then x += v h. The landing is the
    first step whose centre height is below ``low``; clear turns False (and the path stops) at the
    first centre inside a ball of ``balls`` (B, 4) rows (centre x, y, z, radius), m.
    """
    out = np.empty((steps, 3))
    p0, p1, p2 = x0[0], x0[1], x0[2]
    w0, w1, w2 = v0[0], v0[1], v0[2]
    for k in range(steps):
        if k > 0:
            w0 += gravity[0] * h
            w1 += gravity[1] * h
            w2 += gravity[2] * h
            p0 += w0 * h
            p1 += w1 * h
            p2 += w2 * h
        out[k, 0], out[k, 1], out[k, 2] = p0, p1, p2
        for b in range(balls.shape[0]):
            dx, dy, dz = p0 - balls[b, 0], p1 - balls[b, 1], p2 - balls[b, 2]
            if dx * dx + dy * dy + dz * dz <= balls[b, 3] * balls[b, 3]:
                return -1, out[:k + 1], False
        if p2 < low:
            return k + 1, out[:k + 1], True
    return -1, out, True


class FlightShortcut:
    """Hands a thrown object's flight to the closed form; see the module docstring.

    sim: the Simulation whose ``ThrowTask`` watches ``object_name``. max_strain: the stability guard's
    strain limit (dimensionless). Build it at the start of an episode; ``eligible`` says whether the
    scene allows it at all, and ``why_not`` why not.
    """

    def __init__(self, sim: Simulation, object_name: str, max_strain: float):
        self.sim = sim
        m = sim.model
        self.body = m.body(names.object_body(object_name)).id
        self.geom = m.geom(names.object_body(object_name)).id
        self.why_not = self._refusal(object_name)
        self.eligible = not self.why_not
        if not self.eligible:
            return
        joint = int(m.body_jntadr[self.body])
        self._qpos = int(m.jnt_qposadr[joint])
        self._dof = int(m.jnt_dofadr[joint])
        self.radius = float(m.geom_size[self.geom, 0])
        margin = float(m.geom_margin.max(initial=0.0))  # the farthest any contact is made, m
        ground = m.geom(names.GROUND).id
        # ThrowTask's landing: a ground contact (MuJoCo makes one within the pair's margin) closer
        # than TOUCHING_M, i.e. the centre this far above the ground plane
        pair_margin = max(float(m.geom_margin[self.geom]), float(m.geom_margin[ground]))
        self._low = float(m.geom_pos[ground, 2]) + self.radius + min(TOUCHING_M, pair_margin)
        self._balls = self._reach_balls(max_strain, margin, ground)
        self._ball_rows = [tuple(float(v) for v in row) for row in self._balls]

    def _refusal(self, object_name: str) -> str:
        """Why the scene does not allow the closed form ('' when it does)."""
        m, pattern = self.sim.model, self.sim.pattern
        if m.opt.density != 0.0 or m.opt.viscosity != 0.0 or np.any(m.opt.wind != 0.0):
            return "the medium has drag"
        if m.opt.integrator not in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_DISCRETE,
                                    mujoco.mjtIntegrator.mjINT_IMPLICIT, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
            return "the integrator is not a first-order one"
        if m.body_jntnum[self.body] != 1 or m.jnt_type[m.body_jntadr[self.body]] != mujoco.mjtJoint.mjJNT_FREE:
            return f"object '{object_name}' is not free"
        dof = m.jnt_dofadr[m.body_jntadr[self.body]]
        if np.any(m.dof_damping[dof:dof + 6] != 0.0) or m.body_gravcomp[self.body] != 0.0:
            return f"object '{object_name}' is damped or gravity-compensated"
        if m.geom_type[self.geom] != mujoco.mjtGeom.mjGEOM_SPHERE or np.any(m.geom_pos[self.geom] != 0.0) \
                or np.any(m.body_ipos[self.body] != 0.0) or m.body_geomnum[self.body] != 1:
            return f"object '{object_name}' is not one sphere centred on its centre of mass"
        others = [o.name for o in pattern.objects if o.name != object_name and o.free]
        if others:
            return f"another free object ({', '.join(others)}) could reach it"
        return ""

    # --- what could reach it ------------------------------------------------------------------
    def _anchor(self, body: int) -> tuple[np.ndarray, float] | None:
        """(point (3,), radius m) that ``body``'s frame stays within: a body welded to the world stays
        where it is; one on a chain of hinges from the world stays within its distance from the first
        hinge's anchor plus the links in between; None for a body on a slide or free joint."""
        m, d = self.sim.model, self.sim.data
        point = d.xpos[body]
        chain, b = [], body
        while b:
            for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                    return None
                chain.append(j)
            b = int(m.body_parentid[b])
        if not chain:
            return np.array(point), 0.0
        # chain runs from the body towards the world; each hinge keeps every point below it at a
        # fixed distance from its axis, so the reach from the outermost anchor adds up along it
        anchors = [np.array(d.xanchor[j]) for j in reversed(chain)] + [np.array(point)]
        radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(anchors, anchors[1:]))
        return anchors[0], radius

    def _reach_balls(self, max_strain: float, margin: float, ground: int) -> np.ndarray:
        """(B, 4) balls (centre, radius, m) the object's centre must stay out of: each collidable
        geom's reach, and the sheet's from each anchored vertex, grown by the object's radius and
        the contact margin."""
        m, d = self.sim.model, self.sim.data
        pad = self.radius + max(margin, 0.0) + TOUCHING_M
        balls: list[tuple[float, float, float, float]] = []
        for g in range(m.ngeom):
            if g in (self.geom, ground) or not self._may_collide(g):
                continue
            anchor = self._anchor(int(m.geom_bodyid[g]))
            if anchor is None:  # a geom on a sliding body: refuse by an infinite ball
                balls.append((0.0, 0.0, 0.0, np.inf))
                continue
            centre, radius = anchor
            offset = float(np.linalg.norm(d.geom_xpos[g] - d.xpos[m.geom_bodyid[g]]))
            balls.append((*centre, radius + offset + float(m.geom_rbound[g]) + pad))
        balls += self._sheet_balls(max_strain, pad)
        return np.array(balls, dtype=float).reshape(-1, 4)

    def _may_collide(self, g: int) -> bool:
        m = self.sim.model
        a, b = self.geom, g
        return bool((m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a]))

    def _sheet_balls(self, max_strain: float, pad: float) -> list[tuple[float, float, float, float]]:
        """Per anchored flex vertex body, the ball the whole sheet lies in: its anchor's reach plus
        (1 + max_strain) x the longest shortest path along flex edges from it. None anchored: the
        sheet could be anywhere (an infinite ball)."""
        m, d = self.sim.model, self.sim.data
        if m.nflex == 0:
            return []
        # the sheet could touch the object at all?
        if not any((int(m.flex_contype[f]) & int(m.geom_conaffinity[self.geom])) or
                   (int(m.geom_contype[self.geom]) & int(m.flex_conaffinity[f])) for f in range(m.nflex)):
            return []
        graph: dict[int, list[tuple[int, float]]] = {}
        rest = self.sim.rest_edge_lengths()
        for f in range(m.nflex):
            vadr = m.flex_vertadr[f]
            for e in range(m.flex_edgeadr[f], m.flex_edgeadr[f] + m.flex_edgenum[f]):
                a, b = (int(m.flex_vertbodyid[vadr + v]) for v in m.flex_edge[e])
                graph.setdefault(a, []).append((b, float(rest[e])))
                graph.setdefault(b, []).append((a, float(rest[e])))
        thickness = float(m.flex_radius.max())
        balls = []
        for body in graph:
            anchor = self._anchor(body)
            if anchor is None:
                continue
            centre, radius = anchor
            farthest = max(_shortest_paths(graph, body).values())
            balls.append((*centre, radius + (1.0 + max_strain) * farthest + thickness + pad))
        if not balls:
            return [(0.0, 0.0, 0.0, np.inf)]
        # the sheet lies in every one of these balls: the object is clear of it where it is outside
        # any one, so keep only the smallest (a clear test against the intersection is left out:
        # it costs more than it saves on the mechanisms here)
        return [min(balls, key=lambda ball: ball[3])]

    # --- the hand-over ------------------------------------------------------------------------
    def _inside_a_ball(self, x: np.ndarray) -> bool:
        """Whether centre ``x`` (3,) is inside a reach ball now (the path would start there); in plain
        floats, since a thrown sphere spends most of its flight inside one and this runs every check."""
        x0, x1, x2 = float(x[0]), float(x[1]), float(x[2])
        return any((x0 - a) ** 2 + (x1 - b) ** 2 + (x2 - c) ** 2 <= r * r for a, b, c, r in self._ball_rows)

    def touching_anything(self) -> bool:
        """Whether any contact MuJoCo made this step involves the object (at any distance)."""
        d = self.sim.data
        n = d.ncon
        if not n:
            return False
        return bool(np.any(d.contact.geom1[:n] == self.geom) or np.any(d.contact.geom2[:n] == self.geom))

    def try_hand_over(self, steps_left: int) -> Flight | None:
        """The flight from the present state if nothing can reach the object along it, else None.
        steps_left: physics steps the episode has left."""
        if not self.eligible or steps_left <= 0:
            return None
        m, d = self.sim.model, self.sim.data
        x0 = d.qpos[self._qpos:self._qpos + 3]
        if self._inside_a_ball(x0) or self.touching_anything():
            return None
        x0 = np.array(x0)
        v0 = np.array(d.qvel[self._dof:self._dof + 3])
        landing_step, path, clear = _path(x0, v0, np.array(m.opt.gravity), float(m.opt.timestep), int(steps_left),
                                          self._low, self._balls)
        if not clear:
            return None
        now, h = float(d.time), float(m.opt.timestep)
        peak = float(path[:, 2].max())
        if landing_step < 0:
            return Flight(now, None, int(steps_left), None, peak)
        # the run would stop after the landing step: landing_step steps from now
        return Flight(now, now + landing_step * h, landing_step, np.array(path[landing_step - 1]), peak)


def _shortest_paths(graph: dict[int, list[tuple[int, float]]], source: int) -> dict[int, float]:
    """Dijkstra over ``graph`` {node: [(neighbour, length m)]}: {node: path length from source, m}."""
    best = {source: 0.0}
    queue = [(0.0, source)]
    while queue:
        length, node = heapq.heappop(queue)
        if length > best[node]:
            continue
        for other, edge in graph.get(node, ()):
            candidate = length + edge
            if candidate < best.get(other, np.inf):
                best[other] = candidate
                heapq.heappush(queue, (candidate, other))
    return best
