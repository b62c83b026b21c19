"""A live simulation for a node: paced stepping, commands, profile playback, pause and step, and the
divergence policy (no ROS).

``LiveSimulation`` wraps one ``Simulation``. A caller's loop (the sim node's physics thread) calls
``advance_due()`` over and over: it steps what the clock allows at ``real_time_factor`` (sim s per
wall s; 0 runs a chunk per call, flat out), in chunks of at most CHUNK_STEPS (cut short when a
wall-time budget runs out), with the stability guard every GUARD_EVERY_STEPS. Other threads command it (``command``, ``start_profile``,
``set_paused``, ``step``, ``reset``); every method takes ``lock``, which readers hold too while they
read the Simulation (``with live.lock: live.sim.joint_positions()``).

Profile playback: ``start_profile`` plays the pattern's profile (its controls' keyframes and its
fold schedule) from the current sim time, both relative to that start; outside a profile every
target holds (``Simulation.step(follow_profile=False)``), the fold fraction included.

Commands: a target outside its control's range, or a motor target that jumps further than
``motors.limits.MOTOR_COMMAND_LIMITS.max_step_rad`` from that motor's current target, refuses the
whole command, as the Dynamixel node does (one rule for both).

Read-outs for the nodes beside the Simulation's own: ``joint_efforts`` (the effort column of
``joint_states``) and ``scene_frames`` (the TF frames).

Divergence policy: a guard trip counts it, fails a running profile with the reason, resets the
simulation to its start pose, pauses it, and calls ``on_divergence(text)``; it stays marked
``diverged`` until the next ``reset`` or unpause.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..model import names
from ..motors.limits import MOTOR_COMMAND_LIMITS
from .guard import Divergence, StabilityGuard
from .simulation import Simulation

# the stepping loop steps at most this many steps while holding the lock, so services wait at most
# that long (about 4 ms for the catapult at ~20 us a step; larger chunks measured no faster);
# publishing, done between chunks on a fixed wall-clock grid, cuts a chunk short at its next guard
# check through ``advance_due(budget_s)``, so it slips by at most one guard block (stepping in chunks
# inside MuJoCo, ``sim.chunks``: at most one chunk of up to ``chunks.LONG_CHUNK_STEPS`` steps)
CHUNK_STEPS = 200
# the stability guard looks every this many steps (5 ms at the default 0.5 ms step): a check costs
# about half a step, and non-finite states, MuJoCo warnings and energy or speed blow-ups persist
GUARD_EVERY_STEPS = 10
# when paced physics falls this far (sim s) behind the wall clock it drops the backlog rather than
# racing to catch up
MAX_LAG_S = 0.1
# a profile holds its last targets this long (sim s) after its last keyframe before it counts as
# done, so the joints have settled on the final targets (the catapult's motors: < 0.1 deg off)
PROFILE_SETTLE_S = 0.25
# how often a thread waiting on a profile looks at its stop event, wall s
PROFILE_POLL_S = 0.05


@dataclass
class ActiveProfile:
    """A profile in progress: started at sim time ``start_s``, done at ``end_s`` (s)."""

    start_s: float
    end_s: float
    done: threading.Event = field(default_factory=threading.Event)
    success: bool = False
    message: str = ""


class LiveSimulation:
    """One Simulation stepped live; see the module docstring.

    sim: the Simulation (``replace`` swaps in a rebuilt one). real_time_factor: sim s per wall s,
    >= 0 (0: flat out). start_paused: begin paused. clock: wall clock, s (injectable for tests).
    on_divergence: called with the divergence's text after the policy ran (under the lock).
    """

    def __init__(self, sim: Simulation, real_time_factor: float = 1.0, *, start_paused: bool = False,
                 clock: Callable[[], float] = time.perf_counter,
                 on_divergence: Callable[[str], None] | None = None):
        if not (math.isfinite(real_time_factor) and real_time_factor >= 0):
            raise ValueError(f"live simulation: real_time_factor must be >= 0, got {real_time_factor}")
        self.lock = threading.RLock()
        self.real_time_factor = float(real_time_factor)
        self._clock = clock
        self._on_divergence = on_divergence
        self._sim = sim
        self._guard = StabilityGuard(sim)
        self.paused = bool(start_paused)
        self.profile: ActiveProfile | None = None
        self._anchor: tuple[float, float] | None = None   # (wall s, sim s) the pacing counts from
        self.stepped_s = 0.0           # sim s stepped since start, across resets
        self.divergences = 0
        self.last_divergence = ""
        self.diverged = False          # until the next reset or unpause
        self.rejected = 0
        self.last_rejection = ""

    # --- state -------------------------------------------------------------------------------
    @property
    def sim(self) -> Simulation:
        return self._sim

    @property
    def dt(self) -> float:
        """The model's timestep, s."""
        return float(self._sim.model.opt.timestep)

    def replace(self, sim: Simulation) -> None:
        """Swap in a rebuilt Simulation (a design change) and reset onto it."""
        with self.lock:
            self._sim = sim
            self.reset()

    def reset(self) -> None:
        """Back to the start pose at t = 0; a running profile is cancelled; the pause state is kept."""
        with self.lock:
            self._finish_profile(False, "profile cancelled by reset")
            self._sim.reset()
            self._guard = StabilityGuard(self._sim)
            self._anchor = None
            self.diverged = False

    def set_paused(self, paused: bool) -> bool:
        """Pause or resume (pacing restarts from now; resuming clears ``diverged``); the previous state."""
        with self.lock:
            was = self.paused
            self.paused = bool(paused)
            self._anchor = None
            if not self.paused:
                self.diverged = False
            return was

    # --- commands ----------------------------------------------------------------------------
    def command(self, targets: np.ndarray) -> None:
        """Targets (N,) in ``sim.control_names`` order (m or rad); ValueError (counted in
        ``rejected``) when a profile runs or a target is bad (see the module docstring): then
        nothing is applied."""
        with self.lock:
            try:
                if self.profile is not None:
                    raise ValueError("a run_profile is in progress")
                targets = np.asarray(targets, dtype=float).reshape(-1)
                if targets.shape == (len(self._sim.controls),):
                    for info, target, last in zip(self._sim.controls, targets, self._sim.targets()):
                        problem = MOTOR_COMMAND_LIMITS.problem(info.name, float(target), float(last)) \
                            if info.kind == "motor" else None
                        if problem:
                            raise ValueError(problem)
                self._sim.set_targets(targets)
            except ValueError as error:
                self.rejected += 1
                self.last_rejection = str(error)
                raise

    def reject(self, reason: str) -> None:
        """Count a command refused before it got here (e.g. a message of the wrong shape)."""
        with self.lock:
            self.rejected += 1
            self.last_rejection = reason

    # --- stepping ----------------------------------------------------------------------------
    def steps_due(self) -> int:
        """Steps the clock allows now: CHUNK_STEPS flat out, else what pacing owes (<= CHUNK_STEPS);
        0 while paused."""
        with self.lock:
            if self.paused:
                return 0
            if self.real_time_factor == 0:
                return CHUNK_STEPS
            now = self._clock()
            if self._anchor is None:
                self._anchor = (now, self._sim.time)
            target = self._anchor[1] + self.real_time_factor * (now - self._anchor[0])
            lag = target - self._sim.time
            if lag > MAX_LAG_S:  # too slow for this factor: drop the backlog, keep going
                self._anchor = (now, self._sim.time)
                return CHUNK_STEPS
            return int(min(CHUNK_STEPS, max(0.0, math.floor(lag / self.dt))))

    def advance_due(self, budget_s: float | None = None) -> int:
        """Step what ``steps_due`` allows, for at most about ``budget_s`` wall seconds when given
        (looked at between guard checks, so a caller that publishes on a wall-clock grid keeps its
        rates however long a step takes); the number of steps taken (0 also after a divergence)."""
        with self.lock:
            due = self.steps_due()
            if due == 0:
                return 0
            deadline = None if budget_s is None else self._clock() + budget_s
            taken, divergence = self._advance(due, deadline)
            return 0 if divergence is not None else taken

    def step(self, n: int) -> str:
        """While paused, advance exactly ``n`` steps (following a running profile).

        Returns what happened; ValueError when running (not paused), or with the divergence's text
        when the guard tripped (the policy has then reset and paused the simulation).
        """
        with self.lock:
            if not self.paused:
                raise ValueError("step works while paused: call set_pause true first")
            start = self._sim.time
            left = n
            while left > 0:
                chunk = min(CHUNK_STEPS, left)
                if self._advance(chunk)[1] is not None:
                    raise ValueError(f"step: {self.last_divergence}; the simulation was reset and stays paused")
                left -= chunk
            return f"advanced {n} steps of {self.dt:g} s: sim t {start:.4f} -> {self._sim.time:.4f} s"

    def _advance(self, n: int, deadline: float | None = None) -> tuple[int, Divergence | None]:
        """Step ``n`` steps (under the lock), following a running profile, with the guard every
        GUARD_EVERY_STEPS, stopping early once the clock passes ``deadline``; (steps taken, the
        divergence, which has run the policy, or None). In chunks inside MuJoCo where the simulation
        can (``ChunkStepper.guarded_steps``, the same steps and looks), else a block at a time."""
        sim, profile, guard = self._sim, self.profile, self._guard
        stepper = sim.chunk_stepper()
        if stepper is not None:
            done, divergence = stepper.guarded_steps(n, profile is not None, guard, GUARD_EVERY_STEPS, deadline,
                                                     self._clock)
            self.stepped_s += done * self.dt
            if divergence is not None:
                self._diverge(divergence)
                return done, divergence
            if profile is not None and sim.time >= profile.end_s - 1e-12:
                self._finish_profile(True, self._profile_report(profile))
            return done, None
        done = 0
        while done < n:
            k = min(GUARD_EVERY_STEPS, n - done)
            sim.step(k, follow_profile=profile is not None)
            done += k
            self.stepped_s += k * self.dt
            divergence = guard.check(int(round(sim.time / self.dt)))
            if divergence is not None:
                self._diverge(divergence)
                return done, divergence
            if deadline is not None and self._clock() >= deadline:
                break
        if profile is not None and sim.time >= profile.end_s - 1e-12:
            self._finish_profile(True, self._profile_report(profile))
        return done, None

    def _diverge(self, divergence: Divergence) -> None:
        self.divergences += 1
        self.last_divergence = f"live simulation {divergence}"
        self.diverged = True
        self._finish_profile(False, f"profile stopped: {self.last_divergence}; the simulation was reset and paused")
        self._sim.reset()
        self._guard = StabilityGuard(self._sim)
        self.paused = True
        self._anchor = None
        if self._on_divergence is not None:
            self._on_divergence(self.last_divergence)

    def count_divergence(self, text: str) -> None:
        """Record a divergence seen elsewhere (an evaluation on its own Simulation); no policy runs."""
        with self.lock:
            self.divergences += 1
            self.last_divergence = text

    # --- profiles ----------------------------------------------------------------------------
    def start_profile(self) -> ActiveProfile:
        """Play the pattern's profile from now (its time 0 = the current sim time); ValueError
        when there is none, one runs already, or the simulation is paused."""
        with self.lock:
            sim = self._sim
            if not sim.track:
                raise ValueError(f"pattern '{sim.pattern.name}' has no actuation profile")
            if self.profile is not None:
                raise ValueError("a run_profile is already in progress")
            if self.paused:
                raise ValueError("the simulation is paused: call set_pause false first (or drive it with step)")
            sim.profile_start_s = sim.time
            self.profile = ActiveProfile(sim.time, sim.time + sim.track.duration + PROFILE_SETTLE_S)
            return self.profile

    def wait_profile(self, profile: ActiveProfile, timeout_s: float, stop: threading.Event) -> tuple[bool, str]:
        """Block until ``profile`` is done, ``stop`` is set or ``timeout_s`` wall s pass (then it
        is cancelled); (success, message)."""
        deadline = time.monotonic() + timeout_s
        while not profile.done.wait(PROFILE_POLL_S):
            if stop.is_set() or time.monotonic() > deadline:
                with self.lock:
                    if self.profile is profile:
                        self._finish_profile(False, f"profile gave up after {timeout_s:.1f} s wall "
                                                    f"(paused, or too slow); targets stay where they were")
                break
        return profile.success, profile.message

    def _finish_profile(self, success: bool, message: str) -> None:
        profile, self.profile = self.profile, None
        if profile is not None:
            profile.success, profile.message = success, message
            profile.done.set()

    def _profile_report(self, profile: ActiveProfile) -> str:
        sim = self._sim
        final = sim.track.targets_at(float("inf"), sim.control_names)
        reached = sim.joint_positions()
        unit = [("deg", math.degrees(1.0)) if c.kind == "motor" else ("m", 1.0) for c in sim.controls]
        parts = [f"{c.name} {t * k:.1f} -> {r * k:.1f} {u}"
                 for c, t, r, (u, k) in zip(sim.controls, final, reached, unit)]
        return (f"ran the '{sim.pattern.name}' profile from sim t={profile.start_s:.3f} s to {sim.time:.3f} s "
                f"({sim.track.duration:.3f} s of keyframes + {PROFILE_SETTLE_S:g} s settle); "
                f"target -> reached: {', '.join(parts)}")


# --- read-outs for the nodes ---------------------------------------------------------------------
def joint_efforts(sim: Simulation) -> np.ndarray:
    """(N,) effort on each control's joint in ``sim.control_names`` order: N m for motors, N for
    slides. MuJoCo's ``actuator_force`` mapped through each actuator's transmission to its joint
    (``qfrc_actuator`` at the joint's degree of freedom), as of the last step."""
    model, data = sim.model, sim.data
    dofs = [model.jnt_dofadr[model.joint(c.joint).id] for c in sim.controls]
    return np.array(data.qfrc_actuator[dofs])


@dataclass(frozen=True)
class SceneFrame:
    """One frame of the scene in the world frame: ``name`` (a TF child frame id), ``position``
    (3,) m, ``quaternion`` (4,) w, x, y, z."""

    name: str
    position: np.ndarray
    quaternion: np.ndarray


SHEET_FRAME = "sheet"
IDENTITY_QUATERNION = np.array([1.0, 0.0, 0.0, 0.0])


def horn_frame(motor: str) -> str:
    """The TF frame of a motor's horn (it turns with the motor's joint)."""
    return f"{motor}_horn"


def scene_frames(sim: Simulation) -> list[SceneFrame]:
    """Every frame the nodes broadcast, relative to the world: each scene object (its name, at its
    centre, pattern order), each motor horn (``horn_frame``: on the motor's axis at its pivot,
    turning with it), and the sheet (``SHEET_FRAME``: the mean of the flex vertices, world-aligned,
    since a folding sheet has no rigid orientation)."""
    model, data = sim.model, sim.data
    frames = [SceneFrame(o.name, sim.object_position(o.name), sim.object_quaternion(o.name))
              for o in sim.pattern.objects]
    for motor in sim.pattern.motors:
        body = model.body(names.motor(motor.name)).id
        frames.append(SceneFrame(horn_frame(motor.name), np.array(data.xpos[body]), np.array(data.xquat[body])))
    if model.nflex:
        frames.append(SceneFrame(SHEET_FRAME, sim.sheet_centroid(), IDENTITY_QUATERNION.copy()))
    return frames
