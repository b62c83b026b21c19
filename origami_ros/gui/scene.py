"""What the editor's 3D view draws, read off a Simulation as plain JSON (no HTTP, no threads).

``scene_topology`` is sent once per run: the sheet's triangles (flex vertex indices, panel by
panel), the objects' shapes and the motors' pivots and axes. ``scene_frame`` is sent per frame:
every flex vertex's position, each triangle's strain, each object's and each motor horn's pose.
The page moves the same meshes with each frame, so what streams is numbers, never images.

Strain follows Origami Simulator's heat map: each triangle shows the largest |l / l0 - 1| of its
three edges, l0 being MuJoCo's rest length of the edge (``flexedge_length0``, the built start pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..model import names
from ..sim.simulation import Simulation

# Positions go to the page in whole micrometres and strain to 1e-6: finer digits would only lengthen
# the stream (the view is a few hundred pixels across a sheet of centimetres).
POSITION_DECIMALS = 6
STRAIN_DECIMALS = 6


@dataclass(frozen=True)
class SheetMesh:
    """The sheet's triangles and, per triangle, its three edges.

    triangles: (T, 3) int, global flex vertex indices. triangle_edges: (T, 3) int, global flex
    edge indices. panels: (T,) panel name of each triangle.
    """

    triangles: np.ndarray
    triangle_edges: np.ndarray
    panels: tuple[str, ...]


def sheet_mesh(model: mujoco.MjModel) -> SheetMesh:
    """Every flex element as a triangle of global vertex indices, with its edges looked up."""
    triangles, edges, panels = [], [], []
    for f in range(model.nflex):
        vadr, eadr = model.flex_vertadr[f], model.flex_edgeadr[f]
        local_edges = model.flex_edge[eadr:eadr + model.flex_edgenum[f]]
        by_pair = {frozenset((int(a), int(b))): eadr + k for k, (a, b) in enumerate(local_edges)}
        start = model.flex_elemdataadr[f]
        elements = model.flex_elem[start:start + 3 * model.flex_elemnum[f]].reshape(-1, 3)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_FLEX, f) or f"flex{f}"
        for a, b, c in elements:
            triangles.append((a + vadr, b + vadr, c + vadr))
            edges.append([by_pair.get(frozenset((int(p), int(q))), -1) for p, q in ((a, b), (b, c), (c, a))])
            panels.append(name.removeprefix("panel_"))
    return SheetMesh(np.array(triangles, dtype=int).reshape(-1, 3), np.array(edges, dtype=int).reshape(-1, 3),
                     tuple(panels))


def triangle_strain(model: mujoco.MjModel, data: mujoco.MjData, mesh: SheetMesh) -> np.ndarray:
    """(T,) largest |l / l0 - 1| over each triangle's edges (dimensionless; 0 for an edge MuJoCo lacks)."""
    if not len(mesh.triangles):
        return np.zeros(0)
    rest = np.maximum(np.asarray(model.flexedge_length0), 1e-12)
    edge = np.abs(np.asarray(data.flexedge_length) / rest - 1.0)
    edge = np.append(edge, 0.0)  # index -1: an element edge without a flex edge
    return edge[mesh.triangle_edges].max(axis=1)


def _rounded(values: np.ndarray, decimals: int) -> list:
    return np.round(np.asarray(values, dtype=float), decimals).ravel().tolist()


def scene_topology(sim: Simulation, mesh: SheetMesh) -> dict:
    """What does not change during a run: triangles, panels, object shapes, motor pivots and axes (m)."""
    pattern = sim.pattern
    return {
        "pattern": pattern.name,
        "vertex_count": int(sim.model.nflexvert),
        "triangles": mesh.triangles.ravel().tolist(),
        "panels": list(mesh.panels),
        "objects": [{"name": o.name, "shape": o.shape, "size": list(o.size)} for o in pattern.objects],
        "motors": [{"name": m.name, "pivot": list(m.pivot), "axis": list(m.axis)} for m in pattern.motors],
        "ground": "sheet-ground" in pattern.effects.contact_pairs(len(pattern.objects)),
        "timestep": float(sim.model.opt.timestep),
    }


def scene_frame(sim: Simulation, mesh: SheetMesh) -> dict:
    """One frame: t (s), vertices (V*3, m), strain (T,), objects and motor horns as [x, y, z, qw, qx, qy, qz]."""
    model, data = sim.model, sim.data
    objects = [_rounded(np.concatenate([sim.object_position(o.name), sim.object_quaternion(o.name)]),
                        POSITION_DECIMALS) for o in sim.pattern.objects]
    horns = []
    for motor in sim.pattern.motors:
        body = model.body(names.motor(motor.name)).id
        horns.append(_rounded(np.concatenate([data.xpos[body], data.xquat[body]]), POSITION_DECIMALS))
    return {"t": round(sim.time, 6), "vertices": _rounded(sim.flex_vertices(), POSITION_DECIMALS),
            "strain": _rounded(triangle_strain(model, data, mesh), STRAIN_DECIMALS),
            "objects": objects, "horns": horns}
