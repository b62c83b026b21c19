"""A compiled mechanism with named read-outs: step it, command it, measure it (no ROS)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..mesh.triangulate import Refinement
from ..model import names
from ..model.compile import compile_built
from ..model.mjcf import BuiltModel, build_model
from ..model.presets import resolve
from ..model.settings import SimSettings
from ..motors.dynamixel import (
    IDEAL_MODEL, RAD_S_PER_VELOCITY_UNIT, ProfileSet, keyframe_goal_writes, model_named,
    rad_s_to_profile_velocity,
)
from ..pattern.errors import PatternError, Problem
from ..pattern.panels import Panel
from ..pattern.types import FOLD_CONTROL, CreasePattern
from . import chunks
from .creases import CreaseForces, crease_table
from .kernels import deepest_contact, pwm_into
from .profile import ProfileTrack


# A settled start: total kinetic energy below 1 uJ (a 1 g sphere at 4.5 cm/s, a 10 g sheet at
# 1.4 cm/s) held for 50 ms, so a bounce passing through rest does not count; at most 1 s of
# settling (the catapult's sheet settles within 0.1 s; a sphere still moving after 1 s is rolling
# away), after which the start is reported as unsettled rather than waited for.
SETTLED_KINETIC_ENERGY_J = 1e-6
SETTLED_HOLD_S = 0.05
SETTLE_MAX_S = 1.0
# A contact closer than this (m) counts as touching; MuJoCo reports contacts slightly before they close.
TOUCHING_M = 1e-4


@dataclass(frozen=True)
class Settling:
    """How the start pose settled: seconds of settling simulated, whether it came to rest
    (kinetic energy under SETTLED_KINETIC_ENERGY_J for SETTLED_HOLD_S), the kinetic energy (J)
    it ended with, and whether an object fell to the ground (which ends the settling)."""

    seconds: float
    settled: bool
    kinetic_energy_j: float
    fell_to_ground: bool = False

    def describe(self) -> str:
        """One line: how the start settled."""
        if self.settled:
            return f"at rest after {self.seconds:.3f} s, kinetic energy {1e6 * self.kinetic_energy_j:.3g} uJ"
        if self.fell_to_ground:
            return f"NOT at rest: an object fell to the ground {self.seconds:.3f} s into settling"
        return f"NOT at rest after {self.seconds:.3f} s, kinetic energy {1e6 * self.kinetic_energy_j:.3g} uJ"


@dataclass(frozen=True)
class ControlInfo:
    """One commanded joint, in joint_states order.

    name: the pattern's actuator or motor name. joint: the MuJoCo joint it drives.
    kind: ``slide`` (metres) or ``motor`` (radians). ctrl_range: (2,) in those units.
    """

    name: str
    joint: str
    kind: str
    ctrl_range: tuple[float, float]


class Simulation:
    """One MjModel/MjData pair for a pattern.

    Commands (``set_targets``) and read-outs (``joint_positions``) follow ``controls`` order:
    the pattern's actuators, then its motors.

    The pattern's profile (its controls' keyframes and the ``fold`` schedule of its creases) plays
    only where asked (``apply_profile``, ``step(follow_profile=True)``), at profile time
    ``time - profile_start_s``: ``reset`` starts it at t = 0, a live node moves the start to when
    ``run_profile`` was called. Otherwise every target, the fold fraction included, holds its value.

    Dynamixel motors (every motor whose model is not ``ideal``) move as the hardware does: a new
    target is a Goal Position write, starting the firmware's profile (``motors.dynamixel.Profile``)
    from the present desired angle at the motor's ``profile_velocity``; the profile's keyframes become
    goal writes at the Profile Velocity of each segment (``keyframe_goal_writes``). Each step the
    firmware's P controller turns the desired angle into the PWM duty that is the motor's ctrl, and the
    MuJoCo actuator applies the DC motor's torque-speed line (``model.mjcf``).
    """

    def __init__(self, built: BuiltModel, *, settle: bool = True):
        """settle: settle the start now if the task asks for a settled start (False: the caller may
        call ``settle`` itself, e.g. to time it apart from the build)."""
        self.built = built
        self.pattern = built.pattern
        try:
            self.model = compile_built(built)
        except ValueError as error:
            raise PatternError(Problem(f"pattern '{built.pattern.name}'", f"MuJoCo refused the model: {error}"))
        self.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        self.data = mujoco.MjData(self.model)
        controls = []
        for act in self.pattern.actuators:
            joint_id = self.model.actuator_trnid[self.model.actuator(names.actuator(act.name)).id, 0]
            joint = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint_id)
            controls.append(ControlInfo(act.name, joint, "slide", act.ctrl_range))
        for motor in self.pattern.motors:
            controls.append(ControlInfo(motor.name, names.motor(motor.name), "motor", motor.ctrl_range))
        self.controls: tuple[ControlInfo, ...] = tuple(controls)
        self._actuator_ids = np.array(
            [self.model.actuator(names.actuator(c.name) if c.kind == "slide" else names.motor(c.name)).id
             for c in controls], dtype=int)
        self._qpos_adr = np.array([self.model.jnt_qposadr[self.model.joint(c.joint).id] for c in controls], dtype=int)
        self._dof_adr = np.array([self.model.jnt_dofadr[self.model.joint(c.joint).id] for c in controls], dtype=int)
        self._home = np.array([self.data.qpos[a] for a in self._qpos_adr])
        self.track = ProfileTrack.from_pattern(self.pattern)
        self._fold_scheduled = FOLD_CONTROL in self.track.tracks
        self._init_motors()
        self._profile_start_s = 0.0     # sim s at which the profile's keyframe time 0 falls
        self.fold_target = 0.0          # fold fraction the creases' rest angles follow (0 flat, 1 folded)
        self._edge_rest = None
        # the ground plane's height, m, and the farthest any contact is made, m (could_touch_ground)
        self._ground_z = float(self.model.geom_pos[self.model.geom(names.GROUND).id, 2])
        self._contact_margin = float(self.model.geom_margin.max(initial=0.0))
        # (nq,) pose that reset() starts from instead of the flat one (qpos0 is MuJoCo's reference
        # configuration, so moving it would move the reference, not the sheet)
        self.start_qpos: np.ndarray | None = None
        self.reset()
        table = crease_table(built)
        self.creases: CreaseForces | None = CreaseForces(built, self.model, self.data, table) \
            if table.active or (self._fold_scheduled and len(table.line)) else None
        # step in chunks inside MuJoCo where this MuJoCo allows it (``sim.chunks``; False: a Python
        # call per step, the reference the chunks are tested against)
        self.chunked = chunks.available()
        self._stepper: chunks.ChunkStepper | None = None
        self.settling: Settling | None = None
        if settle and self.pattern.task.settled_start:
            self.settle()

    @classmethod
    def from_pattern(cls, pattern: CreasePattern, settings: SimSettings | None = None,
                     refinement: Refinement | None = None, panels: tuple[Panel, ...] | None = None
                     ) -> "Simulation":
        """Build ``pattern`` (see ``build_model``; panels: what ``validate_pattern`` returned, if at hand)."""
        return cls(build_model(pattern, settings, refinement, panels=panels))

    @classmethod
    def from_preset(cls, pattern: CreasePattern, preset: str | None) -> "Simulation":
        """Build with a named accuracy preset (None: the pattern file's choice, else ``default``)."""
        chosen = resolve(pattern, preset)
        return cls.from_pattern(pattern, chosen.settings, chosen.refinement)

    def _init_motors(self) -> None:
        """Index the Dynamixel motors (``_dxl``, into controls) apart from the controls whose ctrl is
        their target (``_direct``: slides and ideal motors), and turn the profile's motor keyframes
        into goal writes (time s, motor j, goal rad, Profile Velocity rad/s), in time order."""
        by_name = {m.name: m for m in self.pattern.motors}
        motors = [by_name.get(c.name) if c.kind == "motor" else None for c in self.controls]
        dxl = [i for i, m in enumerate(motors) if m is not None and m.model != IDEAL_MODEL]
        self._dxl = np.array(dxl, dtype=int)
        self._direct = np.array([i for i in range(len(self.controls)) if i not in dxl], dtype=int)
        self._direct_names = tuple(self.controls[i].name for i in self._direct)
        self._direct_act = self._actuator_ids[self._direct]
        self._dxl_act = self._actuator_ids[self._dxl]
        self._dxl_qpos = self._qpos_adr[self._dxl]
        self._dxl_home = self._home[self._dxl]
        self._dxl_gain = np.array([model_named(motors[i].model).duty_per_rad for i in dxl])
        self._dxl_accel = np.array([motors[i].profile_acceleration for i in dxl])
        # a command is written at the motor's profile_velocity as the bus would write it: in whole units
        self._dxl_command_speed = np.array([rad_s_to_profile_velocity(motors[i].profile_velocity) *
                                            RAD_S_PER_VELOCITY_UNIT for i in dxl])
        writes = []
        for j, i in enumerate(dxl):
            track = self.track.tracks.get(self.controls[i].name)
            if track is not None:
                writes += [(t, j, goal, units * RAD_S_PER_VELOCITY_UNIT)
                           for t, goal, units in keyframe_goal_writes(*track)]
        self._goal_writes = sorted(writes, key=lambda w: (w[0], w[1]))
        self._next_write = 0
        self._goals = np.zeros(len(dxl))       # the last Goal Position of each, rad from its start pose
        self.motor_profiles = ProfileSet(self._dxl_home)

    # --- state -----------------------------------------------------------------------------
    def settle(self, max_seconds: float = SETTLE_MAX_S) -> Settling:
        """Let the mounted sheet and its objects come to rest, every target held at its
        profile-start value, and make that state the start every ``reset`` returns to (at t = 0).

        The folds' pre-stress, the horns' hold and the objects' weight find their balance here,
        before anything moves, as on the bench before the motors start.
        An object that starts clear of the ground and touches it while settling has fallen off
        whatever held it: the settling stops there, unsettled, since it can no longer come to rest
        where it was placed. The settling starts from ``start_qpos`` when one is set (and clears it:
        the settled state is the start from then on), else from the pose as built.
        """
        self._settled_state = None
        self.reset()
        self.start_qpos = None
        step_s = self.model.opt.timestep
        hold_steps = max(1, int(round(SETTLED_HOLD_S / step_s)))
        ground = self.model.geom(names.GROUND).id
        objects = np.array([self.model.geom(names.object_body(o.name)).id for o in self.pattern.objects], dtype=int)
        grounded_at_start = self._objects_on_ground(ground, objects)
        # the lowest any object is (its centre less its reach of the ground); only below 0 can one
        # touch the ground, and only then are this step's contacts scanned
        near = [(int(g), self.ground_reach_z(int(g))) for g in objects]
        centres, energy, step = self.data.geom_xpos, self.data.energy, self.step
        quiet, steps, fell = 0, 0, False
        stepper = self.chunk_stepper()
        if stepper is not None:
            max_steps = 0  # the loop below runs while steps * step_s < max_seconds
            while max_steps * step_s < max_seconds:
                max_steps += 1
            steps, quiet, fell = stepper.settle(max_steps, hold_steps, SETTLED_KINETIC_ENERGY_J, objects,
                                                np.array([top for _, top in near]), ground, grounded_at_start)
        while stepper is None and steps * step_s < max_seconds and quiet < hold_steps:
            step()
            steps += 1
            quiet = quiet + 1 if energy[1] < SETTLED_KINETIC_ENERGY_J else 0
            # scalar reads: this loop runs up to 2000 times per design, beside a 40 us step
            if any(centres[g, 2] < top for g, top in near) \
                    and self._objects_on_ground(ground, objects) > grounded_at_start:
                quiet, fell = 0, True
                break
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        state[0] = 0.0  # full-physics state starts with the time; runs start from it at t = 0
        self._settled_state = state
        settling = Settling(steps * step_s, quiet >= hold_steps, float(self.data.energy[1]), fell)
        self.settling = settling
        self.reset()
        return settling

    def ground_reach_z(self, geom: int) -> float:
        """The height, m, above which geom ``geom``'s centre cannot be in contact with the ground:
        every point of it lies within its bounding radius of its centre, so it is at least z - rbound
        above the horizontal ground plane, and MuJoCo makes no contact farther than the largest geom
        margin, nor does a task count one farther than ``TOUCHING_M``."""
        return self._ground_z + float(self.model.geom_rbound[geom]) + max(TOUCHING_M, self._contact_margin)

    def could_touch_ground(self, geom: int) -> bool:
        """False when geom ``geom`` is too high to be in contact with the ground now (``ground_reach_z``),
        from this step's geometry; the rare test that scans this step's contacts follows only then."""
        return bool(self.data.geom_xpos[geom, 2] < self.ground_reach_z(geom))

    def _objects_on_ground(self, ground: int, objects: np.ndarray) -> int:
        """How many of the ``objects`` (geom ids) touch the ``ground`` geom now."""
        n = self.data.ncon
        if n == 0 or not any(self.could_touch_ground(int(g)) for g in objects):
            return 0
        pairs = np.asarray(self.data.contact.geom[:n])
        touching = np.where(pairs[:, 0] == ground, pairs[:, 1], np.where(pairs[:, 1] == ground, pairs[:, 0], -1))
        return int(np.isin(objects, touching).sum())

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        settled = getattr(self, "_settled_state", None)
        if settled is not None:
            mujoco.mj_setState(self.model, self.data, settled, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        elif self.start_qpos is not None:
            self.data.qpos[:] = self.start_qpos
        if getattr(self, "creases", None) is not None:
            self.creases.reset_tracking()
        self.profile_start_s = 0.0
        self.fold_target = float(self.track.targets_at(0.0, (FOLD_CONTROL,))[0])
        self.data.ctrl[self._direct_act] = self.track.targets_at(0.0, self._direct_names) \
            if self.track else 0.0
        # power-up: each Dynamixel holds the profile's first target, a step write (Profile Velocity 0,
        # the factory value) from wherever its horn starts
        self.motor_profiles = ProfileSet(self.data.qpos[self._dxl_qpos])
        first = self.track.targets_at(0.0, tuple(self.controls[i].name for i in self._dxl)) if self.track \
            else np.zeros(len(self._dxl))
        for j, target in enumerate(first):
            self._write_goal(j, float(target), 0.0)
        self._drive_motors()
        mujoco.mj_forward(self.model, self.data)
        if self._edge_rest is None:
            self._edge_rest = np.array(self.data.flexedge_length, copy=True)
            self._inverse_rest = 1.0 / np.maximum(self._edge_rest, 1e-12)

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def profile_start_s(self) -> float:
        """Sim s at which the profile's keyframe time 0 falls; moving it replays the motors' goal writes."""
        return self._profile_start_s

    @profile_start_s.setter
    def profile_start_s(self, value: float) -> None:
        self._profile_start_s = float(value)
        self._next_write = 0

    @property
    def control_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.controls)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """MuJoCo joint names of the controls, in joint_states order."""
        return tuple(c.joint for c in self.controls)

    # --- commands --------------------------------------------------------------------------
    def set_targets(self, targets: np.ndarray) -> None:
        """Targets (N,) in controls order: metres for slides, radians for motors.

        Raises ValueError naming the control when a target is non-finite or out of range, so a
        bad command is refused rather than clamped.
        """
        targets = np.asarray(targets, dtype=float).reshape(-1)
        if targets.shape != (len(self.controls),):
            raise ValueError(f"expected {len(self.controls)} targets ({', '.join(self.control_names)}), "
                             f"got {targets.size}")
        for value, info in zip(targets, self.controls):
            if not np.isfinite(value):
                raise ValueError(f"target for '{info.name}' is not finite ({value})")
            lo, hi = info.ctrl_range
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise ValueError(f"target {value:g} for '{info.name}' is outside its range [{lo:g}, {hi:g}]")
        self.data.ctrl[self._direct_act] = targets[self._direct]
        for j, i in enumerate(self._dxl):
            # an unchanged goal writes nothing: rewriting it would restart a non-zero Profile
            # Acceleration from rest, where the firmware carries the motion on (its velocity override)
            if targets[i] != self._goals[j]:
                self._write_goal(j, float(targets[i]), float(self._dxl_command_speed[j]))

    def targets(self) -> np.ndarray:
        """(N,) the present targets in controls order: ctrl, or a Dynamixel's last Goal Position (rad)."""
        out = np.array(self.data.ctrl[self._actuator_ids])
        out[self._dxl] = self._goals
        return out

    def _write_goal(self, j: int, goal: float, speed: float, at: float | None = None) -> None:
        """Goal Position ``goal`` (rad from the start pose) to Dynamixel ``j`` at Profile Velocity
        ``speed`` (rad/s, 0: step), written at sim time ``at`` (s; None: now): its profile starts from
        the present desired angle (the firmware's Position Trajectory; the horn's angle after a reset)."""
        self._goals[j] = goal
        t = self.time if at is None else at
        start = float(self.motor_profiles.positions(t)[j])
        self.motor_profiles.write(j, t, start, float(self._dxl_home[j] + goal), speed, float(self._dxl_accel[j]))

    def _drive_motors(self) -> None:
        """The firmware's P controller for every Dynamixel: ctrl = PWM duty from desired and present angle."""
        if self._dxl.size:
            pwm_into(self.data.ctrl, self._dxl_act, self._dxl_gain, self.motor_profiles.positions(self.data.time),
                     self.data.qpos, self._dxl_qpos)

    def apply_profile(self) -> None:
        """Set the pattern's scripted targets and fold fraction for profile time
        ``time - profile_start_s`` (s); a Dynamixel gets each goal write whose keyframe time has come,
        stamped with that time."""
        if self.track:
            at = self.data.time - self._profile_start_s
            if self._direct_names:
                self.data.ctrl[self._direct_act] = self.track.targets_at(at, self._direct_names)
            self._apply_goal_writes()
            # without a fold schedule the fold fraction is 0 throughout (reset set it)
            if self._fold_scheduled:
                self.fold_target = float(self.track.targets_at(at, (FOLD_CONTROL,))[0])

    def _apply_goal_writes(self) -> None:
        """The goal writes whose keyframe time has come (``apply_profile``'s part that a chunk of
        steps leaves to Python, between chunks)."""
        writes = self._goal_writes
        at = self.data.time - self._profile_start_s
        # 1e-9 s: a keyframe time that the step count reaches only up to float round-off
        while self._next_write < len(writes) and writes[self._next_write][0] <= at + 1e-9:
            t, j, goal, speed = writes[self._next_write]
            self._write_goal(j, goal, speed, self._profile_start_s + t)
            self._next_write += 1

    def chunk_stepper(self) -> "chunks.ChunkStepper | None":
        """The stepper that runs this simulation's steps in chunks inside MuJoCo (``sim.chunks``), or
        None where it steps the per-step way: ``chunked`` off, or work the callback does not know
        (a staged fold), or crease angles not yet tracked (the first step sets them)."""
        if not self.chunked:
            return None
        if self._stepper is None:
            self._stepper = chunks.ChunkStepper(self)
        creases = self.creases
        if not self._stepper.supported() or (creases is not None and creases._last is None
                                             and len(creases.table.line)):
            return None
        return self._stepper

    def step(self, n: int = 1, *, follow_profile: bool = False) -> None:
        """Advance ``n`` steps; ``follow_profile`` plays the profile first at each, else every
        target (the fold fraction too) holds. Dynamixel motors follow their profiles either way."""
        stepper = self.chunk_stepper() if n > 1 else None
        if stepper is not None:
            stepper.step(n, follow_profile)
            return
        self._step_each(n, follow_profile)

    def _step_each(self, n: int, follow_profile: bool) -> None:
        """``step``, a Python call per step (the reference the chunks of ``sim.chunks`` match)."""
        for _ in range(n):
            if follow_profile:
                self.apply_profile()
            self._drive_motors()
            if self.creases is not None:
                self.creases.apply(self.fold_target)
            mujoco.mj_step(self.model, self.data)

    def fold_angles(self) -> np.ndarray:
        """(C,) fold angle of every hinged crease, rad (valley positive); see ``crease_lines``."""
        if self.creases is not None:
            return self.creases.angles()
        return CreaseForces(self.built, self.model, self.data).angles()

    def crease_lines(self) -> np.ndarray:
        """(C,) index into pattern.lines of each entry of ``fold_angles``."""
        return crease_table(self.built).line

    # --- read-outs -------------------------------------------------------------------------
    def joint_positions(self) -> np.ndarray:
        """(N,) metres or radians relative to the start pose, in controls order."""
        return np.array(self.data.qpos[self._qpos_adr]) - self._home

    def joint_velocities(self) -> np.ndarray:
        """(N,) m/s or rad/s in controls order."""
        return np.array(self.data.qvel[self._dof_adr])

    def flex_vertices(self) -> np.ndarray:
        """(V, 3) world positions of every flex vertex, m, in flex order (panel by panel)."""
        return np.array(self.data.flexvert_xpos).reshape(-1, 3)

    def panel_triangles(self) -> list[tuple[str, np.ndarray]]:
        """Per panel, (T, 3, 3) triangle corner positions in the world, m."""
        verts = self.flex_vertices()
        out = []
        for f in range(self.model.nflex):
            num = self.model.flex_elemnum[f]
            vadr = self.model.flex_vertadr[f]
            elems = self.model.flex_elem[self.model.flex_elemdataadr[f]:
                                         self.model.flex_elemdataadr[f] + 3 * num].reshape(-1, 3) + vadr
            out.append((mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_FLEX, f), verts[elems]))
        return out

    def object_position(self, name: str) -> np.ndarray:
        """(3,) world position of a scene object's centre, m."""
        return np.array(self.data.xpos[self.model.body(names.object_body(name)).id])

    def object_quaternion(self, name: str) -> np.ndarray:
        """(4,) world orientation (w, x, y, z)."""
        return np.array(self.data.xquat[self.model.body(names.object_body(name)).id])

    def object_velocity(self, name: str) -> np.ndarray:
        """(3,) linear velocity of the object's centre, m/s."""
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY,
                                 self.model.body(names.object_body(name)).id, vel, 0)
        return vel[3:]

    def rest_edge_lengths(self) -> np.ndarray:
        """(E,) every flex edge's length in the pose as built, m (what strains are measured against)."""
        return np.array(self._edge_rest)

    def edge_strain(self) -> float:
        """Largest |l / l0 - 1| over all flex edges (dimensionless)."""
        if self._edge_rest is None or self._edge_rest.size == 0:
            return 0.0
        return float(np.abs(self.data.flexedge_length * self._inverse_rest - 1.0).max())

    def penetration(self) -> float:
        """Deepest contact penetration now, m (0 when nothing overlaps)."""
        if self.data.ncon == 0:
            return 0.0
        return deepest_contact(self.data.efc_type, self.data.efc_pos)

    def energy(self) -> float:
        """Potential plus kinetic energy, J."""
        return float(self.data.energy[0] + self.data.energy[1])

    def sheet_centroid(self) -> np.ndarray:
        """(3,) mean of the flex vertices, m."""
        return self.flex_vertices().mean(axis=0)

    def warning_counts(self) -> np.ndarray:
        """(mjNWARNING,) int: how often each MuJoCo warning was raised (a cheap vectorised read)."""
        return np.asarray(self.data.warning.number)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when none)."""
        counts = self.warning_counts()
        return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(counts) if n}

    def is_finite(self) -> bool:
        return bool(np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all())

    def state(self) -> np.ndarray:
        """Full physics state vector, for determinism checks and snapshots."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        out = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, out, spec)
        return out
