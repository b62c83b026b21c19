"""The crease-pattern data model: frozen dataclasses, SI units and radians.

A pattern is a planar graph drawn in the (x, y) plane of the sheet: key points joined by crease and
boundary lines. Topology and meshing use only (x, y); the built model places each key point at
``position`` (x, y, z), which defaults to (x, y, z_offset) and may differ for designs that start
pre-folded (closed loops, the catapult).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Mapping

from ..motors.dynamixel import ASSUMED_ARMATURE, DEFAULT_MODEL
from ..motors.throw import CATAPULT_THROW

Axis = Literal["x", "y", "z"]
AXES: tuple[Axis, ...] = ("x", "y", "z")
LineKind = Literal["crease", "boundary"]
Assignment = Literal["mountain", "valley", "unassigned"]
ShapeKind = Literal["sphere", "box"]
# The profile target that schedules folding: 0 = every crease at its rest angle, 1 = at its target.
FOLD_CONTROL = "fold"


@dataclass(frozen=True)
class KeyPoint:
    """A vertex of the crease pattern and, in the model, one point-mass body.

    flat: (x, y) in the crease-pattern plane, metres.
    position: (x, y, z) of the body at t = 0, metres.
    axes: the world axes the body may slide along; empty means fixed to the world.
    mass: kg; None lumps it from the areas of the panels around it.
    limits: per axis, (lower, upper) travel from the start position in m: a mechanical stop.
    """

    name: str
    flat: tuple[float, float]
    position: tuple[float, float, float]
    axes: tuple[Axis, ...] = ()
    mass: float | None = None
    limits: tuple[tuple[Axis, float, float], ...] = ()

    def limit(self, axis: str) -> tuple[float, float] | None:
        for a, lo, hi in self.limits:
            if a == axis:
                return (lo, hi)
        return None


@dataclass(frozen=True)
class Line:
    """A straight segment between two key points: a crease (hinge) or a boundary edge.

    Crease mechanics (None takes the pattern's ``creases`` defaults): stiffness, N m/rad per metre
    of crease (N/rad); damping, N m s/rad per metre (N s/rad); rest_angle and target_angle, rad,
    fold angles with valley positive (0 is flat). A fold schedule moves each crease's rest angle
    from rest_angle toward target_angle.
    """

    start: str
    end: str
    kind: LineKind
    assignment: Assignment = "unassigned"
    stiffness: float | None = None
    damping: float | None = None
    rest_angle: float | None = None
    target_angle: float | None = None

    @property
    def key(self) -> frozenset[str]:
        return frozenset((self.start, self.end))


@dataclass(frozen=True)
class PanelSpec:
    """A panel as the user gives it: a seed point clicked inside a region, or its key points."""

    name: str
    seed: tuple[float, float] | None = None
    key_points: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Actuator:
    """A position servo on one slide joint of a key point.

    ctrl_range: target range in metres, relative to the key point's start position.
    kp: N/m; kv: N s/m; force_limit: N (0 means unlimited).
    """

    name: str
    key_point: str
    axis: Axis
    ctrl_range: tuple[float, float]
    kp: float = 5.0
    kv: float = 0.05
    force_limit: float = 0.0


@dataclass(frozen=True)
class Motor:
    """A revolute motor whose horn carries key points, as a Dynamixel carries a mounting basket.

    pivot: world position of the motor axis, metres. axis: unit vector; a positive angle turns
    the horn the way the design calls "outward", so both mirrored motors take the same command.
    ctrl_range: radians. carries: key points fixed to the horn. horn_mass: kg. armature: kg m^2,
    the reflected rotor inertia (``motors.dynamixel.ASSUMED_ARMATURE``: no datasheet gives it).
    model: a name in ``motors.dynamixel.MODEL_NAMES``: a Dynamixel (its firmware's profile and P
    controller and its DC motor's torque-speed line, ``motors.dynamixel``), or ``ideal``, the former
    position servo with kp (N m/rad), kv (N m s/rad) and force_limit (N m, 0 unlimited), which only
    ``ideal`` uses. profile_velocity: the Profile Velocity a command (``Simulation.set_targets``)
    is written with, rad/s (0: a step), by default the Dynamixel node's ``profile_velocity_rad_s``;
    keyframes carry their own (``motors.dynamixel.keyframe_goal_writes``). profile_acceleration:
    Profile Acceleration, rad/s^2 (0: unlimited, as ``config/dynamixel.yaml`` sets it).
    """

    name: str
    pivot: tuple[float, float, float]
    axis: tuple[float, float, float]
    carries: tuple[str, ...]
    ctrl_range: tuple[float, float]
    kp: float = 2.0
    kv: float = 0.02
    horn_mass: float = 0.005
    armature: float = ASSUMED_ARMATURE
    force_limit: float = 0.0
    model: str = DEFAULT_MODEL
    profile_velocity: float = CATAPULT_THROW.speed_rad_s
    profile_acceleration: float = 0.0


@dataclass(frozen=True)
class SceneObject:
    """A rigid object: a sphere (size = (radius,)) or box (size = half-extents), metres and kg."""

    name: str
    shape: ShapeKind
    size: tuple[float, ...]
    mass: float
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    friction: float = 0.8
    free: bool = True


@dataclass(frozen=True)
class Keyframe:
    """Actuation targets at time t (s): actuator targets in metres, motor targets in radians."""

    time: float
    targets: Mapping[str, float]


@dataclass(frozen=True)
class Task:
    """What the mechanism is for, so runs and tests can say whether it did its job.

    kind: a name in ``pattern.tasks.TASK_KINDS`` (the one list of kinds, with what each measures
    and whether it needs an ``object``). object: the scene object it watches. seconds: episode
    length, s, counted from the start of the profile. settled_start: before the profile starts,
    let the mounted sheet and its objects settle under gravity with every target held at its
    profile-start value (``sim.simulation.Simulation.settle``), so runs start from rest.
    """

    kind: str = "none"
    object: str | None = None
    seconds: float = 2.0
    settled_start: bool = False


CONTACT_PAIRS: tuple[str, ...] = ("sheet-ground", "object-sheet", "object-ground", "object-object", "sheet-sheet")


@dataclass(frozen=True)
class Effects:
    """The physics a scene calls for; the model builder enables only these.

    contacts: which pairs may touch (names from CONTACT_PAIRS); None infers them from the scene:
    the sheet and the ground always, objects with the sheet and the ground when there are
    objects, objects with each other when there are several, the sheet with itself never.
    The other fields are the flags of ``EFFECT_FLAGS``.
    """

    contacts: frozenset[str] | None = None
    gravity: bool = True
    friction: bool = True
    bending: bool = True
    # a thrown object's flight, once nothing can reach it, in closed form (``sim.flight``) in
    # runs that stop once the throw is decided; False simulates it step by step
    closed_form_flight: bool = True

    def contact_pairs(self, object_count: int) -> frozenset[str]:
        if self.contacts is not None:
            return self.contacts
        pairs = {"sheet-ground"}
        if object_count:
            pairs |= {"object-sheet", "object-ground"}
        if object_count > 1:
            pairs.add("object-object")
        return frozenset(pairs)


# the true/false effects a file may switch off, in file order
EFFECT_FLAGS: tuple[str, ...] = ("gravity", "friction", "bending", "closed_form_flight")
# every effect simulated: every contact pair, and the flight step by step
ALL_EFFECTS = Effects(contacts=frozenset(CONTACT_PAIRS), closed_form_flight=False)


@dataclass(frozen=True)
class CreaseDefaults:
    """Pattern-wide crease mechanics; the zero default is the paper's free hinge.

    stiffness: N/rad (torque per radian per metre of crease). damping: N s/rad per metre.
    rest_angle: rad, valley positive; None means each crease rests at its start-pose angle (a
    pre-folded design starts free of stress).
    elastic_limit: rad, or None for a fold that never yields. A fold bent further from its rest
    angle than this (by mounting it into its start pose) yields: its rest angle is set plastically
    to within ``elastic_limit`` of the start-pose angle, so it keeps only that much elastic
    pre-stress. 0 sets every fold at its start pose; None keeps ``rest_angle`` whatever the pose.
    """

    stiffness: float = 0.0
    damping: float = 0.0
    rest_angle: float | None = None
    elastic_limit: float | None = None


@dataclass(frozen=True)
class Material:
    """Sheet material: areal density (kg/m^2) for lumped masses; the faces' in-plane (membrane) and
    bending stiffness from E (Pa), nu and t (m); loss_factor: the material's loss tangent tan(delta)
    (dimensionless), from which the faces' damping follows (``model.mjcf.face_damping_time``)."""

    areal_density: float = 0.5
    young: float = 5.0e6
    poisson: float = 0.3
    thickness: float = 0.002
    loss_factor: float = 0.02


@dataclass(frozen=True)
class CreasePattern:
    """A whole pattern file, validated."""

    name: str
    key_points: tuple[KeyPoint, ...]
    lines: tuple[Line, ...]
    panels: tuple[PanelSpec, ...]
    material: Material = Material()
    creases: CreaseDefaults = CreaseDefaults()
    actuators: tuple[Actuator, ...] = ()
    motors: tuple[Motor, ...] = ()
    objects: tuple[SceneObject, ...] = ()
    merge: tuple[tuple[str, ...], ...] = ()
    profile: tuple[Keyframe, ...] = ()
    task: Task = Task()
    effects: Effects = Effects()
    simulation: Mapping[str, object] = field(default_factory=dict)
    metadata: Mapping[str, object] = field(default_factory=dict)

    def key_point(self, name: str) -> KeyPoint:
        """The key point called ``name``; a LookupError names the pattern (asking for one it lacks is a bug:
        a pattern from a file is validated, so every name it refers to exists)."""
        for kp in self.key_points:
            if kp.name == name:
                return kp
        raise LookupError(f"pattern '{self.name}' has no key point '{name}'")

    @property
    def key_point_names(self) -> tuple[str, ...]:
        return tuple(kp.name for kp in self.key_points)

    @property
    def control_names(self) -> tuple[str, ...]:
        """Actuators then motors: the order of commands and joint_states."""
        return tuple(a.name for a in self.actuators) + tuple(m.name for m in self.motors)
