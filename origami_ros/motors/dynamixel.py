"""Dynamixel X-series motors as their firmware and their DC motor make them move: one copy for the
simulation (``sim.simulation``) and the Protocol 2.0 emulator (``hardware.emulator``).

Pure: math and numpy only (no MuJoCo, no ROS, no SDK). SI inside (rad, rad/s, rad/s^2, N m, s);
control-table units are converted here, once.

What a motor does after a Goal Position write, in three parts:

1. The profile (``Profile``, ``ProfileSet``): the firmware turns Goal Position into a desired
   trajectory from Profile Velocity and Profile Acceleration. Profile Velocity 0 is "Profile not used
   (Step Instruction)": the desired angle jumps to the goal. Profile Velocity > 0 with Profile
   Acceleration 0 is the rectangular profile (infinite acceleration, the desired angle moves at
   Profile Velocity). Both > 0 give the trapezoidal profile, accelerating for t1 = Profile Velocity /
   Profile Acceleration (the e-Manual's "t1 = 64 x PV / PA" ms is the same in SI: 0.229 rev/min /
   214.577 rev/min^2 = 64.03 ms), or a triangle when the move is too short to reach Profile Velocity.
   Source: ROBOTIS e-Manual, X-series "Profile Velocity(112)", "Profile Acceleration(108)" and "What is
   the Profile" (https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/#profile-velocity112).
   A write starts from the present desired angle (Position Trajectory(140)), so a goal written
   mid-move continues the trajectory instead of pulling it back to the lagging horn, as the
   firmware's velocity override does ("velocity smoothly varies for the new desired velocity
   trajectory"); with Profile Acceleration 0 (the catapult's, ``config/dynamixel.yaml``) the speed is
   Profile Velocity either way. Not modelled: the carried-on velocity under a non-zero Profile
   Acceleration; there a write starts its acceleration from rest.
2. The position controller (``DynamixelModel.duty``): duty = clip(KPP x (desired - present), -1, 1)
   with KPP = Position P Gain / 128 in PWM units per encoder tick and PWM Limit 885 = 100 % (e-Manual
   "Position PID Gain(80, 82, 84)": KPP = KPP(TBL) / 128, the PID "calculates PWM output"; "PWM
   Limit(36)": 885, 0.113 % per unit). The XL430-W250's default Position D Gain (4000) is left out:
   its scale KPD = KPD(TBL) / 16 "includes sampling time", and ROBOTIS does not publish the firmware's
   control period ("the algorithm is not sharable in public", ROBOTIS forum, MX-64 position mode PID
   thread), so any D term here would be a guess. Integral and feedforward gains default to 0.
3. The motor (``DynamixelModel.torque``): a geared DC motor at a PWM duty u gives
   tau = stall_torque * u - (stall_torque / no_load_speed) * omega, its torque-speed line at rated
   voltage scaled by the duty, so the horn never exceeds the no-load speed nor the stall torque
   (while u and omega share a sign).

The paper's motors. The paper names two Dynamixels turning 75 deg outward at an average 2.09 rad/s
(Profile Velocity 87) and a 2 cm mounting basket; the project's motor requirement asks for horns
"limited like an XL430". We judge them XL430-W250-T: the requirement says so, the emulator and ``config/dynamixel.yaml``
already treat them as XL430-W250 (TTL, 57600 bit/s, ids 1 and 2), and 2.09 rad/s is about a third of its
no-load speed at 11.1 V (5.97 rad/s), a speed it holds with margin under a gram-scale sheet. The
paper text available here does not name the model, so this is a judgement, not a citation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

_RPM = 2.0 * math.pi / 60.0                  # rad/s per rev/min

# -- control-table units (ROBOTIS e-Manual, XL430-W250 control table, "Unit" column:
#    https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/#control-table-of-ram-area); the same on the
#    XM430-W350 and XL330-M288 pages) ------------------------------------------------------------------
TICKS_PER_TURN = 4096                        # Present/Goal Position: 1 pulse, 4096 pulse/rev ("Resolution")
RAD_PER_TICK = 2.0 * math.pi / TICKS_PER_TURN
PROFILE_VELOCITY_RPM_PER_UNIT = 0.229        # Profile Velocity(112), Present Velocity(128): 0.229 rev/min
PROFILE_ACCELERATION_RPM2_PER_UNIT = 214.577  # Profile Acceleration(108): 214.577 rev/min^2
RAD_S_PER_VELOCITY_UNIT = PROFILE_VELOCITY_RPM_PER_UNIT * _RPM
RAD_S2_PER_ACCELERATION_UNIT = PROFILE_ACCELERATION_RPM2_PER_UNIT * 2.0 * math.pi / 3600.0
PWM_FULL_SCALE = 885                         # PWM Limit(36): initial and maximum 885, 0.113 % per unit = 100 %
POSITION_P_GAIN_DIVISOR = 128                # "Position PID Gain": KPP = KPP(TBL) / 128

# The reflected rotor inertia of an X-series motor is not in its datasheet (the XL430 page links a
# "Moment of Inertia" download that could not be read here). This is the value the pattern's Motor
# armature has always had, kept as an assumption: kg m^2 about the horn axis.
ASSUMED_ARMATURE = 1e-5


@dataclass(frozen=True)
class DynamixelModel:
    """One X-series model's datasheet line, at its recommended input voltage.

    stall_torque: N m. no_load_speed: rad/s. voltage: V, where both were measured. gear_ratio: motor
    turns per horn turn. model_number: Model Number(0). position_p_gain, position_d_gain: the
    control table's defaults (Position P Gain(84), Position D Gain(80)). velocity_limit: Velocity
    Limit(44) default, 0.229 rev/min units. Sources: per model in ``MODELS``.
    """

    name: str
    model_number: int
    stall_torque: float
    no_load_speed: float
    voltage: float
    gear_ratio: float
    position_p_gain: int
    position_d_gain: int
    velocity_limit: int

    @property
    def back_emf_damping(self) -> float:
        """Slope of the torque-speed line, N m s/rad: stall_torque / no_load_speed."""
        return self.stall_torque / self.no_load_speed

    @property
    def duty_per_rad(self) -> float:
        """The P controller's gain in SI: PWM duty (1 = 100 %) per rad of position error."""
        return self.position_p_gain / POSITION_P_GAIN_DIVISOR / PWM_FULL_SCALE / RAD_PER_TICK

    def duty(self, desired: ArrayLike, present: ArrayLike) -> np.ndarray:
        """PWM duty in [-1, 1] for desired and present horn angles (rad; floats or arrays)."""
        return pwm_duty(self.duty_per_rad, desired, present)

    def torque(self, duty: ArrayLike, omega: ArrayLike) -> np.ndarray:
        """Motor torque at the horn, N m, for a duty in [-1, 1] and horn speed omega (rad/s)."""
        return self.stall_torque * np.asarray(duty) - self.back_emf_damping * np.asarray(omega)


def pwm_duty(duty_per_rad: ArrayLike, desired: ArrayLike, present: ArrayLike) -> np.ndarray:
    """The firmware's P controller: clip(gain x (desired - present), -1, 1). duty_per_rad: 1/rad
    (``DynamixelModel.duty_per_rad``); angles rad; floats or arrays of one shape (M,)."""
    # minimum/maximum rather than np.clip: the same result at half the call cost on the per-step path
    return np.maximum(np.minimum(np.multiply(duty_per_rad, np.subtract(desired, present)), 1.0), -1.0)


MODELS: dict[str, DynamixelModel] = {m.name: m for m in (
    # e-Manual XL430-W250 (https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/), specifications:
    # gear ratio 258.5:1, stall torque 1.4 N m at 11.1 V (1.3 A), no-load speed 57 rev/min at 11.1 V,
    # recommended input voltage 11.1 V (it also lists 1.5 N m and 61 rev/min at 12.0 V); control table: Model Number 1060, Position P Gain 640,
    # Position D Gain 4000, Velocity Limit 265.
    DynamixelModel("XL430-W250-T", 1060, 1.4, 57 * _RPM, 11.1, 258.5, 640, 4000, 265),
    # e-Manual XM430-W350 (https://emanual.robotis.com/docs/en/dxl/x/xm430-w350/), specifications:
    # gear ratio 353.5:1, stall torque 4.1 N m at 12.0 V (2.3 A), no-load speed 46 rev/min at 12.0 V
    # (recommended 12.0 V); control table: Model Number 1020, Position P Gain 800, D Gain 0,
    # Velocity Limit 350.
    DynamixelModel("XM430-W350-T", 1020, 4.1, 46 * _RPM, 12.0, 353.5, 800, 0, 350),
    # e-Manual XL330-M288 (https://emanual.robotis.com/docs/en/dxl/x/xl330-m288/), specifications:
    # gear ratio 288.4:1, stall torque 0.52 N m at 5.0 V (1.47 A), no-load speed 103 rev/min at
    # 5.0 V (recommended 5.0 V); control table: Model Number 1200, Position P Gain 400, D Gain 0,
    # Velocity Limit 445.
    DynamixelModel("XL330-M288-T", 1200, 0.52, 103 * _RPM, 5.0, 288.4, 400, 0, 445),
)}
DEFAULT_MODEL = "XL430-W250-T"
# The pattern's motor model that keeps the former ideal position servo (kp, kv, force_limit), for comparison.
IDEAL_MODEL = "ideal"
MODEL_NAMES: tuple[str, ...] = tuple(MODELS) + (IDEAL_MODEL,)


def model_named(name: str) -> DynamixelModel:
    """The datasheet line of ``name`` (a key of MODELS); ValueError listing the known ones."""
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown Dynamixel model '{name}'; known: {', '.join(MODELS)}") from None


# -- unit conversions at the bus edge -------------------------------------------------------------------
def rad_s_to_profile_velocity(speed_rad_s: float) -> int:
    """Profile Velocity units for a speed (rad/s, >= 0); 0 stays 0 (unlimited), tiny speeds give 1."""
    if not (math.isfinite(speed_rad_s) and speed_rad_s >= 0):
        raise ValueError(f"profile velocity must be finite and >= 0 rad/s, got {speed_rad_s}")
    units = int(round(speed_rad_s / RAD_S_PER_VELOCITY_UNIT))
    return max(units, 1) if speed_rad_s > 0 else 0


def rad_s2_to_profile_acceleration(accel_rad_s2: float) -> int:
    """Profile Acceleration units for an acceleration (rad/s^2, >= 0); 0 = unlimited."""
    if not (math.isfinite(accel_rad_s2) and accel_rad_s2 >= 0):
        raise ValueError(f"profile acceleration must be finite and >= 0 rad/s^2, got {accel_rad_s2}")
    units = int(round(accel_rad_s2 / RAD_S2_PER_ACCELERATION_UNIT))
    return max(units, 1) if accel_rad_s2 > 0 else 0


# -- the profile ----------------------------------------------------------------------------------------
# A move is at most three polynomial pieces in the time since its write: accelerate, cruise, decelerate,
# then the goal held. Each piece is (tau_start s, tau_end s, c0 rad, c1 rad/s, c2 rad/s^2): the desired
# angle is c0 + c1 u + c2 u^2 with u = tau - tau_start. One table serves both the single Profile
# (evaluated at any times) and the ProfileSet of a per-step hook (which keeps only each motor's piece).
Piece = tuple[float, float, float, float, float]


def profile_pieces(start: float, goal: float, velocity: float, acceleration: float) -> tuple[Piece, ...]:
    """The pieces of a move from ``start`` to ``goal`` (rad) at Profile Velocity ``velocity`` (rad/s, 0:
    step) and Profile Acceleration ``acceleration`` (rad/s^2, 0: rectangular); the last holds the goal
    to tau = inf."""
    distance = abs(goal - start)
    sign = 1.0 if goal >= start else -1.0
    pieces: list[Piece] = []
    if velocity > 0 and distance > 0:
        if acceleration <= 0:                                   # rectangular: the cruise from the write on
            peak, t1, duration = velocity, 0.0, distance / velocity
        elif distance >= velocity * velocity / acceleration:    # trapezoid: the cruise is reached
            peak, t1 = velocity, velocity / acceleration
            duration = distance / velocity + t1
        else:                                                   # triangle: it turns back before the cruise
            peak = math.sqrt(acceleration * distance)
            t1 = peak / acceleration
            duration = 2.0 * t1
        half_a = 0.5 * acceleration
        ramp = half_a * t1 * t1                                 # distance covered while accelerating
        if t1 > 0:
            pieces.append((0.0, t1, start, 0.0, sign * half_a))
        if duration - 2.0 * t1 > 0:
            pieces.append((t1, duration - t1, start + sign * ramp, sign * peak, 0.0))
        if t1 > 0:
            pieces.append((duration - t1, duration, start + sign * (distance - ramp), sign * peak, -sign * half_a))
    end = pieces[-1][1] if pieces else 0.0
    pieces.append((end, math.inf, goal, 0.0, 0.0))
    return tuple(pieces)


@dataclass(frozen=True)
class Profile:
    """The desired trajectory of one Goal Position write, as the firmware computes it.

    start, goal: rad. velocity: Profile Velocity, rad/s (0: step). acceleration: Profile
    Acceleration, rad/s^2 (0: rectangular). ``position(tau)`` and ``velocity_at(tau)`` take the time
    since the write (s, float or array; before 0 the start holds) and give rad and rad/s.
    """

    start: float
    goal: float
    velocity: float
    acceleration: float = 0.0

    @property
    def pieces(self) -> tuple[Piece, ...]:
        return profile_pieces(self.start, self.goal, self.velocity, self.acceleration)

    @property
    def duration(self) -> float:
        """Time from the write until the desired angle is the goal, s."""
        return self.pieces[-1][0]

    @property
    def kind(self) -> str:
        """'step', 'rectangular', 'trapezoidal' or 'triangular' (Moving Status(123)'s profile types)."""
        moving = [p for p in self.pieces if p[1] < math.inf]
        if not moving:
            return "step"
        if len(moving) == 1:
            return "rectangular"
        return "trapezoidal" if len(moving) == 3 else "triangular"

    def _evaluate(self, tau: ArrayLike, derivative: bool) -> np.ndarray:
        tau = np.asarray(tau, dtype=float)
        out = np.full(tau.shape, 0.0 if derivative else self.start)
        for t_start, t_end, c0, c1, c2 in self.pieces:
            inside = (tau >= t_start) & (tau < t_end)
            u = tau - t_start
            out = np.where(inside, c1 + 2.0 * c2 * u if derivative else c0 + (c1 + c2 * u) * u, out)
        return out

    def position(self, tau: ArrayLike) -> np.ndarray:
        return self._evaluate(tau, False)

    def velocity_at(self, tau: ArrayLike) -> np.ndarray:
        return self._evaluate(tau, True)


@njit(cache=True)
def _quadratic_into(out: np.ndarray, t: float, start: np.ndarray, c0: np.ndarray, c1: np.ndarray,
                    c2: np.ndarray) -> None:
    """out = c0 + (c1 + c2 u) u with u = t - start, elementwise over (M,): numpy's arithmetic, without
    its five calls' overhead on two motors."""
    for i in range(out.shape[0]):
        u = t - start[i]
        out[i] = c0[i] + (c1[i] + c2[i] * u) * u


class ProfileSet:
    """The profiles of M motors at once, for a per-step hook: ``write`` one, ``positions(t)`` all.

    Per motor (arrays (M,)) only the piece in force is kept, as absolute-time coefficients, so a step
    evaluates one quadratic: c0 + (c1 + c2 u) u with u = t - piece start. Crossing into the next piece
    (three times a move) is the rare scalar work; once every move is over ``positions`` returns the goals.
    """

    def __init__(self, angles: np.ndarray):
        angles = np.asarray(angles, dtype=float).reshape(-1)
        m = len(angles)
        self.t0 = np.zeros(m)                   # s: each motor's last write
        self.goal = angles.copy()
        self._pieces: list[tuple[Piece, ...]] = [((0.0, math.inf, float(a), 0.0, 0.0),) for a in angles]
        self._piece = [0] * m
        self._start = np.zeros(m)               # s: absolute start of the piece in force
        self._end = np.full(m, math.inf)        # s: ... and its end
        self._c0, self._c1, self._c2 = angles.copy(), np.zeros(m), np.zeros(m)
        self._next_change = math.inf            # s: the earliest piece end over all motors
        self._desired = np.zeros(m)             # rad: what ``positions`` returns while moving
        self._holding = True                    # every motor on its last piece

    def write(self, i: int, t: float, start: float, goal: float, velocity: float, acceleration: float) -> None:
        """Motor ``i`` gets a Goal Position write at time ``t`` (s): from ``start`` to ``goal`` (rad) at
        Profile Velocity ``velocity`` (rad/s) and Profile Acceleration ``acceleration`` (rad/s^2)."""
        self.t0[i], self.goal[i] = t, goal
        self._pieces[i] = profile_pieces(start, goal, velocity, acceleration)
        self._enter(i, 0)
        self._update_schedule()

    def _enter(self, i: int, k: int) -> None:
        t_start, t_end, c0, c1, c2 = self._pieces[i][k]
        self._piece[i] = k
        self._start[i], self._end[i] = self.t0[i] + t_start, self.t0[i] + t_end
        self._c0[i], self._c1[i], self._c2[i] = c0, c1, c2

    def _update_schedule(self) -> None:
        self._next_change = float(self._end.min())
        self._holding = all(self._piece[i] == len(p) - 1 for i, p in enumerate(self._pieces))

    def _advance(self, t: float) -> None:
        for i in range(len(self._pieces)):
            while t >= self._end[i]:
                self._enter(i, self._piece[i] + 1)
        self._update_schedule()

    def positions(self, t: float) -> np.ndarray:
        """(M,) desired angles at time ``t`` (s, not before the last writes), rad; read-only, and
        overwritten by the next call (while every motor holds it is the goals array itself)."""
        if t >= self._next_change:
            self._advance(t)
        if self._holding:
            return self.goal
        _quadratic_into(self._desired, t, self._start, self._c0, self._c1, self._c2)
        return self._desired


# -- the horn ------------------------------------------------------------------------------------------
def horn_step(model: DynamixelModel, angle: float, omega: float, duty: float, inertia: float, dt: float,
              load_torque: float = 0.0) -> tuple[float, float]:
    """(angle rad, omega rad/s) of a horn of ``inertia`` (kg m^2) after ``dt`` s at PWM ``duty``.

    Semi-implicit Euler with the back-EMF term implicit, the update MuJoCo's ``discrete`` integrator
    makes for the simulated motor's velocity bias (its M + h D solve): a horn's mechanical time
    constant (inertia / back-EMF damping, about 40 us for the XL430 with the assumed armature) is far
    below any step, and the explicit form would blow up. ``load_torque``: N m from outside.
    """
    b = model.back_emf_damping
    omega = (omega + dt * (model.stall_torque * duty + load_torque) / inertia) / (1.0 + dt * b / inertia)
    return angle + dt * omega, omega


def unloaded_response(model: DynamixelModel, profile: Profile, seconds: float, dt: float,
                      inertia: float = ASSUMED_ARMATURE) -> tuple[np.ndarray, np.ndarray]:
    """(time (K,) s, angle (K,) rad) of a horn with nothing on it following ``profile`` from rest at its
    start, by the motor law in steps of ``dt`` s: what the emulator computes, without its wall clock."""
    angle, omega = profile.start, 0.0
    times, angles = [], []
    for k in range(int(round(seconds / dt))):
        duty = float(model.duty(profile.position(k * dt), angle))
        angle, omega = horn_step(model, angle, omega, duty, inertia, dt)
        times.append((k + 1) * dt)
        angles.append(angle)
    return np.array(times), np.array(angles)


def keyframe_goal_writes(times: ArrayLike, values: ArrayLike) -> tuple[tuple[float, float, int], ...]:
    """The Goal Position writes that play one motor's keyframes: (time s, goal rad, Profile Velocity units).

    times (K,) s ascending, values (K,) rad. Each keyframe segment that moves (values[k] !=
    values[k+1]) becomes one write at its start, times[k], of its end value at the Profile Velocity
    closest to its mean speed, as the Dynamixel node writes a throw (``hardware.controller``): the
    catapult's 0 -> 75 deg over 0.626 s is one write at Profile Velocity 87. Segments that hold write
    nothing. Before the first keyframe the motor holds its first value (see ``Simulation.reset``).
    """
    out = []
    for k in range(len(times) - 1):
        delta = float(values[k + 1]) - float(values[k])
        if delta == 0.0:
            continue
        span = float(times[k + 1]) - float(times[k])
        speed = abs(delta) / span if span > 0 else 0.0       # two keyframes at one time: a step
        out.append((float(times[k]), float(values[k + 1]), rad_s_to_profile_velocity(speed)))
    return tuple(out)
