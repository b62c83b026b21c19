"""What runs every physics step besides MuJoCo's own step, compiled (numba).

``crease_step``: the crease forces, the per-step half of ``sim.creases``. ``guard_scan``: the
stability guard's tests (``sim.guard``) in one pass. ``pwm_into``: the Dynamixel firmware's P law.
``deepest_contact``: the penetration read-out.

The fold springs and dampers act between MuJoCo steps, from Python, so each step pays for them in
the interpreter. Written with numpy they cost 10 to 20 times MuJoCo's own step on the catapult
(six creases: the time went into numpy's per-call overhead on arrays of six rows, not into
arithmetic); compiled, they cost a few microseconds. The arithmetic is the numpy formulation's
(``creases.fold_angles_and_gradients``), term for term and in the same order, so the two agree to
rounding (``test_creases`` checks it).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
# MuJoCo's constraint row types of contacts: frictionless, pyramidal, elliptic (mjtConstraint)
CONTACT_ROW_FIRST = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
CONTACT_ROW_LAST = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC)


@njit(cache=True)
def _angle_and_gradient(x: np.ndarray, i: int, j: int, k: int, l: int, grad: np.ndarray) -> float:
    """Fold angle (rad) of the hinge (i, j) between triangles (i, j, k) and (j, i, l); writes its
    gradient w.r.t. the four vertices into ``grad`` (4, 3), 1/m. x: (V, 3) positions, m."""
    e0, e1, e2 = x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], x[j, 2] - x[i, 2]
    a0, a1, a2 = x[k, 0] - x[i, 0], x[k, 1] - x[i, 1], x[k, 2] - x[i, 2]
    b0, b1, b2 = x[i, 0] - x[j, 0], x[i, 1] - x[j, 1], x[i, 2] - x[j, 2]
    c0, c1, c2 = x[l, 0] - x[j, 0], x[l, 1] - x[j, 1], x[l, 2] - x[j, 2]
    # n_a = e x (x_k - x_i), n_b = (x_i - x_j) x (x_l - x_j)
    na0, na1, na2 = e1 * a2 - e2 * a1, e2 * a0 - e0 * a2, e0 * a1 - e1 * a0
    nb0, nb1, nb2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    e_len = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    h0, h1, h2 = e0 / e_len, e1 / e_len, e2 / e_len
    m0, m1, m2 = na1 * nb2 - na2 * nb1, na2 * nb0 - na0 * nb2, na0 * nb1 - na1 * nb0
    sin = -(m0 * h0 + m1 * h1 + m2 * h2)
    cos = na0 * nb0 + na1 * nb1 + na2 * nb2
    rho = math.atan2(sin, cos)
    sa = e_len / (na0 * na0 + na1 * na1 + na2 * na2)
    sb = e_len / (nb0 * nb0 + nb1 * nb1 + nb2 * nb2)
    e2_len = e_len * e_len
    t_k = ((x[k, 0] - x[i, 0]) * e0 + (x[k, 1] - x[i, 1]) * e1 + (x[k, 2] - x[i, 2]) * e2) / e2_len
    t_l = ((x[l, 0] - x[i, 0]) * e0 + (x[l, 1] - x[i, 1]) * e1 + (x[l, 2] - x[i, 2]) * e2) / e2_len
    g_k = (sa * na0, sa * na1, sa * na2)
    g_l = (sb * nb0, sb * nb1, sb * nb2)
    for axis in range(3):
        grad[2, axis] = g_k[axis]
        grad[3, axis] = g_l[axis]
        grad[0, axis] = -(1.0 - t_k) * g_k[axis] - (1.0 - t_l) * g_l[axis]
        grad[1, axis] = -t_k * g_k[axis] - t_l * g_l[axis]
    return rho


@njit(cache=True)
def _cross_into(out: np.ndarray, a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> None:
    out[0], out[1], out[2] = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def crease_step(xpos: np.ndarray, body_ids: np.ndarray, qvel: np.ndarray, vertices: np.ndarray,
                weights: np.ndarray, dampers: np.ndarray, rest: np.ndarray, last: np.ndarray,
                slide_dofs: np.ndarray, general: np.ndarray, chain_dof: np.ndarray, roots: np.ndarray,
                subtree_com: np.ndarray, xipos: np.ndarray, cvel: np.ndarray, cdof: np.ndarray, dof_parent: np.ndarray, qfrc: np.ndarray,
                forces: np.ndarray) -> float:
    """One step's crease forces into ``qfrc``; returns the power the dampers take out, W.

    xpos: (nbody, 3) MuJoCo body positions, m (kinematics of the present state). body_ids: (V,) the
    flex vertices' bodies. qvel: (nv,) m/s. vertices: (C, 4) the hinge (i, j) and wing (k, l)
    vertex of each crease. weights: (C,) k L, N m/rad. dampers: (C,) c L, N m s/rad. rest: (C,)
    rad. last: (C,) the previous angles, rad, updated in place so each angle follows continuously
    through +-180 deg. slide_dofs: (V, 3) the dof of each vertex's world-axis slide, -1 where it
    has none. qfrc: (nv,) overwritten with the generalized forces, N or N m. forces: (V, 3)
    scratch, N.

    The vertices on other joints (a motor's horn: ``general``, (G,) vertex indices) move and are
    pushed as MuJoCo's mj_objectVelocity and mj_applyFT would move and push them, from the same
    arrays: the spatial velocity ``cvel`` (nbody, 6) and the dof motions ``cdof`` (nv, 6) of
    MuJoCo's last forward pass, about each tree's ``subtree_com``. chain_dof: (G,) the last dof of
    each such vertex's movable ancestor (-1: none), walked up by ``dof_parent`` (nv,). roots: (G,)
    its tree's root body, whose ``subtree_com`` (nbody, 3), m, the velocities and Jacobians are
    taken about. xipos: (nbody, 3) the bodies' centres of mass, m, where mj_objectVelocity reads.
    """
    n_vertices = body_ids.shape[0]
    x = np.empty((n_vertices, 3))
    for v in range(n_vertices):
        for axis in range(3):
            x[v, axis] = xpos[body_ids[v], axis]
    qfrc[:] = 0.0
    forces[:] = 0.0
    general_velocity = np.zeros((n_vertices, 3))
    arm = np.empty(3)
    turn = np.empty(3)
    for g in range(general.shape[0]):
        v = general[g]
        b = body_ids[v]
        # mj_objectVelocity (world frame): the linear part of cvel moved from the tree's centre of
        # mass to the body: v - (p - c) x w
        r = roots[g]
        _cross_into(turn, xipos[b, 0] - subtree_com[r, 0], xipos[b, 1] - subtree_com[r, 1],
                    xipos[b, 2] - subtree_com[r, 2], cvel[b, 0], cvel[b, 1], cvel[b, 2])
        for axis in range(3):
            general_velocity[v, axis] = cvel[b, 3 + axis] - turn[axis]
    grad = np.empty((4, 3))
    power = 0.0
    for c in range(vertices.shape[0]):
        rho = _angle_and_gradient(x, vertices[c, 0], vertices[c, 1], vertices[c, 2], vertices[c, 3], grad)
        # continuous through +-180 deg: the turn nearest the previous angle (Python's floored modulo)
        rho = last[c] + (rho - last[c] + math.pi) % TWO_PI - math.pi
        last[c] = rho
        rate = 0.0
        for n in range(4):
            v = vertices[c, n]
            for axis in range(3):
                dof = slide_dofs[v, axis]
                velocity = qvel[dof] if dof >= 0 else general_velocity[v, axis]
                rate += grad[n, axis] * velocity
        torque = -(weights[c] * (rho - rest[c]) + dampers[c] * rate)
        power += dampers[c] * rate * rate
        for n in range(4):
            v = vertices[c, n]
            for axis in range(3):
                forces[v, axis] += torque * grad[n, axis]
    for v in range(n_vertices):
        for axis in range(3):
            dof = slide_dofs[v, axis]
            if dof >= 0:
                qfrc[dof] += forces[v, axis]
    for g in range(general.shape[0]):
        v = general[g]
        # mj_applyFT: J^T f, J's columns cdof_lin + cdof_ang x (p - c) along the chain of dofs
        dof = chain_dof[g]
        r = roots[g]
        while dof >= 0:
            _cross_into(arm, cdof[dof, 0], cdof[dof, 1], cdof[dof, 2],
                        x[v, 0] - subtree_com[r, 0], x[v, 1] - subtree_com[r, 1], x[v, 2] - subtree_com[r, 2])
            qfrc[dof] += ((cdof[dof, 3] + arm[0]) * forces[v, 0] + (cdof[dof, 4] + arm[1]) * forces[v, 1]
                          + (cdof[dof, 5] + arm[2]) * forces[v, 2])
            dof = dof_parent[dof]
    return power


# guard_scan's verdicts, in the order the guard tests them (the first that holds is reported)
GUARD_OK, GUARD_NON_FINITE, GUARD_WARNING, GUARD_SPEED, GUARD_ENERGY, GUARD_STRAIN = range(6)


@njit(cache=True)
def guard_scan(qpos: np.ndarray, qvel: np.ndarray, energy: np.ndarray, edge_length: np.ndarray,
               inverse_rest: np.ndarray, warnings: np.ndarray, warned: np.ndarray, max_speed: float,
               max_kinetic_energy: float, max_strain: float, efc_type: np.ndarray,
               efc_pos: np.ndarray) -> tuple[int, float, float]:
    """The guard's tests on the present state: (verdict, largest edge strain, deepest contact).

    qpos (nq,), qvel (nv,): the state. energy: (2,) MuJoCo's potential and kinetic energy, J.
    edge_length, inverse_rest: (E,) flex edge lengths, m, and 1 / their rest lengths, 1/m.
    warnings, warned: (mjNWARNING,) MuJoCo's warning counts now and when the guard started.
    efc_type, efc_pos: (nefc,) the constraint rows (``deepest_contact``). The strain (|l / l0 - 1|,
    largest) is computed only when every earlier test passed (else NaN), as the guard does; the
    deepest contact (m) only when all passed (else NaN).
    """
    kinetic_energy = energy[1]
    for value in qpos:
        if not np.isfinite(value):
            return GUARD_NON_FINITE, np.nan, np.nan
    fastest = 0.0
    for value in qvel:
        if not np.isfinite(value):
            return GUARD_NON_FINITE, np.nan, np.nan
        fastest = max(fastest, abs(value))
    for w in range(warnings.shape[0]):
        if warnings[w] > warned[w]:
            return GUARD_WARNING, np.nan, np.nan
    if fastest > max_speed:
        return GUARD_SPEED, np.nan, np.nan
    if kinetic_energy > max_kinetic_energy:
        return GUARD_ENERGY, np.nan, np.nan
    strain = 0.0
    for e in range(edge_length.shape[0]):
        strain = max(strain, abs(edge_length[e] * inverse_rest[e] - 1.0))
    if strain > max_strain:
        return GUARD_STRAIN, strain, np.nan
    return GUARD_OK, strain, deepest_contact(efc_type, efc_pos)


@njit(cache=True)
def deepest_contact(efc_type: np.ndarray, efc_pos: np.ndarray) -> float:
    """Deepest penetration of any contact constraint row now, m (0 when none overlaps).

    efc_type, efc_pos: (nefc,) MuJoCo's constraint rows; a contact row's position is its contact's
    distance (negative: overlapping). The rows of a contact's friction directions carry its
    distance or 0, neither of which changes the answer.
    """
    deepest = 0.0
    for r in range(efc_type.shape[0]):
        kind = efc_type[r]
        if kind >= CONTACT_ROW_FIRST and kind <= CONTACT_ROW_LAST and -efc_pos[r] > deepest:
            deepest = -efc_pos[r]
    return deepest


@njit(cache=True)
def pwm_into(ctrl: np.ndarray, actuators: np.ndarray, duty_per_rad: np.ndarray, desired: np.ndarray,
             qpos: np.ndarray, qpos_adr: np.ndarray) -> None:
    """The Dynamixel firmware's P law into ``ctrl``: ctrl[actuators[j]] = clip(duty_per_rad[j] x
    (desired[j] - qpos[qpos_adr[j]]), -1, 1), the PWM duty (``motors.dynamixel.pwm_duty``).
    (M,) arrays; angles rad, duty_per_rad 1/rad."""
    for j in range(actuators.shape[0]):
        ctrl[actuators[j]] = max(min(duty_per_rad[j] * (desired[j] - qpos[qpos_adr[j]]), 1.0), -1.0)


@njit(cache=True)
def interp_into(out: np.ndarray, time: float, times: np.ndarray, values: np.ndarray, counts: np.ndarray) -> None:
    """np.interp(time, times[n, :counts[n]], values[n, :counts[n]]) into out[n] for every row n, with
    numpy's own arithmetic and edge rules (held before the first and after the last time; a row of
    no keyframes gives 0). out: (N,); times, values: (N, K) padded rows, s and m or rad."""
    for n in range(out.shape[0]):
        k = counts[n]
        if k == 0:
            out[n] = 0.0
            continue
        xp, fp = times[n], values[n]
        if k == 1 or math.isnan(time):
            out[n] = fp[0] if k == 1 and not math.isnan(time) else time
            continue
        if time < xp[0]:
            out[n] = fp[0]
            continue
        if time > xp[k - 1]:
            out[n] = fp[k - 1]
            continue
        lo, hi = 0, k - 1  # the last j with xp[j] <= time
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if xp[mid] <= time:
                lo = mid
            else:
                hi = mid
        j = hi if xp[hi] <= time else lo
        if j == k - 1 or xp[j] == time:
            out[n] = fp[j]
            continue
        slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
        value = slope * (time - xp[j]) + fp[j]
        if math.isnan(value):
            value = slope * (time - xp[j + 1]) + fp[j + 1]
            if math.isnan(value) and fp[j] == fp[j + 1]:
                value = fp[j]
        out[n] = value


@njit(cache=True)
def vertical_extent(points: np.ndarray) -> float:
    """max z - min z of (P, 3) points, m (np.ptp of the z column)."""
    low, high = np.inf, -np.inf
    for p in range(points.shape[0]):
        z = points[p, 2]
        low, high = min(low, z), max(high, z)
    return high - low
