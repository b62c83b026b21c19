"""Crease mechanics: a torsional spring and damper on every crease, applied as generalised forces.

MuJoCo's flex gives panels their in-plane and bending stiffness but leaves the hinge between two
flexes free (the paper's model). Each crease here is the edge (i, j) shared by triangle A = (i, j, k)
of one panel and triangle B = (j, i, l) of the other, both counter-clockwise in the flat layout.
Its fold angle rho (rad, valley positive, 0 flat) is the signed dihedral angle between their
normals, and the crease stores E = 1/2 k L (rho - rho_rest)^2; damping adds c L d(rho)/dt. The
gradient of rho is the standard one for dihedral angles (a wing vertex moves rho by the inverse
of its distance to the crease; the crease vertices take what keeps it translation and rotation
invariant), checked against finite differences in the tests.

Forces are written into ``qfrc_applied`` before each step: explicit in time, so a crease's
angular frequency sqrt(k L / I) must stay well below 1 / timestep (true for the presets).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import Mapping

import mujoco
import numpy as np

from ..pattern.fold_order import FoldStages
from ..pattern.geometry import isclose_default
from .kernels import crease_step
from ..model.mjcf import BuiltModel
from ..pattern.types import CreasePattern


@dataclass(frozen=True)
class CreaseTable:
    """Every hinged crease of a built model, as arrays (C creases).

    line: (C,) index into pattern.lines. vertices: (C, 4) mesh vertex indices (i, j, k, l).
    length: (C,) rest crease length, m. stiffness: (C,) N/rad per m. damping: (C,) N s/rad per m.
    rest: (C,) rest angle, rad (NaN: take the start pose). target: (C,) target angle, rad (NaN: none).
    elastic_limit: (C,) rad, the most elastic bend a fold keeps from its rest angle before it sets
    plastically (NaN: it never yields); see ``CreaseDefaults``.
    """

    line: np.ndarray
    vertices: np.ndarray
    length: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    rest: np.ndarray
    target: np.ndarray
    elastic_limit: np.ndarray

    @property
    def active(self) -> bool:
        return bool(len(self.line)) and bool(np.any(self.stiffness > 0) or np.any(self.damping > 0))


def _triangles_by_edge(mesh) -> Mapping[frozenset, tuple[tuple[int, tuple[int, int, int]], ...]]:
    """Mesh edge {u, v} -> ((panel index, (u, v, w) the triangle running that edge counter-clockwise), ...),
    read-only: shared by every mesh of the same triangles (``_edges_of``)."""
    return _edges_of(tuple((pm.triangles.dtype.str, pm.triangles.shape, pm.triangles.tobytes())
                           for pm in mesh.panels))


# Edge maps kept (least recently used dropped): one per mesh topology, a few kB each
EDGE_MAP_CACHE_SIZE = 64


@lru_cache(maxsize=EDGE_MAP_CACHE_SIZE)
def _edges_of(panel_triangles: tuple[tuple[str, tuple[int, ...], bytes], ...]
              ) -> Mapping[frozenset, tuple[tuple[int, tuple[int, int, int]], ...]]:
    """``_triangles_by_edge`` of the panels' triangles, each given as (dtype, shape, bytes): a pure
    function of them, cached (safe across threads)."""
    by_edge: dict[frozenset, list[tuple[int, tuple[int, int, int]]]] = {}
    for p, (dtype, shape, data) in enumerate(panel_triangles):
        for a, b, c in np.frombuffer(data, dtype=dtype).reshape(shape).tolist():
            for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
                by_edge.setdefault(frozenset((u, v)), []).append((p, (u, v, w)))
    return MappingProxyType({edge: tuple(hits) for edge, hits in by_edge.items()})


def panel_interior_hinges(built: BuiltModel) -> np.ndarray:
    """(H, 4) vertex indices (i, j, k, l) of every mesh edge inside a panel, laid out as a crease's
    (two triangles of the same panel): the lines along which a panel would bend."""
    rows = [(i, j, k, l) for hits in _triangles_by_edge(built.mesh).values()
            if len(hits) == 2 and hits[0][0] == hits[1][0]
            for (_, (i, j, k)), (_, (_, _, l)) in [hits]]
    return np.array(rows, dtype=int).reshape(-1, 4)


def crease_table(built: BuiltModel) -> CreaseTable:
    """Find, for every crease line, the two triangles (one per panel) that hinge about it."""
    pattern: CreasePattern = built.pattern
    mesh = built.mesh
    index = {n: i for i, n in enumerate(pattern.key_point_names)}
    by_edge = _triangles_by_edge(mesh)
    rows = []
    defaults = pattern.creases
    for li, line in enumerate(pattern.lines):
        if line.kind != "crease":
            continue
        hits = by_edge.get(frozenset((index[line.start], index[line.end])), ())
        panels = {p for p, _ in hits}
        if len(hits) != 2 or len(panels) != 2:
            continue  # a crease with a panel on one side only hinges nothing
        (_, (i, j, k)), (_, (u, v, l)) = hits
        # triangle A is (i, j, k) counter-clockwise; B must run the shared edge the other way
        if (u, v) != (j, i):
            raise AssertionError("adjacent panels disagree on orientation")  # mesh guarantees ccw
        length = float(np.linalg.norm(mesh.flat[j] - mesh.flat[i]))
        rest = line.rest_angle if line.rest_angle is not None else defaults.rest_angle
        rows.append((li, (i, j, k, l), length,
                     line.stiffness if line.stiffness is not None else defaults.stiffness,
                     line.damping if line.damping is not None else defaults.damping,
                     np.nan if rest is None else rest,
                     np.nan if line.target_angle is None else line.target_angle,
                     np.nan if defaults.elastic_limit is None else defaults.elastic_limit))
    if not rows:
        empty = np.zeros(0)
        return CreaseTable(np.zeros(0, int), np.zeros((0, 4), int), empty, empty, empty, empty, empty, empty)
    line, verts, length, k, c, rest, target, limit = zip(*rows)
    return CreaseTable(np.array(line), np.array(verts, dtype=int), np.array(length), np.array(k, dtype=float),
                       np.array(c, dtype=float), np.array(rest, dtype=float), np.array(target, dtype=float),
                       np.array(limit, dtype=float))


def set_rest_angles(start: np.ndarray, rest: np.ndarray, elastic_limit: np.ndarray) -> np.ndarray:
    """(C,) rest angles, rad, once the sheet is mounted in its start pose.

    start: (C,) start-pose fold angles. rest: (C,) as printed (NaN: the start pose). elastic_limit:
    (C,) (NaN: never yields). A fold bent from its printed rest by more than its elastic limit has
    yielded and rests that limit short of the start pose.
    """
    printed = np.where(np.isnan(rest), start, rest)
    bend = start - printed
    limited = np.clip(bend, -np.nan_to_num(elastic_limit, nan=np.inf), np.nan_to_num(elastic_limit, nan=np.inf))
    return start - limited


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (C, 3) arrays: np.cross's own arithmetic, without its axis
    handling, which cost more than the crease forces' whole remaining step (measured: 250 of
    620 us a step on the catapult)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def fold_angles_and_gradients(x: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fold angles (C,) rad and their gradients (C, 4, 3) 1/m w.r.t. vertices (i, j, k, l).

    x: (V, 3) vertex positions, m. vertices: (C, 4) indices.
    """
    xi, xj, xk, xl = (x[vertices[:, n]] for n in range(4))
    e = xj - xi
    n_a = _cross(e, xk - xi)
    n_b = _cross(xi - xj, xl - xj)
    e_len = np.linalg.norm(e, axis=1)
    e_hat = e / e_len[:, None]
    sin = -np.einsum("ij,ij->i", _cross(n_a, n_b), e_hat)
    cos = np.einsum("ij,ij->i", n_a, n_b)
    rho = np.arctan2(sin, cos)
    a2 = np.einsum("ij,ij->i", n_a, n_a)
    b2 = np.einsum("ij,ij->i", n_b, n_b)
    g_k = (e_len / a2)[:, None] * n_a
    g_l = (e_len / b2)[:, None] * n_b
    t_k = np.einsum("ij,ij->i", xk - xi, e) / e_len ** 2
    t_l = np.einsum("ij,ij->i", xl - xi, e) / e_len ** 2
    g_i = -(1.0 - t_k)[:, None] * g_k - (1.0 - t_l)[:, None] * g_l
    g_j = -t_k[:, None] * g_k - t_l[:, None] * g_l
    return rho, np.stack([g_i, g_j, g_k, g_l], axis=1)


def _world_axes_of(joint_axes: np.ndarray) -> list[list[int]]:
    """Per joint, the world axes (0 x, 1 y, 2 z) its axis (J, 3) equals by ``np.allclose``'s test.

    np.allclose's own test for all joints and axes in one go: called per joint and axis it cost most
    of the crease set-up (about 1.5 ms a catapult design)."""
    close = isclose_default(np.asarray(joint_axes, dtype=float)[:, None, :], np.eye(3)[None]).all(axis=2)
    return [[a for a in range(3) if row[a]] for row in close.tolist()]


# What ``vertex_index`` reads of a compiled model, besides the vertex bodies' ids
_TREE_ARRAYS = ("body_parentid", "body_jntadr", "body_jntnum", "body_weldid", "body_rootid", "body_dofnum",
                "body_dofadr", "jnt_type", "jnt_axis", "jnt_dofadr", "jnt_limited", "dof_jntid", "dof_parentid",
                "actuator_trnid", "actuator_trntype")
# Vertex indexes kept (least recently used dropped): one per model tree, a few kB each
VERTEX_INDEX_CACHE_SIZE = 64


@dataclass(frozen=True)
class ModelTree:
    """Exactly what ``vertex_index`` reads of a compiled model: the vertex bodies' ids and the model's
    tree, joint and actuator-transmission arrays, each as (dtype, shape, bytes). Two trees compare
    equal only when every one of those bits does, so a cache keyed on it is never stale."""

    body_ids: bytes
    arrays: tuple[tuple[str, tuple[int, ...], bytes], ...]

    @classmethod
    def of(cls, model: mujoco.MjModel, vertex_bodies: tuple[str, ...]) -> "ModelTree":
        ids = np.array([model.body(b).id for b in vertex_bodies], dtype=int)
        arrays = tuple((a.dtype.str, a.shape, a.tobytes()) for a in (getattr(model, n) for n in _TREE_ARRAYS))
        return cls(ids.tobytes(), arrays)

    def array(self, name: str) -> np.ndarray:
        """The model's array ``name`` (one of _TREE_ARRAYS), read-only."""
        dtype, shape, data = self.arrays[_TREE_ARRAYS.index(name)]
        return np.frombuffer(data, dtype=dtype).reshape(shape)


@dataclass(frozen=True)
class VertexIndex:
    """How each sheet vertex (V of them) takes a force, from the model's tree (read-only arrays).

    body_ids: (V,) body of each vertex. slide_dofs: (V, 3) the dof of its slide along world x, y, z
    (-1 where it has none, or where its body is not a world child on world-axis slides only).
    seedable: (V,) whether its z slide is neither actuated nor limited (``branch_seed`` may move it).
    general: (G,) the vertices off world-axis slides whose body moves (their forces go through
    ``mj_applyFT``); general_root: (G,) each one's tree root body; general_chain: (G,) the last dof
    of each one's first ancestor with dofs (itself included), -1 if fixed. dof_parent: (nv,).
    """

    body_ids: np.ndarray
    slide_dofs: np.ndarray
    seedable: np.ndarray
    general: np.ndarray
    general_root: np.ndarray
    general_chain: np.ndarray
    dof_parent: np.ndarray


@lru_cache(maxsize=VERTEX_INDEX_CACHE_SIZE)
def vertex_index(tree: ModelTree) -> VertexIndex:
    """The vertices' ``VertexIndex`` in ``tree``: a pure function of it, cached (lru_cache is safe
    across threads; each caller copies what it keeps)."""
    body_ids = np.frombuffer(tree.body_ids, dtype=int)
    parent, jntadr, jntnum, weldid = (tree.array(n).tolist() for n in ("body_parentid", "body_jntadr",
                                                                       "body_jntnum", "body_weldid"))
    jnt_type, jnt_dofadr, jnt_limited = (tree.array(n).tolist() for n in ("jnt_type", "jnt_dofadr", "jnt_limited"))
    dof_jntid = tree.array("dof_jntid").tolist()
    slide_dofs = np.full((len(body_ids), 3), -1, dtype=int)
    general: list[int] = []
    along = _world_axes_of(tree.array("jnt_axis"))
    for v, body in enumerate(body_ids.tolist()):
        direct = parent[body] == 0
        for jnt in range(jntadr[body], jntadr[body] + jntnum[body]):
            hit = along[jnt]
            if jnt_type[jnt] != mujoco.mjtJoint.mjJNT_SLIDE or not hit:
                direct = False
                break
            slide_dofs[v, hit[0]] = jnt_dofadr[jnt]
        if not direct:
            slide_dofs[v] = -1
            if weldid[body] != 0:  # fixed to the world: nothing to push
                general.append(v)
    # z slides a seed may move: not actuated (an actuator would pull it back at once) nor limited
    trnid, trntype = tree.array("actuator_trnid"), tree.array("actuator_trntype").tolist()
    actuated = {int(trnid[a, 0]) for a in range(len(trntype)) if trntype[a] == mujoco.mjtTrn.mjTRN_JOINT}
    seedable = np.array([dof >= 0 and dof_jntid[dof] not in actuated and not jnt_limited[dof_jntid[dof]]
                         for dof in slide_dofs[:, 2].tolist()], dtype=bool)
    dofnum, dofadr = tree.array("body_dofnum").tolist(), tree.array("body_dofadr").tolist()

    def chain_dof(body: int) -> int:
        while body and not dofnum[body]:
            body = parent[body]
        return dofadr[body] + dofnum[body] - 1 if body else -1

    rootid = tree.array("body_rootid")
    out = VertexIndex(body_ids.copy(), slide_dofs, seedable, np.array(general, dtype=np.int64),
                      np.array(rootid[body_ids[general]], dtype=np.int64),
                      np.array([chain_dof(int(body_ids[v])) for v in general], dtype=np.int64),
                      np.array(tree.array("dof_parentid"), dtype=np.int64))
    for array in vars(out).values():
        array.flags.writeable = False
    return out


class CreaseForces:
    """Computes and applies the crease forces of one Simulation each step."""

    def __init__(self, built: BuiltModel, model: mujoco.MjModel, data: mujoco.MjData,
                 table: CreaseTable | None = None):
        self.table = table or crease_table(built)
        self.model, self.data = model, data
        # how the vertices reach their dofs depends on the model's tree alone: indexed once per tree
        index = vertex_index(ModelTree.of(model, built.vertex_bodies))
        # copies: each Simulation owns its arrays, whatever it or the chunks do with them
        self.body_ids = index.body_ids.copy()
        # bodies that slide along world axes map forces to dofs directly; others go through mj_applyFT
        self._slide_dofs = index.slide_dofs.copy()
        self._interior = panel_interior_hinges(built)
        self._seedable = index.seedable.copy()
        self._last = None
        self.start_angles = self.angles()
        self.rest = set_rest_angles(self.start_angles, self.table.rest, self.table.elastic_limit)
        self.weights = self.table.stiffness * self.table.length
        self.dampers = self.table.damping * self.table.length
        # a staged fold (fold_order) runs the fold control through its lines one stage after another
        self.stages: FoldStages | None = None
        # the vertices on other joints: each one's tree (its subtree_com) and the last dof of its first
        # movable ancestor, where MuJoCo's Jacobian walk starts
        self._general = index.general.copy()
        self._general_root = index.general_root.copy()
        self._dof_parent = index.dof_parent.copy()
        self._general_chain = index.general_chain.copy()
        self._forces = np.zeros((len(self.body_ids), 3))
        # no crease has a fold target: the rest angles are ``rest`` whatever the fold fraction
        self._untargeted = bool(np.isnan(self.table.target).all())
        # W the dampers took out at the last ``apply`` (the energy budget integrates it)
        self.last_damping_power: float | None = None

    def positions(self) -> np.ndarray:
        """(V, 3) vertex positions, m."""
        return self.data.xpos[self.body_ids]

    def _unwrap(self, rho: np.ndarray) -> np.ndarray:
        """Follow each angle continuously through +-180 deg (a flat fold) instead of jumping by 2 pi."""
        if self._last is not None:
            rho = self._last + (rho - self._last + np.pi) % (2 * np.pi) - np.pi
        self._last = rho
        return rho

    def angles(self) -> np.ndarray:
        """(C,) fold angles now, rad (valley positive), continuous through flat folds."""
        if not len(self.table.line):
            return np.zeros(0)
        rho, _ = fold_angles_and_gradients(self.positions(), self.table.vertices)
        return self._unwrap(rho)

    def reset_tracking(self) -> None:
        """Forget the angle history (after a reset to the start pose)."""
        self._last = self.start_angles.copy() if hasattr(self, "start_angles") else None

    def wing_inertia(self) -> np.ndarray:
        """(C,) kg m^2: each crease's two wing vertices' moment of inertia about it (the drive's
        estimate of a crease's inertia; too large where a facet is thin and obtuse)."""
        verts = self.table.vertices
        x = self.positions()
        inertia = np.zeros(len(verts))
        a, b = x[verts[:, 0]], x[verts[:, 1]]
        e = (b - a) / np.linalg.norm(b - a, axis=1)[:, None]
        for w in (2, 3):
            wing = x[verts[:, w]]
            r = wing - a - np.einsum("ij,ij->i", wing - a, e)[:, None] * e
            inertia += self.model.body_mass[self.body_ids[verts[:, w]]] * np.einsum("ij,ij->i", r, r)
        return inertia

    def stability_limited_drive(self, omega_dt: float, damping_ratio: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-crease (k L, c L) that make every crease a spring of angular frequency omega_dt / timestep
        with the given damping ratio, from the inertia of its two wing vertices about it."""
        m = self.model
        inertia = self.wing_inertia()
        omega = omega_dt / m.opt.timestep
        weights = inertia * omega ** 2
        # many springs meeting at one key point stiffen it beyond each spring's own estimate: scale
        # all of them so the stiffest mode of M^-1 K stays at omega
        top = self.largest_eigenvalue(weights)
        if top > omega ** 2:
            weights = weights * (omega ** 2 / top)
        dampers = 2.0 * damping_ratio * np.sqrt(weights * inertia)
        # the same holds for the dampers, explicit too: a thin facet whose crease end points move
        # more than its wing (an obtuse triangle) has far less inertia than the wing estimate, and
        # its damping rate would pass 2 / timestep (hypar: 33 / timestep) and blow up within steps
        damping_rate = self.largest_eigenvalue(dampers)
        if damping_rate > 2.0 * damping_ratio * omega:
            dampers = dampers * (2.0 * damping_ratio * omega / damping_rate)
        return weights, dampers

    def largest_eigenvalue(self, weights: np.ndarray, iterations: int = 200) -> float:
        """Largest eigenvalue of M^-1 (sum over creases of w g g^T), by power iteration on its
        mass-scaled form: for spring weights w = k L the stiffest crease mode's angular frequency
        squared, rad^2/s^2; for dampers w = c L the fastest damping rate, 1/s. Power iteration
        approaches the largest eigenvalue from below; 200 iterations come within 0.2 % of a dense
        solve on the corpus patterns (60 fell 1.5 % short on hypar)."""
        verts = self.table.vertices
        if not len(verts):
            return 0.0
        _, grad = fold_angles_and_gradients(self.positions(), verts)
        mass = np.maximum(self.model.body_mass[self.body_ids], 1e-12)
        movable = (self._slide_dofs >= 0).any(axis=1) | np.isin(np.arange(len(mass)), self._general)
        inv_sqrt_m = np.where(movable, 1.0 / np.sqrt(mass), 0.0)
        scaled = grad * inv_sqrt_m[verts][:, :, None]
        vector = np.random.default_rng(0).normal(size=(len(mass), 3)) * movable[:, None]
        value = 0.0
        for _ in range(iterations):
            norm = np.linalg.norm(vector)
            if norm == 0:
                return 0.0
            vector /= norm
            proj = np.einsum("cvk,cvk->c", scaled, vector[verts])
            out = np.zeros_like(vector)
            np.add.at(out, verts, (weights * proj)[:, None, None] * scaled)
            value = float(np.sum(out * vector))
            vector = out
        return value

    def branch_seed(self, angle_changes: np.ndarray, regularization: float = 1e-9) -> np.ndarray:
        """Out-of-plane vertex offsets (V,) m that change the fold angles by ``angle_changes`` (C,) rad
        (NaN for creases left free) while keeping every panel flat, in the least-squares sense and to
        first order about the current pose (call it on the flat sheet).

        A flat sheet is a bifurcation point: every crease can leave it either way, and with all of
        them starting at once the sheet may take a branch that folds some creases the wrong way.
        To first order any out-of-plane motion keeps triangles rigid and the angles are linear in
        it, so a small seed picks the commanded branch; rows for the mesh edges inside panels, asked
        to stay at 0, keep panels of several triangles from bending. Only vertices on unactuated,
        unlimited z slides move; key points merged into one body move as one.
        """
        x = self.positions()
        rows = np.isfinite(angle_changes)
        quads = np.concatenate([self.table.vertices[rows], self._interior])
        wanted = np.concatenate([angle_changes[rows], np.zeros(len(self._interior))])
        _, grad = fold_angles_and_gradients(x, quads)
        bodies, column = np.unique(self.body_ids, return_inverse=True)
        seedable = np.zeros(len(bodies), dtype=bool)
        seedable[column[self._seedable]] = True
        g = np.zeros((len(quads), len(bodies)))
        np.add.at(g, (np.repeat(np.arange(len(quads)), 4), column[quads].ravel()), grad[:, :, 2].ravel())
        g = g[:, seedable]
        normal = g.T @ g
        scale = max(float(np.trace(normal)) / max(len(normal), 1), 1e-30)
        z = np.linalg.solve(normal + regularization * scale * np.eye(len(normal)), g.T @ wanted)
        per_body = np.zeros(len(bodies))
        per_body[seedable] = z
        return per_body[column]

    def z_qpos_addresses(self) -> np.ndarray:
        """(V,) qpos address of each vertex's z slide joint where a seed may move it, else -1."""
        adr = np.full(len(self.body_ids), -1, dtype=int)
        for v, dof in enumerate(self._slide_dofs[:, 2]):
            if self._seedable[v]:
                adr[v] = self.model.jnt_qposadr[self.model.dof_jntid[dof]]
        return adr

    def shares(self, fold_fraction: float) -> float | np.ndarray:
        """The fraction of its target each crease is commanded to at the fold control
        ``fold_fraction``: the control itself, or with ``stages`` set (C,) each crease's own."""
        return fold_fraction if self.stages is None else self.stages.fractions(fold_fraction)[self.table.line]

    def rest_angles(self, fold_fraction: float) -> np.ndarray:
        """(C,) rest angles with the fold schedule applied: rest + f (target - rest) where targeted,
        f = shares(fold_fraction)."""
        target = self.table.target
        return np.where(np.isnan(target), self.rest, self.rest + self.shares(fold_fraction) * (target - self.rest))

    def apply(self, fold_fraction: float = 0.0) -> None:
        """Write the crease forces into qfrc_applied (replacing what was there)."""
        if not len(self.table.line):
            self.data.qfrc_applied[:] = 0.0
            return
        # xpos still holds the previous step's pose; a spring acting on it lags one step behind,
        # which pumps energy in (an effective damping ratio of about -omega h / 2)
        mujoco.mj_kinematics(self.model, self.data)
        rest = self.rest if self._untargeted and self.stages is None else self.rest_angles(fold_fraction)
        if self._last is None:
            self.angles()
        d = self.data
        self.last_damping_power = crease_step(
            d.xpos, self.body_ids, d.qvel, self.table.vertices, self.weights, self.dampers, rest, self._last,
            self._slide_dofs, self._general, self._general_chain, self._general_root, d.subtree_com, d.xipos,
            d.cvel, d.cdof, self._dof_parent, d.qfrc_applied, self._forces)
