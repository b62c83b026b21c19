"""The YAML pattern file: parse with strict keys and types, write back losslessly.

Lengths are metres and masses kilograms; angles in the file are degrees (keys end in ``_deg``) and
become radians here, once. See ``patterns/two_panel_fold.yaml`` for a commented example.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import PatternError, Problem
from .tasks import TASK_KINDS
from .limits import (
    MAX_ALIAS_EXPANSION, MAX_KEY_POINTS, MAX_LINES, MAX_NESTING_DEPTH, MAX_YAML_BYTES, check_count,
    is_finite_number, read_pattern_text, shown,
)
from .simulation_section import ground_height, read_simulation
from .types import (
    AXES,
    CONTACT_PAIRS,
    EFFECT_FLAGS,
    Actuator,
    CreaseDefaults,
    Effects,
    CreasePattern,
    Keyframe,
    KeyPoint,
    Line,
    Material,
    Motor,
    PanelSpec,
    SceneObject,
    Task,
)
from .geometry import ZERO_VECTOR
from .validate import validate_pattern

FORMAT = "origami_ros/pattern@1"

# A coordinate beyond this many metres is almost surely millimetres or canvas pixels.
MAX_PLAUSIBLE_LENGTH_M = 5.0

_TOP_KEYS = {
    "format", "name", "metadata", "key_points", "lines", "panels", "material", "creases", "actuators",
    "motors", "objects", "merge", "profile", "task", "effects", "simulation",
}
_KEY_POINT_KEYS = {"name", "x", "y", "z", "position", "axes", "mass", "limits"}
_LINE_KEYS = {"from", "to", "kind", "assignment", "stiffness", "damping", "rest_angle_deg", "target_angle_deg"}
_CREASE_KEYS = {"stiffness", "damping", "rest_angle_deg", "elastic_limit_deg"}
_PANEL_KEYS = {"name", "seed", "key_points"}
_MATERIAL_KEYS = {"areal_density", "young", "poisson", "thickness", "loss_factor"}
_MATERIAL_INPUT_KEYS = _MATERIAL_KEYS | {"preset", "calibrated"}
_ACTUATOR_KEYS = {"name", "key_point", "axis", "range", "kp", "kv", "force_limit"}
_MOTOR_KEYS = {"name", "pivot", "axis", "carries", "range_deg", "kp", "kv", "horn_mass", "armature",
               "force_limit", "model", "profile_velocity_deg_s", "profile_acceleration_deg_s2"}
_OBJECT_KEYS = {"name", "shape", "size", "mass", "position", "quaternion", "friction", "free"}
_KEYFRAME_KEYS = {"t", "targets"}
_TASK_KEYS = {"kind", "object", "seconds", "settled_start"}
_EFFECT_KEYS = {"contacts", *EFFECT_FLAGS}
# floats YAML 1.2 reads as numbers but PyYAML's YAML 1.1 resolver leaves as strings (1e9, 3.0e9)
_YAML11_FLOAT_MISSED = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


class _Reader:
    """Collects problems while reading, so one error can report all of them."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []
        # the item being read, as Problem refs, once it is known (its name read)
        self.refs: tuple = ()

    def about(self, kind: str, name: str | int) -> None:
        """Problems from here on are about this item (until the next ``about`` or ``about_nothing``)."""
        self.refs = ((kind, name),) if name != "" else ()

    def about_nothing(self) -> None:
        self.refs = ()

    def fail(self, where: str, what: str) -> None:
        self.problems.append(Problem(where, what, self.refs))

    def mapping(self, value: Any, where: str, allowed: set[str], required: set[str] = frozenset()) -> dict:
        if not isinstance(value, Mapping):
            self.fail(where, f"expected a mapping, got {type(value).__name__}")
            return {}
        for key in value:
            if key not in allowed:
                hint = _closest(str(key), allowed)
                self.fail(where, f"unknown key '{key}'" + (f" (did you mean '{hint}'?)" if hint else ""))
        for key in sorted(required - set(value)):
            self.fail(where, f"missing required key '{key}'")
        return dict(value)

    def sequence(self, value: Any, where: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            self.fail(where, f"expected a list, got {type(value).__name__}")
            return []
        return value

    def number(self, value: Any, where: str, *, positive: bool = False, non_negative: bool = False,
               length: bool = False, default: float | None = None) -> float:
        if value is None and default is not None:
            return default
        if isinstance(value, str) and _YAML11_FLOAT_MISSED.fullmatch(value.strip()):
            # PyYAML follows YAML 1.1, where 3.0e9 (no sign in the exponent) is a string
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            unit = " (plain number in SI units: metres, kilograms, seconds)" if isinstance(value, str) else ""
            self.fail(where, f"expected a number, got {shown(value)}{unit}")
            return default if default is not None else 0.0
        if not is_finite_number(value):
            # an integer beyond a float's range (10**400) overflows float() instead of becoming inf
            self.fail(where, f"expected a finite number, got {shown(value)}")
            return 0.0
        x = float(value)
        if positive and x <= 0:
            self.fail(where, f"must be positive, got {x}")
        if non_negative and x < 0:
            self.fail(where, f"must not be negative, got {x}")
        if length and abs(x) > MAX_PLAUSIBLE_LENGTH_M:
            self.fail(where, f"{x} m is implausibly large: lengths are in metres (millimetres given?)")
        return x

    def flag(self, value: Any, where: str, *, default: bool) -> bool:
        if value is None:
            return default
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {shown(value)}")
            return default
        return value

    def vector(self, value: Any, where: str, size: int | tuple[int, ...], *, length: bool = False,
               positive: bool = False) -> tuple[float, ...]:
        sizes = (size,) if isinstance(size, int) else size
        if not isinstance(value, (list, tuple)) or len(value) not in sizes:
            want = " or ".join(str(s) for s in sizes)
            self.fail(where, f"expected a list of {want} numbers, got {shown(value)}")
            return tuple([0.0] * sizes[0])
        return tuple(self.number(v, f"{where}[{i}]", length=length, positive=positive)
                     for i, v in enumerate(value))

    def text(self, value: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str) or not value:
            self.fail(where, f"expected a non-empty string, got {shown(value)}")
            return ""
        if choices is not None and value not in choices:
            self.fail(where, f"{shown(value)} is not one of {', '.join(choices)}")
        return value


def _closest(word: str, options: set[str]) -> str | None:
    import difflib

    match = difflib.get_close_matches(word, sorted(options), n=1, cutoff=0.6)
    return match[0] if match else None


def pattern_from_dict(data: Any, source: str | None = None, *, check: bool = True) -> CreasePattern:
    """Build a pattern from parsed YAML; raise PatternError naming every problem.

    check: also run the geometric validation (crossings, regions, panels).
    """
    r = _Reader()
    top = r.mapping(data, "pattern", _TOP_KEYS, required={"key_points", "lines", "panels"})
    if "format" in top and top["format"] != FORMAT:
        r.fail("format", f"expected '{FORMAT}', got {top['format']!r}")
    name = r.text(top.get("name", "pattern"), "name")
    # refused before any per-item work: the geometry checks grow faster than linearly
    for key, limit in (("key_points", MAX_KEY_POINTS), ("lines", MAX_LINES)):
        if isinstance(top.get(key), list):
            check_count(len(top[key]), limit, key.replace("_", " "), key, source)

    key_points = []
    for i, raw in enumerate(r.sequence(top.get("key_points"), "key_points")):
        r.about_nothing()
        where = f"key_points[{i}]"
        kp = r.mapping(raw, where, _KEY_POINT_KEYS, required={"name", "x", "y"})
        if not kp:
            continue
        kp_name = r.text(kp.get("name"), f"{where}.name")
        where = f"key point '{kp_name}'" if kp_name else where
        r.about("key_point", kp_name)
        x = r.number(kp.get("x"), f"{where}.x", length=True)
        y = r.number(kp.get("y"), f"{where}.y", length=True)
        z = r.number(kp.get("z", 0.0), f"{where}.z", length=True)
        position = (x, y, z)
        if "position" in kp:
            position = r.vector(kp["position"], f"{where}.position", 3, length=True)
        axes_raw = kp.get("axes", [])
        axes: list[str] = []
        if isinstance(axes_raw, str):
            axes_raw = list(axes_raw)
        for j, a in enumerate(r.sequence(axes_raw, f"{where}.axes")):
            a = r.text(a, f"{where}.axes[{j}]", AXES)
            if a in axes:
                r.fail(f"{where}.axes", f"axis '{a}' listed twice")
            axes.append(a)
        mass = None
        if kp.get("mass") is not None:
            mass = r.number(kp["mass"], f"{where}.mass", positive=True)
        limits = []
        raw_limits = kp.get("limits") or {}
        if not isinstance(raw_limits, Mapping):
            r.fail(f"{where}.limits", "expected a mapping of axis to [lower, upper] travel in metres")
            raw_limits = {}
        for a, bounds in raw_limits.items():
            if a not in axes:
                r.fail(f"{where}.limits", f"limits axis '{a}', which is not among its axes {axes}")
                continue
            lo_hi = r.vector(bounds, f"{where}.limits.{a}", 2, length=True)
            if not lo_hi[0] <= 0.0 <= lo_hi[1] or lo_hi[0] >= lo_hi[1]:
                r.fail(f"{where}.limits.{a}", f"[{lo_hi[0]}, {lo_hi[1]}] must be increasing and contain 0 (the start)")
            limits.append((a, lo_hi[0], lo_hi[1]))
        key_points.append(KeyPoint(kp_name, (x, y), position, tuple(a for a in AXES if a in axes), mass,
                                   tuple(sorted(limits))))

    lines = []
    r.about_nothing()
    for i, raw in enumerate(r.sequence(top.get("lines"), "lines")):
        r.about("line", i)
        where = f"lines[{i}]"
        ln = r.mapping(raw, where, _LINE_KEYS, required={"from", "to", "kind"})
        if not ln:
            continue
        kind = r.text(ln.get("kind"), f"{where}.kind", ("crease", "boundary"))
        assignment = "unassigned"
        if "assignment" in ln:
            assignment = r.text(ln["assignment"], f"{where}.assignment", ("mountain", "valley", "unassigned"))
            if kind == "boundary":
                r.fail(where, "a boundary line takes no assignment (only creases fold)")
        mechanics: dict[str, float | None] = {}
        for key, field_name, kw in (("stiffness", "stiffness", dict(non_negative=True)),
                                    ("damping", "damping", dict(non_negative=True)),
                                    ("rest_angle_deg", "rest_angle", {}), ("target_angle_deg", "target_angle", {})):
            if ln.get(key) is None:
                continue
            if kind == "boundary":
                r.fail(where, f"a boundary line takes no '{key}' (only creases fold)")
                continue
            value = r.number(ln[key], f"{where}.{key}", **kw)
            if key.endswith("_deg"):
                if not -180.0 <= value <= 180.0:
                    r.fail(f"{where}.{key}", f"fold angles lie in [-180, 180] deg, got {value}")
                value = math.radians(value)
            mechanics[field_name] = value
        lines.append(Line(r.text(ln.get("from"), f"{where}.from"), r.text(ln.get("to"), f"{where}.to"),
                          kind, assignment, **mechanics))  # type: ignore[arg-type]

    panels = []
    r.about_nothing()
    for i, raw in enumerate(r.sequence(top.get("panels"), "panels")):
        r.about_nothing()
        where = f"panels[{i}]"
        pn = r.mapping(raw, where, _PANEL_KEYS, required={"name"})
        if not pn:
            continue
        p_name = r.text(pn.get("name"), f"{where}.name")
        r.about("panel", p_name)
        seed = None
        members = None
        if ("seed" in pn) == ("key_points" in pn):
            r.fail(f"panel '{p_name}'", "give exactly one of 'seed' (a point inside the region) or 'key_points'")
        if "seed" in pn:
            seed = r.vector(pn["seed"], f"panel '{p_name}'.seed", 2, length=True)
        if "key_points" in pn:
            members = tuple(r.text(k, f"panel '{p_name}'.key_points[{j}]")
                            for j, k in enumerate(r.sequence(pn["key_points"], f"panel '{p_name}'.key_points")))
        panels.append(PanelSpec(p_name, seed, members))  # type: ignore[arg-type]
    r.about_nothing()

    mat = r.mapping(top.get("material", {}), "material", _MATERIAL_INPUT_KEYS)
    crease_section = top.get("creases", {})
    if "calibrated" in mat:
        # a calibrated file (origami calibrate) gives the material and creases sections; the
        # pattern's own keys still win
        mat = dict(mat)
        calibrated = _calibrated_sections(r, mat.pop("calibrated"), source)
        if calibrated is not None and isinstance(crease_section, dict):
            mat = {**calibrated[0], **mat}
            crease_section = {**calibrated[1], **crease_section}
    base_material, base_creases = Material(), CreaseDefaults()
    if "preset" in mat:
        from .materials import PRESETS

        preset_name = r.text(mat["preset"], "material.preset", tuple(sorted(PRESETS)))
        if preset_name in PRESETS:
            base_material, base_creases = PRESETS[preset_name].material, PRESETS[preset_name].creases
    material = Material(
        areal_density=r.number(mat.get("areal_density"), "material.areal_density", positive=True,
                               default=base_material.areal_density),
        young=r.number(mat.get("young"), "material.young", positive=True, default=base_material.young),
        poisson=r.number(mat.get("poisson"), "material.poisson", non_negative=True,
                         default=base_material.poisson),
        thickness=r.number(mat.get("thickness"), "material.thickness", positive=True, length=True,
                           default=base_material.thickness),
        loss_factor=r.number(mat.get("loss_factor"), "material.loss_factor", non_negative=True,
                             default=base_material.loss_factor),
    )
    cr = r.mapping(crease_section, "creases", _CREASE_KEYS)
    creases = CreaseDefaults(
        stiffness=r.number(cr.get("stiffness"), "creases.stiffness", non_negative=True,
                           default=base_creases.stiffness),
        damping=r.number(cr.get("damping"), "creases.damping", non_negative=True, default=base_creases.damping),
        rest_angle=(math.radians(r.number(cr["rest_angle_deg"], "creases.rest_angle_deg"))
                    if cr.get("rest_angle_deg") is not None else base_creases.rest_angle),
        elastic_limit=(math.radians(r.number(cr["elastic_limit_deg"], "creases.elastic_limit_deg", non_negative=True))
                       if cr.get("elastic_limit_deg") is not None else base_creases.elastic_limit),
    )
    if material.poisson >= 0.5:
        r.fail("material.poisson", f"must be below 0.5, got {material.poisson}")

    actuators = []
    for i, raw in enumerate(r.sequence(top.get("actuators"), "actuators")):
        r.about_nothing()
        where = f"actuators[{i}]"
        ac = r.mapping(raw, where, _ACTUATOR_KEYS, required={"name", "key_point", "axis", "range"})
        if not ac:
            continue
        a_name = r.text(ac.get("name"), f"{where}.name")
        where = f"actuator '{a_name}'"
        r.about("actuator", a_name)
        lo_hi = r.vector(ac.get("range"), f"{where}.range", 2, length=True)
        if lo_hi[0] >= lo_hi[1]:
            r.fail(f"{where}.range", f"lower limit {lo_hi[0]} must be below upper limit {lo_hi[1]}")
        actuators.append(Actuator(
            a_name, r.text(ac.get("key_point"), f"{where}.key_point"),
            r.text(ac.get("axis"), f"{where}.axis", AXES),  # type: ignore[arg-type]
            (lo_hi[0], lo_hi[1]),
            kp=r.number(ac.get("kp"), f"{where}.kp", positive=True, default=Actuator.kp),
            kv=r.number(ac.get("kv"), f"{where}.kv", non_negative=True, default=Actuator.kv),
            force_limit=r.number(ac.get("force_limit"), f"{where}.force_limit", non_negative=True, default=0.0),
        ))

    motors = []
    r.about_nothing()
    for i, raw in enumerate(r.sequence(top.get("motors"), "motors")):
        r.about_nothing()
        where = f"motors[{i}]"
        mo = r.mapping(raw, where, _MOTOR_KEYS, required={"name", "pivot", "axis", "carries", "range_deg"})
        if not mo:
            continue
        m_name = r.text(mo.get("name"), f"{where}.name")
        where = f"motor '{m_name}'"
        r.about("motor", m_name)
        axis = r.vector(mo.get("axis"), f"{where}.axis", 3)
        norm = math.sqrt(sum(a * a for a in axis))
        if norm < ZERO_VECTOR:
            r.fail(f"{where}.axis", "axis must be a non-zero vector")
            norm = 1.0
        lo_hi = r.vector(mo.get("range_deg"), f"{where}.range_deg", 2)
        if lo_hi[0] >= lo_hi[1]:
            r.fail(f"{where}.range_deg", f"lower limit {lo_hi[0]} must be below upper limit {lo_hi[1]}")
        carries = tuple(r.text(k, f"{where}.carries[{j}]")
                        for j, k in enumerate(r.sequence(mo.get("carries"), f"{where}.carries")))
        if not carries:
            r.fail(f"{where}.carries", "a motor must carry at least one key point")
        motors.append(Motor(
            m_name, r.vector(mo.get("pivot"), f"{where}.pivot", 3, length=True),  # type: ignore[arg-type]
            tuple(a / norm for a in axis), carries,  # type: ignore[arg-type]
            (math.radians(lo_hi[0]), math.radians(lo_hi[1])),
            kp=r.number(mo.get("kp"), f"{where}.kp", positive=True, default=Motor.kp),
            kv=r.number(mo.get("kv"), f"{where}.kv", non_negative=True, default=Motor.kv),
            horn_mass=r.number(mo.get("horn_mass"), f"{where}.horn_mass", positive=True, default=Motor.horn_mass),
            armature=r.number(mo.get("armature"), f"{where}.armature", non_negative=True, default=Motor.armature),
            force_limit=r.number(mo.get("force_limit"), f"{where}.force_limit", non_negative=True, default=0.0),
            # the model name is checked by validate_pattern, so a pattern built in code gets the same message
            model=r.text(mo.get("model", Motor.model), f"{where}.model"),
            # absent: the default itself, not its round trip through degrees
            profile_velocity=Motor.profile_velocity if mo.get("profile_velocity_deg_s") is None else math.radians(
                r.number(mo.get("profile_velocity_deg_s"), f"{where}.profile_velocity_deg_s", non_negative=True)),
            profile_acceleration=math.radians(r.number(mo.get("profile_acceleration_deg_s2"),
                                                       f"{where}.profile_acceleration_deg_s2", non_negative=True,
                                                       default=0.0)),
        ))

    objects = []
    r.about_nothing()
    for i, raw in enumerate(r.sequence(top.get("objects"), "objects")):
        r.about_nothing()
        where = f"objects[{i}]"
        ob = r.mapping(raw, where, _OBJECT_KEYS, required={"name", "shape", "size", "mass", "position"})
        if not ob:
            continue
        o_name = r.text(ob.get("name"), f"{where}.name")
        where = f"object '{o_name}'"
        r.about("object", o_name)
        shape = r.text(ob.get("shape"), f"{where}.shape", ("sphere", "box"))
        size = r.vector(ob.get("size"), f"{where}.size", 1 if shape == "sphere" else 3, length=True, positive=True)
        quat = (1.0, 0.0, 0.0, 0.0)
        if "quaternion" in ob:
            quat = r.vector(ob["quaternion"], f"{where}.quaternion", 4)
        free = ob.get("free", True)
        if not isinstance(free, bool):
            r.fail(f"{where}.free", f"expected true or false, got {free!r}")
            free = True
        objects.append(SceneObject(
            o_name, shape, size, r.number(ob.get("mass"), f"{where}.mass", positive=True),  # type: ignore[arg-type]
            r.vector(ob.get("position"), f"{where}.position", 3, length=True),  # type: ignore[arg-type]
            quat,  # type: ignore[arg-type]
            friction=r.number(ob.get("friction"), f"{where}.friction", non_negative=True, default=0.8),
            free=free,
        ))

    r.about_nothing()
    merge = []
    for i, group in enumerate(r.sequence(top.get("merge"), "merge")):
        names = tuple(r.text(k, f"merge[{i}][{j}]") for j, k in enumerate(r.sequence(group, f"merge[{i}]")))
        if len(names) < 2:
            r.fail(f"merge[{i}]", "a merge group needs at least two key points")
        merge.append(names)

    motor_names = {m.name for m in motors}
    profile = []
    previous_t = -math.inf
    for i, raw in enumerate(r.sequence(top.get("profile"), "profile")):
        where = f"profile[{i}]"
        kf = r.mapping(raw, where, _KEYFRAME_KEYS, required={"t", "targets"})
        if not kf:
            continue
        t = r.number(kf.get("t"), f"{where}.t", non_negative=True)
        if t <= previous_t:
            r.fail(f"{where}.t", f"keyframe times must increase ({t} after {previous_t})")
        previous_t = t
        targets = {}
        raw_targets = kf.get("targets") or {}
        if not isinstance(raw_targets, Mapping):
            r.fail(f"{where}.targets", "expected a mapping of actuator or motor name to target")
            raw_targets = {}
        for key, value in raw_targets.items():
            v = r.number(value, f"{where}.targets.{key}")
            # motors take degrees in the file, radians inside
            targets[str(key)] = math.radians(v) if key in motor_names else v
        profile.append(Keyframe(t, targets))

    tk = r.mapping(top.get("task", {}), "task", _TASK_KEYS)
    task = Task(
        kind=r.text(tk.get("kind", "none"), "task.kind", tuple(TASK_KINDS)),
        object=r.text(tk["object"], "task.object") if tk.get("object") is not None else None,
        seconds=r.number(tk.get("seconds"), "task.seconds", positive=True, default=Task.seconds),
        settled_start=r.flag(tk.get("settled_start"), "task.settled_start", default=Task.settled_start),
    )

    ef = r.mapping(top.get("effects", {}), "effects", _EFFECT_KEYS)
    contacts = None
    if "contacts" in ef:
        contacts = frozenset(r.text(c, f"effects.contacts[{j}]", CONTACT_PAIRS)
                             for j, c in enumerate(r.sequence(ef["contacts"], "effects.contacts")))
    flags = {}
    for key in EFFECT_FLAGS:
        value = ef.get(key, True)
        if not isinstance(value, bool):
            r.fail(f"effects.{key}", f"expected true or false, got {value!r}")
            value = True
        flags[key] = value
    effects = Effects(contacts, **flags)

    simulation = read_simulation(top.get("simulation"), r.fail)
    ground = ground_height(simulation)
    for obj in objects:
        lowest = obj.position[2] - _half_height(obj.shape, obj.size, obj.quaternion)
        if lowest < ground - 1e-9:
            r.fail(f"object '{obj.name}'.position", f"starts below the ground: its lowest point is at z = "
                                                    f"{lowest:.4g} m, the ground at z = {ground:.4g} m")
    metadata = top.get("metadata", {}) or {}
    if not isinstance(metadata, Mapping):
        r.fail("metadata", "expected a mapping")
        metadata = {}

    if r.problems:
        raise PatternError(r.problems, source)
    pattern = CreasePattern(
        name=name, key_points=tuple(key_points), lines=tuple(lines), panels=tuple(panels),
        material=material, creases=creases, actuators=tuple(actuators), motors=tuple(motors), objects=tuple(objects),
        merge=tuple(merge), profile=tuple(profile), task=task, effects=effects, simulation=dict(simulation),
        metadata=dict(metadata),
    )
    if check:
        try:
            validate_pattern(pattern)
        except PatternError as error:
            raise error.with_source(source) if source else error
    return pattern


def _half_height(shape: str, size: tuple[float, ...], quaternion: tuple[float, ...]) -> float:
    """How far an object reaches below its centre: the radius, or the rotated box's half extent in z."""
    if shape == "sphere":
        return size[0]
    w, x, y, z = quaternion
    norm = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    # the last row of the rotation matrix: how each box axis projects onto world z
    row = (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
    return sum(abs(r) * h for r, h in zip(row, size))


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with nesting bounded while composing (its composer recurses once per level)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        if self._depth > MAX_NESTING_DEPTH:
            mark = self.peek_event().start_mark
            raise _LimitExceeded(f"line {mark.line + 1}, column {mark.column + 1}",
                                 f"nesting deeper than {MAX_NESTING_DEPTH} levels")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_yaml_int(self, node: Any) -> int:
        # Python refuses to parse integers of over 4,300 digits (ValueError); no number needs even 400
        digits = sum(c.isdigit() for c in node.value)
        if digits > 400:
            raise _LimitExceeded(f"line {node.start_mark.line + 1}, column {node.start_mark.column + 1}",
                                 f"an integer of {digits} digits is beyond the range of a number")
        return super().construct_yaml_int(node)


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)


class _LimitExceeded(Exception):
    """A bound of ``limits`` exceeded while parsing: where (line, column) and what."""

    def __init__(self, where: str, what: str) -> None:
        super().__init__(what)
        self.where, self.what = where, what


def _check_expansion(root: Any) -> None:
    """Refuse aliases that expand the document by more than MAX_ALIAS_EXPANSION nodes or past the depth limit.

    Aliases are allowed (yaml.safe_dump itself writes them for shared objects), but an alias is a copy for
    everything downstream (JSON export, comparisons, the GUI), so the expanded tree is what is bounded:
    nine levels of nine aliases in 1.3 KB expand to 387 million nodes. Sizes and depths are memoized per
    node, so this costs one pass over the nodes as written.
    """
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    open_nodes: set[int] = set()

    def visit(node: Any) -> None:
        key = id(node)
        if key in size:
            return
        if key in open_nodes:
            mark = node.start_mark
            raise _LimitExceeded(f"line {mark.line + 1}, column {mark.column + 1}",
                                 "a recursive alias (a node that contains itself)")
        open_nodes.add(key)
        if isinstance(node, yaml.MappingNode):
            children = [part for pair in node.value for part in pair]
        elif isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        else:
            children = []
        for child in children:
            visit(child)
        open_nodes.discard(key)
        size[key] = 1 + sum(size[id(c)] for c in children)
        depth[key] = 1 + max((depth[id(c)] for c in children), default=0)
        # checked per node, so the first node past a limit stops the count
        if size[key] - len(size) > MAX_ALIAS_EXPANSION:
            raise _LimitExceeded("file", f"aliases expand the file by over {MAX_ALIAS_EXPANSION:,} nodes "
                                         "(an alias bomb?)")
        if depth[key] > MAX_NESTING_DEPTH:
            raise _LimitExceeded("file", f"aliases nest it deeper than {MAX_NESTING_DEPTH} levels")

    if root is not None:
        visit(root)


def parse_yaml(text: str, source: str | None = None) -> Any:
    """Parsed YAML, bounded in nesting, alias expansion and integer size; a PatternError with the place if not."""
    try:
        # the reader checks the characters when it is made: that can raise too
        loader = _BoundedLoader(text)
    except yaml.YAMLError as error:
        raise _yaml_problem(error, text, source) from None
    try:
        root = loader.get_single_node()
        _check_expansion(root)
        return loader.construct_document(root) if root is not None else None
    except _LimitExceeded as error:
        raise PatternError(Problem(error.where, error.what), source) from None
    except yaml.YAMLError as error:
        raise _yaml_problem(error, text, source) from None
    finally:
        loader.dispose()


def _yaml_problem(error: yaml.YAMLError, text: str, source: str | None) -> PatternError:
    """A PyYAML error as one line with its place (its own message spans lines)."""
    if isinstance(error, yaml.reader.ReaderError):
        at = min(error.position, len(text))
        line = text.count("\n", 0, at) + 1
        where = f"line {line}, column {at - (text.rfind(chr(10), 0, at) + 1) + 1}"
        what = f"character #x{error.character:04x} is not allowed in YAML" if isinstance(error.character, int) \
            else str(error.reason)
        return PatternError(Problem(where, f"not valid YAML: {what}"), source)
    mark = getattr(error, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "file"
    what = " ".join(str(getattr(error, "problem", None) or error).split())
    return PatternError(Problem(where, f"not valid YAML: {what}"), source)


# a calibrated file is a few hundred bytes; anything far larger is not one
MAX_CALIBRATED_BYTES = 1 << 16


def _calibrated_sections(r: "_Reader", value: Any, source: str | None) -> tuple[dict, dict] | None:
    """The ``material`` and ``creases`` sections of the calibrated file ``value`` names (a path,
    relative to the pattern file's folder when the pattern came from a file), or None after a
    one-line problem at ``material.calibrated``."""
    where = "material.calibrated"
    if not isinstance(value, str) or not value.strip():
        r.fail(where, f"expected the path of a calibrated file (origami calibrate's calibrated.yaml), got {value!r}")
        return None
    path = Path(value).expanduser()
    if not path.is_absolute() and source:
        path = Path(source).parent / path
    try:
        with open(path, "rb") as handle:
            text = handle.read(MAX_CALIBRATED_BYTES + 1)
        if len(text) > MAX_CALIBRATED_BYTES:
            r.fail(where, f"{path} is larger than a calibrated file ({MAX_CALIBRATED_BYTES} bytes)")
            return None
        data = yaml.safe_load(text.decode("utf-8"))
    except OSError as error:
        r.fail(where, f"cannot read {path}: {error.strerror or type(error).__name__}")
        return None
    except (UnicodeDecodeError, yaml.YAMLError):  # its text is not echoed: the path could name any file
        r.fail(where, f"cannot read {path}: not a YAML file")
        return None
    sections = (data.get("material"), data.get("creases")) if isinstance(data, dict) else (None, None)
    if not all(isinstance(section, dict) for section in sections):
        r.fail(where, f"{path} has no `material` and `creases` sections (write it with origami calibrate)")
        return None
    if "calibrated" in sections[0]:
        r.fail(where, f"{path} names another calibrated file; a calibrated file holds its values")
        return None
    return sections  # type: ignore[return-value]


def load_pattern(path: str | Path, *, check: bool = True) -> CreasePattern:
    """Read a pattern file (YAML here; FOLD and SVG through ``pattern.formats`` when present)."""
    path = Path(path)
    data = parse_yaml(read_pattern_text(path, MAX_YAML_BYTES), str(path))
    return pattern_from_dict(data, str(path), check=check)


def _round(x: float) -> float | int:
    """A number for the file that reads back as exactly the same float (lossless).

    YAML writes a float's shortest round-trip form, so a value typed as 0.1 is written 0.1; a computed
    0.1 + 0.2 stays 0.30000000000000004 rather than being rounded into a different pattern. Integers
    stay integers.
    """
    if isinstance(x, int) and not isinstance(x, bool) and abs(x) < 1e6:
        return int(x)
    return float(x)


def _degrees(radians: float) -> float:
    """Degrees for the file that ``math.radians`` turns back into exactly ``radians``, written short.

    Tries the shortest decimal forms of the angle in degrees first (30.0, not 29.999999999999996), then
    the floats next to it; falls back to ``math.degrees`` when no degree value maps back exactly.
    """
    radians = float(radians)
    degrees = math.degrees(radians)
    for digits in range(1, 18):
        candidate = float(f"{degrees:.{digits}g}")
        if math.radians(candidate) == radians:
            return candidate
    below = above = degrees
    for _ in range(16):
        below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
        for candidate in (below, above):
            if math.radians(candidate) == radians:
                return candidate
    return degrees


def pattern_to_dict(pattern: CreasePattern) -> dict:
    """The inverse of ``pattern_from_dict``: loading the result gives an equal pattern."""
    out: dict[str, Any] = {"format": FORMAT, "name": pattern.name}
    if pattern.metadata:
        out["metadata"] = dict(pattern.metadata)
    kps = []
    for kp in pattern.key_points:
        entry: dict[str, Any] = {"name": kp.name, "x": _round(kp.flat[0]), "y": _round(kp.flat[1])}
        if kp.position[:2] == kp.flat:
            if kp.position[2] != 0.0:
                entry["z"] = _round(kp.position[2])
        else:
            entry["position"] = [_round(v) for v in kp.position]
        entry["axes"] = list(kp.axes)
        if kp.mass is not None:
            entry["mass"] = _round(kp.mass)
        if kp.limits:
            entry["limits"] = {a: [_round(lo), _round(hi)] for a, lo, hi in kp.limits}
        kps.append(entry)
    out["key_points"] = kps
    lines = []
    for ln in pattern.lines:
        entry = {"from": ln.start, "to": ln.end, "kind": ln.kind}
        if ln.kind == "crease":
            entry["assignment"] = ln.assignment
            for key, value in (("stiffness", ln.stiffness), ("damping", ln.damping)):
                if value is not None:
                    entry[key] = _round(value)
            for key, value in (("rest_angle_deg", ln.rest_angle), ("target_angle_deg", ln.target_angle)):
                if value is not None:
                    entry[key] = _degrees(value)
        lines.append(entry)
    out["lines"] = lines
    panels = []
    for p in pattern.panels:
        entry = {"name": p.name}
        if p.seed is not None:
            entry["seed"] = [_round(v) for v in p.seed]
        else:
            entry["key_points"] = list(p.key_points or ())
        panels.append(entry)
    out["panels"] = panels
    if pattern.material != Material():
        out["material"] = {k: _round(getattr(pattern.material, k)) for k in sorted(_MATERIAL_KEYS)}
    if pattern.creases != CreaseDefaults():
        out["creases"] = {"stiffness": _round(pattern.creases.stiffness), "damping": _round(pattern.creases.damping)}
        if pattern.creases.rest_angle is not None:
            out["creases"]["rest_angle_deg"] = _degrees(pattern.creases.rest_angle)
        if pattern.creases.elastic_limit is not None:
            out["creases"]["elastic_limit_deg"] = _degrees(pattern.creases.elastic_limit)
    if pattern.actuators:
        out["actuators"] = [
            {"name": a.name, "key_point": a.key_point, "axis": a.axis, "range": [_round(v) for v in a.ctrl_range],
             "kp": _round(a.kp), "kv": _round(a.kv), "force_limit": _round(a.force_limit)}
            for a in pattern.actuators
        ]
    if pattern.motors:
        out["motors"] = [
            {"name": m.name, "pivot": [_round(v) for v in m.pivot], "axis": [_round(v) for v in m.axis],
             "carries": list(m.carries), "range_deg": [_degrees(v) for v in m.ctrl_range],
             "kp": _round(m.kp), "kv": _round(m.kv), "horn_mass": _round(m.horn_mass),
             "armature": _round(m.armature), "force_limit": _round(m.force_limit), "model": m.model,
             "profile_velocity_deg_s": _degrees(m.profile_velocity),
             "profile_acceleration_deg_s2": _degrees(m.profile_acceleration)}
            for m in pattern.motors
        ]
    if pattern.objects:
        out["objects"] = [
            {"name": o.name, "shape": o.shape, "size": [_round(v) for v in o.size], "mass": _round(o.mass),
             "position": [_round(v) for v in o.position], "quaternion": [_round(v) for v in o.quaternion],
             "friction": _round(o.friction), "free": o.free}
            for o in pattern.objects
        ]
    if pattern.merge:
        out["merge"] = [list(g) for g in pattern.merge]
    if pattern.profile:
        motor_names = {m.name for m in pattern.motors}
        out["profile"] = [
            {"t": _round(k.time),
             "targets": {n: _degrees(v) if n in motor_names else _round(v) for n, v in k.targets.items()}}
            for k in pattern.profile
        ]
    if pattern.task != Task():
        task: dict[str, Any] = {"kind": pattern.task.kind, "seconds": _round(pattern.task.seconds)}
        if pattern.task.object:
            task["object"] = pattern.task.object
        if pattern.task.settled_start:
            task["settled_start"] = True
        out["task"] = task
    if pattern.effects != Effects():
        eff: dict[str, Any] = {}
        if pattern.effects.contacts is not None:
            eff["contacts"] = [c for c in CONTACT_PAIRS if c in pattern.effects.contacts]
        for key in EFFECT_FLAGS:
            if not getattr(pattern.effects, key):
                eff[key] = False
        out["effects"] = eff
    if pattern.simulation:
        out["simulation"] = dict(pattern.simulation)
    return out


def dump_pattern(pattern: CreasePattern) -> str:
    return yaml.safe_dump(pattern_to_dict(pattern), sort_keys=False, default_flow_style=None, width=100)


def save_pattern(pattern: CreasePattern, path: str | Path) -> None:
    Path(path).write_text(dump_pattern(pattern))


