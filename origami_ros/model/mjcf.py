"""Pattern + settings -> plain MJCF that stock MuJoCo loads.

One body per key point (or merged group) with a slide joint per allowed axis, one 2D flex per
panel over those bodies, so panels sharing key points hinge about their common crease. Each flex
resists stretching and bending through MuJoCo's flex elasticity with the material's E, nu and t
(``elastic2d="both"``; ``"stretch"`` where the scene wants no bending or the panel is one
triangle), so its in-plane stiffness is the material's, whatever the masses and the timestep (see
``model/settings.py`` for why this and not edge equalities). Creases lie between flexes; their
springs are ``sim/creases.py``'s. Motors are hinge bodies whose horns carry key points as welded
children.

The text is written once per structure (``MjcfStructure``: all of it but what moves with the key
points) and kept as a template whose slots each design fills in, so a study's designs of one mesh
topology do not build and serialize the element tree again.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import nnls

from ..mesh.triangulate import Refinement, SheetMesh, mesh_pattern
from ..motors.dynamixel import IDEAL_MODEL, model_named
from ..pattern.errors import PatternError, Problem
from ..pattern.materials import plate_rigidity
from ..pattern.panels import Panel
from ..pattern.types import ALL_EFFECTS, AXES, CreasePattern, Effects, Material
from ..pattern.validate import name_problems
from . import names
from .presets import resolve
from .settings import SimSettings

_AXIS_VECTORS = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
# One contact bit per class; each class's conaffinity holds the bits of the classes it may touch,
# so MuJoCo's (contype & conaffinity) test checks exactly the declared pairs and no others.
_GROUND_BIT, _SHEET_BIT, _OBJECT_BIT = 1, 2, 4


def contact_bits(pairs: frozenset[str]) -> dict[str, tuple[int, int]]:
    """(contype, conaffinity) per class ('ground', 'sheet', 'object') for the allowed pairs."""
    touches = {"ground": 0, "sheet": 0, "object": 0}
    bit = {"ground": _GROUND_BIT, "sheet": _SHEET_BIT, "object": _OBJECT_BIT}
    for pair in pairs:
        a, b = pair.split("-")
        touches[a] |= bit[b]
        touches[b] |= bit[a]
    return {c: (bit[c] if touches[c] else 0, touches[c]) for c in bit}
_PANEL_RGBA = "0.95 0.62 0.55 1"
# MuJoCo 4.0.1 refuses flex elasticity under these ("flex elasticity is no longer integrated
# implicitly under integrator='implicit' and 'implicitfast'"), and every face is elastic
FLEX_REFUSING_INTEGRATORS = ("implicit", "implicitfast")
_CREASE_RGBA = "0.85 0.1 0.1 1"


@dataclass(frozen=True)
class BuiltModel:
    """An MJCF document and what it was built from.

    vertex_bodies: (V,) body name of each sheet vertex (merged key points share one).
    vertex_masses: (V,) kg lumped on each vertex before merging.
    effects: the effects built: the pattern's, or every one (``all_effects``).
    structure, values: the text as ``mjcf_text(structure, values)`` wrote it, so that a model of the
    same structure can be compiled from a kept ``MjSpec`` (``model.compile``); None and () for a
    text written otherwise.
    """

    xml: str
    pattern: CreasePattern
    settings: SimSettings
    mesh: SheetMesh
    vertex_bodies: tuple[str, ...]
    vertex_masses: np.ndarray
    effects: Effects
    structure: MjcfStructure | None = None
    values: tuple[str, ...] = ()


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.atleast_1d(values))


def _panel_moments(flat: np.ndarray, triangles: np.ndarray, density: float) -> np.ndarray:
    """(6,) mass, first moments (x, y) and second moments (xx, xy, yy) of a uniform plate, SI.

    Exact per triangle: integral of x x^T over a triangle = A / 12 (sum x_i x_i^T + s s^T),
    s the sum of its corners.
    """
    out = np.zeros(6)
    for tri in triangles:
        a, b, c = flat[tri]
        area = 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
        corners = np.array([a, b, c])
        total = corners.sum(axis=0)
        second = (corners.T @ corners + np.outer(total, total)) * area / 12.0
        out += density * np.array([area, area * total[0] / 3.0, area * total[1] / 3.0,
                                   second[0, 0], second[0, 1], second[1, 1]])
    return out


def _moment_rows(points: np.ndarray) -> np.ndarray:
    """(6, P): what point masses at ``points`` (P, 2) contribute to ``_panel_moments``."""
    x, y = points[:, 0], points[:, 1]
    return np.array([np.ones_like(x), x, y, x * x, x * y, y * y])


def panel_masses(flat: np.ndarray, triangles: np.ndarray, density: float) -> np.ndarray:
    """(P,) kg at a panel's vertices with the plate's mass, centre of mass and second moments.

    A panel moves nearly rigidly, and a rigid plate's inertia is set by exactly these six
    moments, so vertex masses that reproduce them give its continuum inertia; a third of each
    triangle to each corner gives about 1.5 times it for a flap on a fold. Of the masses that
    match (non-negative, closest to that third-per-corner lumping), the least-squares one is
    taken; a panel of too few vertices matches mass and centre exactly and the second moments as
    closely as its vertices allow, and converges as the mesh is refined.
    flat: (P, 2) the panel's vertices, m. triangles: (T, 3) local indices. density: kg/m^2.
    """
    count = len(flat)
    base = np.zeros(count)
    for tri in triangles:
        a, b, c = flat[tri]
        base[tri] += density * 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])) / 3.0
    # moments in the panel's own frame, scaled to unit size, so metres and metres squared weigh alike
    scale = max(float(np.max(np.abs(flat - flat.mean(axis=0)))), 1e-12)
    local = (flat - flat.mean(axis=0)) / scale
    rows = _moment_rows(local)
    want = _panel_moments(local, triangles, density) * scale ** 2
    # mass and centre weigh most, then the second moments, then the pull toward the base
    # lumping. Every vertex keeps at least half its base mass: a vertex left massless would be
    # lifted to ``min_key_point_mass`` by the builder and add mass the plate does not have.
    floor = 0.5 * base
    total = max(float(np.sum(base)), 1e-300)
    weights = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])[:, None]
    system = np.vstack([weights * rows / total, 1e-6 * np.eye(count) / total])
    goal = np.concatenate([weights[:, 0] * (want - rows @ floor) / total, 1e-6 * (base - floor) / total])
    return floor + nnls(system, goal)[0]


def lumped_masses(pattern: CreasePattern, mesh: SheetMesh) -> np.ndarray:
    """(V,) kg: each panel's mass spread over its vertices with the plate's inertia
    (``panel_masses``); explicit key-point masses win."""
    masses = np.zeros(len(mesh.vertex_names))
    density = pattern.material.areal_density
    for pm in mesh.panels:
        # the triangles in the panel's own numbering, through one lookup array (not a dict per vertex)
        local = np.zeros(max(pm.vertices, default=-1) + 1, dtype=int)
        local[list(pm.vertices)] = np.arange(len(pm.vertices))
        triangles = local[np.asarray(pm.triangles, dtype=int)].reshape(-1, 3)
        masses[list(pm.vertices)] += panel_masses(mesh.flat[list(pm.vertices)], triangles, density)
    for i, kp in enumerate(pattern.key_points):
        if kp.mass is not None:
            masses[i] = kp.mass
    return masses


def _cot(at: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
    """Cotangent of the angle at ``at`` between the directions to u and v."""
    a, b = u - at, v - at
    return float(np.dot(a, b) / max(np.linalg.norm(np.cross(a, b)), 1e-300))


def bending_row_sums(pattern: CreasePattern, mesh: SheetMesh) -> np.ndarray:
    """(V,) N/m: per vertex, the absolute row sum of MuJoCo's constant bending Hessian over all panels.

    MuJoCo's ``elastic2d="bend"`` is Wardetzky's quadratic bending: for each edge (i, j) inside a
    flex, between triangles (i, j, k) and (j, i, l), the Hessian is D / (A_ijk + A_jil) c c^T per
    axis, with D = E t^3 / (12 (1 - nu^2)) and c the cotangent weights below (checked against
    ``mjModel.flex_bending`` in test/test_large_pattern.py).
    """
    mat = pattern.material
    rows = np.zeros(len(mesh.vertex_names))
    if mat.young <= 0:
        return rows
    plate = plate_rigidity(mat.young, mat.poisson, mat.thickness)
    x = mesh.position
    for pm in mesh.panels:
        if len(pm.triangles) < 2:
            continue
        flap: dict[tuple[int, int], int] = {}
        for tri in pm.triangles:
            a, b, c = (int(v) for v in tri)
            for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
                flap[(u, v)] = w
        for (i, j), k in flap.items():
            if i > j or (j, i) not in flap:
                continue  # boundary edge, or the interior edge seen from its other side
            l = flap[(j, i)]
            xi, xj, xk, xl = x[i], x[j], x[k], x[l]
            area = 0.5 * (np.linalg.norm(np.cross(xj - xi, xk - xi)) + np.linalg.norm(np.cross(xi - xj, xl - xj)))
            cot_ik, cot_jk = _cot(xi, xj, xk), _cot(xj, xi, xk)
            cot_il, cot_jl = _cot(xi, xj, xl), _cot(xj, xi, xl)
            c = np.array([cot_jk + cot_jl, cot_ik + cot_il, -(cot_ik + cot_jk), -(cot_il + cot_jl)])
            rows[[i, j, k, l]] += plate / max(area, 1e-300) * np.abs(c) * np.abs(c).sum()
    return rows


def plane_stress_matrix(material: Material) -> np.ndarray:
    """(3, 3) Pa: plane-stress C in Voigt order (xx, yy, 2 xy), E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0],
    [0, 0, (1 - nu) / 2]]."""
    nu = material.poisson
    return material.young / (1.0 - nu ** 2) * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])


def membrane_row_sums(pattern: CreasePattern, mesh: SheetMesh) -> np.ndarray:
    """(V,) N/m: per vertex, the largest absolute row sum of the linear membrane stiffness.

    Each flat triangle is a constant-strain plane-stress element, K = t A B^T C B with
    C = E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]]: the small-strain limit of
    MuJoCo's ``elastic2d="stretch"``, used only to bound the iterations its solve needs.
    """
    mat = pattern.material
    rows = np.zeros(len(mesh.vertex_names))
    c = plane_stress_matrix(mat)
    p = mesh.flat
    for tri in mesh.triangles:
        (x1, y1), (x2, y2), (x3, y3) = p[tri]
        twice_area = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
        if abs(twice_area) < 1e-300:
            continue
        b = np.array([y2 - y3, y3 - y1, y1 - y2]) / twice_area
        d = np.array([x3 - x2, x1 - x3, x2 - x1]) / twice_area
        strain = np.zeros((3, 6))
        strain[0, 0::2], strain[1, 1::2] = b, d
        strain[2, 0::2], strain[2, 1::2] = d, b
        k = mat.thickness * abs(twice_area) / 2.0 * strain.T @ c @ strain
        per_dof = np.abs(k).sum(axis=1).reshape(3, 2).max(axis=1)
        rows[tri] += per_dof
    return rows


def face_damping_time(pattern: CreasePattern, panel_flat: np.ndarray) -> float:
    """Rayleigh (stiffness-proportional) damping time, s, for one panel's flex elasticity.

    A material of loss factor eta damps a mode of angular frequency omega like a Rayleigh term
    beta = eta / omega. MuJoCo takes one beta per flex, so it is referred to the panel's slowest
    elastic mode, its first bending mode as a cantilever strip of the panel's span L:
    omega_1 = 1.875^2 / L^2 sqrt(D / rho_A), D = E t^3 / (12 (1 - nu^2)). Faster modes (membrane
    vibration) are damped more than the material would; they carry next to no energy.
    panel_flat: (P, 2) the panel's key points in the flat layout, m.
    """
    mat = pattern.material
    span = max(float(np.max(np.linalg.norm(panel_flat[:, None] - panel_flat[None], axis=-1))), 1e-9)
    plate = plate_rigidity(mat.young, mat.poisson, mat.thickness)
    omega = 1.875 ** 2 / span ** 2 * np.sqrt(plate / mat.areal_density)
    return float(mat.loss_factor / omega)


def effective_metric_iterations(stiffness: np.ndarray, masses: np.ndarray, settings: SimSettings) -> int:
    """Iterations the discrete integrator's M + h^2 K solve needs to reach ``settings.tolerance``.

    MuJoCo 4.0.1 solves qacc_smooth in the effective metric M + h^2 K iteratively (CG with
    per-vertex 3x3 block preconditioning) and caps that solve by ``option/iterations``, the same
    cap as the constraint solver's. When panel bending is stiff against the key-point masses the
    metric is ill-conditioned: BoxPleatPyramid's 3.9 mm panels (h^2 K / m about 150 at 1 ms) need
    about 100 iterations, and with the presets' 20 or 50 the solve stops short and MuJoCo raises
    mjWARN_INERTIA ("inertia matrix is too close to singular") at the first folding step.
    stiffness: (V,) Gershgorin row sums of K, N/m. masses: (V,) kg per vertex body.
    Bound: condition number kappa <= 1 + h^2 max(K_row / m); CG needs about
    sqrt(kappa) / 2 ln(2 / tol) iterations; twice that for margin.
    """
    if not len(stiffness):
        return 0
    ratio = float(np.max(settings.timestep ** 2 * stiffness / np.maximum(masses, 1e-300)))
    tol = min(max(settings.tolerance, 1e-15), 0.5)
    return int(np.ceil(np.sqrt(1.0 + ratio) * np.log(2.0 / tol)))


Attributes = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class MjcfStructure:
    """Everything of a model's MJCF text but what moves with its key points: the text is this with
    ``slots`` values filled in (``mjcf_text``), so designs that differ only in positions share it.

    Each field is what the document writes, as text: names, settings, the motors' frames, the point
    bodies' joints, the objects, the flexes' bodies and triangles, the actuators. What moves (the
    slots, in document order): the option's iteration cap; each point body's position, mass and
    diagonal inertia (the motors' carried bodies, then the world's); each object's position and
    orientation; each flex's damping time.
    motors: (body, pivot, axis, range, armature, horn geom, horn mass, carried bodies) per motor.
    world_bodies: (body, ((joint, axis, range or None), ...)) per point body on the world.
    objects: (body, free joint or None, the geom's attributes) per object.
    flexes: (flex, contact, elasticity less its damping) attributes per panel.
    actuators: (tag, attributes) per actuator, the pattern's then the motors'.
    """

    model_name: str
    header: str
    option: Attributes
    disabled: Attributes
    ground: Attributes
    motors: tuple[tuple, ...]
    world_bodies: tuple[tuple[str, tuple[tuple[str, str, str | None], ...]], ...]
    objects: tuple[tuple[str, str | None, Attributes], ...]
    flexes: tuple[tuple[Attributes, Attributes, Attributes], ...]
    actuators: tuple[tuple[str, Attributes], ...]

    @property
    def slots(self) -> int:
        """How many values the text takes."""
        bodies = sum(len(m[7]) for m in self.motors) + len(self.world_bodies)
        return 1 + 3 * bodies + 2 * len(self.objects) + len(self.flexes)

    def slot_fields(self) -> list[tuple[str, str | None, str]]:
        """Per slot, in document order, the ``mujoco.MjSpec`` field its attribute sets: (element kind
        'option', 'body' or 'flex', element name (None for the option), field)."""
        fields: list[tuple[str, str | None, str]] = [("option", None, "iterations")]
        bodies = [b for m in self.motors for b in m[7]] + [b for b, _ in self.world_bodies]
        for body in bodies:
            fields += [("body", body, "pos"), ("body", body, "mass"), ("body", body, "inertia")]
        for body, _, _ in self.objects:
            fields += [("body", body, "pos"), ("body", body, "quat")]
        fields += [("flex", dict(flex)["name"], "damping") for flex, _, _ in self.flexes]
        return fields


# Stands for a value in a cached template: a character no attribute or name of the text can hold
# (names are checked against NAME_CHARACTERS, and numbers never hold it), so the serialized
# template splits at exactly its slots; ``mjcf_text`` checks the count all the same.
_SLOT = "\x00"
# Templates kept (least recently used dropped): a study builds one structure per mesh topology,
# and the catapult's designs have a handful; each template is about 10 kB.
TEMPLATE_CACHE_SIZE = 64


def _local_elements(pm) -> list[int]:
    """A panel's triangles (T * 3,) in its own vertex numbering, as its flex's ``element`` lists them."""
    local = {v: k for k, v in enumerate(pm.vertices)}
    return [local[int(v)] for v in pm.triangles.reshape(-1)]


def _actuator_elements(pattern: CreasePattern, settings: SimSettings, first_of: dict[str, str]
                       ) -> tuple[tuple[str, Attributes], ...]:
    """(tag, attributes) of every actuator: the pattern's position actuators, then its motors'.
    Raises PatternError for a Dynamixel under an integrator that cannot take its back-EMF."""
    out = []
    for act in pattern.actuators:
        attrs = dict(name=names.actuator(act.name), joint=names.key_point_joint(first_of[act.key_point], act.axis),
                     kp=f"{act.kp:g}", kv=f"{act.kv:g}", ctrlrange=_fmt(act.ctrl_range))
        if act.force_limit > 0:
            attrs["forcerange"] = _fmt([-act.force_limit, act.force_limit])
        out.append(("position", tuple(attrs.items())))
    for motor in pattern.motors:
        if motor.model == IDEAL_MODEL:
            attrs = dict(name=names.motor(motor.name), joint=names.motor(motor.name), kp=f"{motor.kp:g}",
                         kv=f"{motor.kv:g}", ctrlrange=_fmt(motor.ctrl_range))
            if motor.force_limit > 0:
                attrs["forcerange"] = _fmt([-motor.force_limit, motor.force_limit])
            out.append(("position", tuple(attrs.items())))
            continue
        # a Dynamixel: ctrl is the PWM duty in [-1, 1] (Simulation computes it each step from the
        # firmware's profile and P controller); force = stall_torque * duty - (stall_torque /
        # no_load_speed) * qdot, the DC motor's torque-speed line (motors.dynamixel). The discrete
        # integrator takes the velocity bias implicitly, as it must: inertia / slope is ~40 us.
        if settings.integrator in ("Euler", "RK4"):
            raise PatternError(Problem(f"motor '{motor.name}'", f"a Dynamixel motor needs an integrator that "
                                       f"takes its back-EMF implicitly (discrete, implicit, implicitfast), "
                                       f"not {settings.integrator}: its ~40 us time constant diverges"))
        dxl = model_named(motor.model)
        out.append(("general", (("name", names.motor(motor.name)), ("joint", names.motor(motor.name)),
                                ("ctrlrange", "-1 1"), ("gainprm", f"{dxl.stall_torque:.9g}"), ("biastype", "affine"),
                                ("biasprm", f"0 0 {-dxl.back_emf_damping:.9g}"))))
    return tuple(out)


def write_mjcf(structure: MjcfStructure, values: list[str]) -> str:
    """The MJCF text of ``structure`` with ``values`` (``structure.slots`` strings, document order)
    in its slots, written through ElementTree: the text as a fresh build writes it."""
    value = iter(values)
    root = ET.Element("mujoco", model=structure.model_name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option_attrs = dict(structure.option)
    option = ET.SubElement(root, "option", timestep=option_attrs["timestep"], integrator=option_attrs["integrator"],
                           solver=option_attrs["solver"], iterations=next(value),
                           tolerance=option_attrs["tolerance"], cone=option_attrs["cone"],
                           gravity=option_attrs["gravity"])
    if structure.disabled:
        ET.SubElement(option, "flag", **dict(structure.disabled))
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="960")
    ET.SubElement(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.45 0.45 0.45", specular="0 0 0")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="sky", type="skybox", builtin="gradient", rgb1="0.75 0.85 0.95",
                  rgb2="0.98 0.98 1.0", width="64", height="64")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", rgb1="0.92 0.92 0.92",
                  rgb2="0.82 0.82 0.85", width="256", height="256")
    # 5 cm squares, so distances can be read off a picture
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="20 20", texuniform="true",
                  reflectance="0")
    world = ET.SubElement(root, "worldbody")
    # a directional light without shadows: shadow maps over a 4 m ground speckle on the CPU renderer
    ET.SubElement(world, "light", pos="0.5 -0.5 1.5", dir="-0.3 0.3 -1", directional="true", diffuse="0.5 0.5 0.5",
                  castshadow="false")
    # the ground sits one flex radius below z = 0, so a flat sheet at z = 0 rests on it without overlap
    ET.SubElement(world, "geom", name=names.GROUND, type="plane", size="2 2 0.05", material="grid",
                  **dict(structure.ground))

    def add_point_body(parent: ET.Element, body: str, joints) -> None:
        el = ET.SubElement(parent, "body", name=body, pos=next(value))
        for joint, axis, limits in joints:
            attrs = dict(name=joint, type="slide", axis=axis)
            if limits is not None:
                attrs["range"] = limits
            ET.SubElement(el, "joint", **attrs)
        ET.SubElement(el, "inertial", pos="0 0 0", mass=next(value), diaginertia=next(value))

    for body, pivot, axis, ctrl_range, armature, horn, horn_mass, carried in structure.motors:
        mbody = ET.SubElement(world, "body", name=body, pos=pivot)
        ET.SubElement(mbody, "joint", name=body, type="hinge", axis=axis, range=ctrl_range, armature=armature,
                      damping="0")
        ET.SubElement(mbody, "geom", name=horn, type="cylinder", size="0.006 0.01", zaxis=axis, mass=horn_mass,
                      rgba="0.15 0.15 0.18 1", contype="0", conaffinity="0")
        for carried_body in carried:
            add_point_body(mbody, carried_body, ())
    for body, joints in structure.world_bodies:
        add_point_body(world, body, joints)
    for body, joint, geom in structure.objects:
        ob = ET.SubElement(world, "body", name=body, pos=next(value), quat=next(value))
        if joint is not None:
            ET.SubElement(ob, "freejoint", name=joint)
        ET.SubElement(ob, "geom", **dict(geom))

    deformable = ET.SubElement(root, "deformable")
    for flex_attrs, contact, elasticity in structure.flexes:
        flex = ET.SubElement(deformable, "flex", **dict(flex_attrs))
        ET.SubElement(flex, "contact", **dict(contact))
        ET.SubElement(flex, "elasticity", **dict(elasticity), damping=next(value))

    if structure.actuators:
        actuators = ET.SubElement(root, "actuator")
        for tag, attrs in structure.actuators:
            ET.SubElement(actuators, tag, **dict(attrs))

    ET.indent(root, space="  ")
    return structure.header + ET.tostring(root, encoding="unicode") + "\n"


@lru_cache(maxsize=TEMPLATE_CACHE_SIZE)
def mjcf_template(structure: MjcfStructure) -> tuple[str, ...] | None:
    """The text of ``structure`` cut at its slots (``structure.slots + 1`` pieces), or None where
    it cannot be cut so (a name holding the slot character). A pure function of ``structure``,
    cached; lru_cache is safe to call from several threads at once."""
    pieces = tuple(write_mjcf(structure, [_SLOT] * structure.slots).split(_SLOT))
    return pieces if len(pieces) == structure.slots + 1 else None


def mjcf_text(structure: MjcfStructure, values: list[str]) -> str:
    """The MJCF text of ``structure`` with ``values`` in its slots, from the cached template: the
    same text as ``write_mjcf`` writes, without building and serializing the element tree again."""
    if len(values) != structure.slots:
        raise ValueError(f"{structure.model_name}: {len(values)} values for {structure.slots} slots")
    pieces = mjcf_template(structure)
    if pieces is None:
        return write_mjcf(structure, values)
    out = [pieces[0]]
    for value, piece in zip(values, pieces[1:]):
        out.append(value)
        out.append(piece)
    return "".join(out)


def build_model(pattern: CreasePattern, settings: SimSettings | None = None,
                refinement: Refinement | None = None, all_effects: bool = False,
                panels: tuple[Panel, ...] | None = None) -> BuiltModel:
    """Build the MJCF for a validated pattern. Raises PatternError for what only shows at build time.

    settings, refinement: None takes the pattern file's preset (``presets.resolve``); the file's other
    ``simulation:`` entries override the settings either way. panels: what ``validate_pattern``
    returned for this pattern; None detects them here.
    Only the effects the scene calls for are built (``pattern.effects``): undeclared contact pairs
    are never checked, contact is switched off when no pair is left, friction, gravity and panel
    bending go when not wanted. ``all_effects`` builds every effect instead, for comparison.
    """
    # validate_pattern checks names first; a pattern built by hand may have skipped it
    bad_names = name_problems(pattern)
    if bad_names:
        raise PatternError(bad_names)
    if settings is None:
        chosen = resolve(pattern)
        settings = chosen.settings
        refinement = refinement if refinement is not None else chosen.refinement
    overrides = {k: v for k, v in pattern.simulation.items() if k != "preset"}
    if overrides:
        try:
            settings = settings.with_overrides(overrides)
        except (KeyError, TypeError) as error:
            raise PatternError(Problem("simulation", str(error).strip('"')))
    bad_keywords = settings.keyword_problems()
    if bad_keywords:
        raise PatternError([Problem("simulation", what) for what in bad_keywords])
    if settings.integrator in FLEX_REFUSING_INTEGRATORS:
        raise PatternError(Problem("simulation.integrator", f"'{settings.integrator}' cannot integrate the faces' "
                                   "elasticity (MuJoCo refuses flex elasticity under it); use 'discrete' or 'Euler'"))
    if settings.integrator == "discrete" and settings.solver == "PGS":
        raise PatternError(Problem("simulation.solver", "'PGS' does not run with flexes under the 'discrete' "
                                   "integrator (MuJoCo refuses it); use 'Newton' or 'CG'"))
    if not pattern.material.young > 0:
        raise PatternError(Problem("material.young", f"must be positive, got {pattern.material.young}: the faces' "
                                                     "in-plane stiffness comes from it"))
    mesh = mesh_pattern(pattern, refinement, panels=panels)
    masses = lumped_masses(pattern, mesh)

    # merged groups become one body named after the first member
    first_of = {n: n for n in pattern.key_point_names}
    for group in pattern.merge:
        for member in group:
            first_of[member] = group[0]
    body_of = {n: names.key_point_body(first_of[n]) for n in pattern.key_point_names}
    vertex_bodies = [body_of[n] for n in pattern.key_point_names]
    vertex_bodies += [names.refinement_body(n) for n in mesh.vertex_names[mesh.key_point_count:]]

    problems = []
    for pm in mesh.panels:
        bodies = [vertex_bodies[v] for v in pm.vertices]
        if len(set(bodies)) != len(bodies):
            problems.append(Problem(f"panel '{pm.name}'", "contains two key points of one merge group; "
                                                          "merged key points must lie on different panels",
                                    (("panel", pm.name),)))
    if problems:
        raise PatternError(problems)

    effects = ALL_EFFECTS if all_effects else pattern.effects
    pairs = effects.contact_pairs(len(pattern.objects))
    bits = contact_bits(pairs)
    condim = "3" if effects.friction else "1"
    gravity = settings.gravity if effects.gravity else (0.0, 0.0, 0.0)

    carried_by = {k: m for m in pattern.motors for k in m.carries}
    body_mass: dict[str, float] = {}
    for i, name in enumerate(pattern.key_point_names):
        body_mass[body_of[name]] = body_mass.get(body_of[name], 0.0) + masses[i]
    for v in range(mesh.key_point_count, len(mesh.vertex_names)):
        body_mass[vertex_bodies[v]] = masses[v]

    bending = effects.bending and settings.panel_bending
    iterations = settings.iterations
    if settings.integrator == "discrete":
        # the discrete integrator's M + h^2 K solve shares option/iterations with the constraint
        # solver; raise the cap to what the faces' membrane and bending stiffness need (see
        # effective_metric_iterations). Both solves stop on tolerance, so a higher cap costs
        # nothing where it is not needed.
        face_rows = membrane_row_sums(pattern, mesh)
        if bending:
            face_rows = face_rows + bending_row_sums(pattern, mesh)
        rows: dict[str, float] = {}
        for b, row in zip(vertex_bodies, face_rows):
            rows[b] = rows.get(b, 0.0) + float(row)  # merged key points share one body's dofs
        stiffness = np.array(list(rows.values()))
        point_mass = np.array([max(body_mass[b], settings.min_key_point_mass) for b in rows])
        iterations = max(iterations, effective_metric_iterations(stiffness, point_mass, settings))

    solref = f"{settings.contact_timeconst:g} {settings.contact_dampratio:g}"
    disabled = {}
    if not pairs:
        disabled["contact"] = "disable"
    if not effects.gravity:
        disabled["gravity"] = "disable"
    # the point bodies on the world, each with its slide joints (name, axis, range or None) and start
    placed = set(body_of[k] for k in carried_by)
    world_bodies, world_positions = [], []
    for kp in pattern.key_points:
        body = body_of[kp.name]
        if body in placed:
            continue
        placed.add(body)
        first = pattern.key_point(first_of[kp.name])
        stops = {a: (lo, hi) for a, lo, hi in first.limits}
        world_bodies.append((body, tuple((f"{body}_{a}", _AXIS_VECTORS[a], _fmt(stops[a]) if a in stops else None)
                                         for a in first.axes)))
        world_positions.append(first.position)
    for v in range(mesh.key_point_count, len(mesh.vertex_names)):
        body = vertex_bodies[v]
        world_bodies.append((body, tuple((f"{body}_{a}", _AXIS_VECTORS[a], None) for a in AXES)))
        world_positions.append(mesh.position[v])
    mat = pattern.material
    structure = MjcfStructure(
        model_name=names.model(pattern.name),
        header=(f"<!-- Generated by origami_ros from pattern '{names.comment_text(pattern.name)}'. Names: see "
                "origami_ros/model/names.py. -->\n"),
        option=(("timestep", f"{settings.timestep:g}"), ("integrator", settings.integrator),
                ("solver", settings.solver), ("tolerance", f"{settings.tolerance:g}"), ("cone", settings.cone),
                ("gravity", _fmt(gravity))),
        disabled=tuple(disabled.items()),
        ground=(("pos", f"0 0 {-settings.flex_radius:g}"), ("contype", str(bits["ground"][0])),
                ("conaffinity", str(bits["ground"][1])), ("condim", condim), ("solref", solref)),
        motors=tuple((names.motor(m.name), _fmt(m.pivot), _fmt(m.axis), _fmt(m.ctrl_range), f"{m.armature:g}",
                      names.motor_horn(m.name), f"{m.horn_mass:g}", tuple(body_of[k] for k in m.carries))
                     for m in pattern.motors),
        world_bodies=tuple(world_bodies),
        objects=tuple((names.object_body(o.name), names.object_joint(o.name) if o.free else None,
                       (("name", names.object_body(o.name)), ("type", o.shape), ("size", _fmt(o.size)),
                        ("mass", f"{o.mass:g}"), ("friction", f"{o.friction:g} 0.005 0.0001"), ("condim", condim),
                        ("contype", str(bits["object"][0])), ("conaffinity", str(bits["object"][1])),
                        ("rgba", "0.2 0.45 0.9 1"), ("solref", solref)))
                      for o in pattern.objects),
        flexes=tuple(
            ((("name", names.panel_flex(pm.name)), ("dim", "2"),
              ("body", " ".join(vertex_bodies[v] for v in pm.vertices)),
              ("element", " ".join(map(str, _local_elements(pm)))), ("radius", f"{settings.flex_radius:g}"),
              ("rgba", _PANEL_RGBA)),
             (("condim", condim), ("contype", str(bits["sheet"][0])), ("conaffinity", str(bits["sheet"][1])),
              ("selfcollide", "auto" if "sheet-sheet" in pairs else "none"),
              ("margin", f"{settings.flex_margin:g}"), ("solref", solref)),
             (("young", f"{mat.young:g}"), ("poisson", f"{mat.poisson:g}"), ("thickness", f"{mat.thickness:g}"),
              ("elastic2d", "both" if bending and len(pm.triangles) > 1 else "stretch")))
            for pm in mesh.panels),
        actuators=_actuator_elements(pattern, settings, first_of))

    # what moves with the key points, in the order the document holds it (MjcfStructure.slot_fields)
    values = [str(iterations)]

    def point_body(body: str, pos) -> None:
        mass = max(body_mass.get(body, 0.0), settings.min_key_point_mass)
        values.extend((_fmt(pos), f"{mass:.9g}", _fmt([mass * settings.flex_radius ** 2] * 3)))

    for motor in pattern.motors:
        for k in motor.carries:
            point_body(body_of[k], np.subtract(pattern.key_point(k).position, motor.pivot))
    for (body, _), pos in zip(world_bodies, world_positions):
        point_body(body, pos)
    for obj in pattern.objects:
        values.extend((_fmt(obj.position), _fmt(obj.quaternion)))
    values.extend(f"{face_damping_time(pattern, mesh.flat[list(pm.vertices)]):.6g}" for pm in mesh.panels)
    return BuiltModel(mjcf_text(structure, values), pattern, settings, mesh, tuple(vertex_bodies), masses, effects,
                      structure, tuple(values))
