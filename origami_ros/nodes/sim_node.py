"""sim_node: one origami mechanism simulated in MuJoCo, on the ROS 2 graph.

Physics runs in its own thread, paced to the wall clock by ``real_time_factor`` (0: as fast as it
can), and that thread also builds the state topics at their wall-clock rates (an executor timer
costs about ten times what a publish does), ending each chunk of steps when the next one is due: as
packed CDR (``ros.packed``: built once per model, then only numbers and stamps change), only for
topics someone subscribes to, handed to DDS by a publishing thread (``ros.sender``). Pacing, commands, profiles, pause and step and the
divergence policy are ``origami_ros.sim.live.LiveSimulation``; this node maps its publishers,
services and parameters onto it:

Topics (relative names, so a namespace moves the set; SI units, radians):
- ``joint_states`` (sensor_msgs/JointState, ``publish_rate_hz`` wall-clock rate): the commanded
  joints in ``Simulation.control_names`` order, positions rad (or m for slides) relative to the start
  pose, velocities rad/s (or m/s), efforts N m (or N: ``sim.live.joint_efforts``), stamped with
  sim time.
- ``/tf`` (tf2_msgs/TFMessage, with joint_states; only where tf2_msgs is installed and
  ``publish_tf``): world -> each object, each motor horn and the sheet (``sim.live.scene_frames``).
- ``flex_state`` (sensor_msgs/PointCloud2, ``flex_rate_hz``): every flex vertex, world frame, m.
- ``flex_markers`` (visualization_msgs/MarkerArray, ``flex_rate_hz``): one TRIANGLE_LIST per panel.
- ``object_poses`` (geometry_msgs/PoseArray, ``flex_rate_hz``): the scene's rigid bodies, pattern order.
- ``object_markers`` (visualization_msgs/MarkerArray, ``flex_rate_hz``): the same bodies with their
  names (``ns``) and shapes, so RViz shows and names them.
- ``/clock`` (rosgraph_msgs/Clock, ``clock_rate_hz`` wall-clock rate, at most MAX_CLOCK_RATE_HZ),
  only when ``publish_clock`` (the live node; evaluation-only nodes leave it to that one). A
  ``reset`` takes sim time, and so /clock, back to 0.
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, 1 Hz and at once on a divergence).
- ``commands`` (std_msgs/Float64MultiArray, subscribed): targets in ``joint_states`` order; a message
  of the wrong length, with a non-finite or out-of-range value, a motor target further than
  ``motors.limits.MOTOR_COMMAND_LIMITS.max_step_rad`` from its current target, or sent while a
  profile runs, is refused with a logged reason and never applied (the Dynamixel node's rules).

Services: ``reset``, ``set_pause``, ``step``, ``run_profile``, ``evaluate`` (std_srvs) and
``evaluate_design`` (rcl_interfaces/SetParametersAtomically: ``evaluate`` for the design the request
carries, this call only); see each handler. ``evaluate`` replies an ``optimize.objective.Evaluation``'s dict (read back with
``Evaluation.from_dict``) plus the node's context (``pattern``, ``design``, ``metrics``, ``rebuilt``,
...). Design parameters ``design.<name>`` (the design registry's, ``origami_ros.designs``, with
their ranges in the descriptors' ``floating_point_range``; an integer set to one is stored as a
double) change through the standard parameter services; the live model is rebuilt at the next
``reset`` and ``evaluate`` always uses the current values, on its own Simulation so the live one is
untouched.

A divergence (NaN, a MuJoCo warning, an energy, speed or strain blow-up: ``StabilityGuard``) resets
the live simulation and pauses it, is reported in ``/diagnostics`` and in the reply of the service
that was running, and the node keeps serving; ``set_pause false`` resumes.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseArray
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import ColorRGBA, Float64MultiArray, Header
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import Marker, MarkerArray

from ..designs import CATAPULT, DesignFamily, family_for_pattern
from ..optimize.objective import failed_throw, score_throw
from ..pattern.errors import PatternError
from ..pattern.formats import load_any
from ..pattern.types import CreasePattern, SceneObject
from ..resources import builtin_patterns, resolve_pattern
from ..ros.messages import ERROR, INTERFACE_STATUS, OK, TF_TOPIC, WARN, TFMessage, diagnostic_array, diagnostic_name
from ..ros.messages import diagnostic_status, interface_values, joint_state_msg, parse_commands, point_cloud_msg
from ..ros.messages import stamp, tf_message, tf_qos, transform_stamped
from ..ros.node_main import spin_node
from ..ros.packed import PlainMessage, packed_or_plain
from ..ros.sender import Sender
from ..sim import Simulation, run_episode
from ..sim.controllers import controller_for
from ..model.presets import PRESET_NAMES
from ..sim.live import LiveSimulation, joint_efforts, scene_frames

NODE_NAME = "sim_node"
WORLD_FRAME = "world"
DESIGN_PREFIX = "design."
MAX_CLOCK_RATE_HZ = 1000.0        # /clock is capped here whatever clock_rate_hz asks for
DIAGNOSTICS_PERIOD_S = 1.0
# run_profile gives up (and replies failure) after this much wall time on top of the profile's own
SERVICE_WAIT_MARGIN_S = 30.0
EXECUTOR_THREADS = 4              # diagnostics, commands, reentrant services (run_profile waits in one), evaluate


def load_sim_pattern(pattern: str, design: dict[str, float]) -> CreasePattern:
    """The pattern to simulate: a design family's generator at ``design``, else a pattern file.

    Raises PatternError (bad file or design) or FileNotFoundError naming the pattern parameter.
    """
    family = family_for_pattern(pattern)
    if family is not None:
        return family.build(**design)
    path = resolve_pattern(pattern)
    if not path.exists():
        raise FileNotFoundError(f"parameter 'pattern': '{pattern}' is neither a pattern file nor a built-in "
                                f"pattern (built-in: {', '.join(builtin_patterns())})")
    return load_any(path)


# --- parameters -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimNodeConfig:
    """The node's parameters, declared once.

    pattern: pattern file or built-in name. preset: accuracy preset (``origami_ros.model.presets``).
    real_time_factor: sim seconds per wall second (1.0 paced; 0 as fast as possible).
    publish_rate_hz: joint_states, wall-clock Hz. flex_rate_hz: flex_state, flex_markers and
    object_poses and object_markers, wall-clock Hz. clock_rate_hz: /clock, wall-clock Hz (capped at
    MAX_CLOCK_RATE_HZ). publish_clock: publish /clock (false on evaluation-only nodes, so the
    graph has one clock). publish_tf: publish /tf (false on evaluation-only nodes: their frames
    would collide with the live node's).
    step_count: steps advanced by one ``step`` call. episode_seconds: ``evaluate`` length, s
    (0: the pattern's task length). start_paused: begin paused (an evaluation-only node, such as
    those ``origami optimize --via-ros`` starts, leaves the CPU to ``evaluate``). design:
    ``design.<name>`` start values (empty unless the pattern is a design family).
    """

    pattern: str = "catapult"
    preset: str = "default"
    real_time_factor: float = 1.0
    publish_rate_hz: float = 100.0
    flex_rate_hz: float = 20.0
    clock_rate_hz: float = 100.0
    step_count: int = 100
    episode_seconds: float = 0.0
    start_paused: bool = False
    publish_clock: bool = True
    publish_tf: bool = True
    design: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.preset not in PRESET_NAMES:
            raise ValueError(f"parameter 'preset': unknown accuracy preset '{self.preset}'; "
                             f"known: {', '.join(PRESET_NAMES)}")
        if not (math.isfinite(self.real_time_factor) and self.real_time_factor >= 0):
            raise ValueError(f"parameter 'real_time_factor' must be >= 0 (0: as fast as possible), "
                             f"got {self.real_time_factor}")
        for name in ("publish_rate_hz", "flex_rate_hz", "clock_rate_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"parameter '{name}' must be a positive rate in Hz, got {value}")
        if self.step_count < 1:
            raise ValueError(f"parameter 'step_count' must be >= 1, got {self.step_count}")
        if not (math.isfinite(self.episode_seconds) and self.episode_seconds >= 0):
            raise ValueError(f"parameter 'episode_seconds' must be >= 0 s (0: the task's length), "
                             f"got {self.episode_seconds}")

    @classmethod
    def declare(cls, node: Node) -> "SimNodeConfig":
        """Declare every parameter on ``node`` (read-only except ``design.*``) and read them."""
        defaults = cls()
        values: dict[str, Any] = {}
        for name in ("pattern", "preset", "real_time_factor", "publish_rate_hz", "flex_rate_hz",
                     "clock_rate_hz", "step_count", "episode_seconds", "start_paused", "publish_clock",
                     "publish_tf"):
            default = getattr(defaults, name)
            # floats accept an integer override too (``-p real_time_factor:=0``)
            descriptor = ParameterDescriptor(read_only=True, description=_PARAMETER_HELP[name],
                                             dynamic_typing=isinstance(default, float))
            value = node.declare_parameter(name, default, descriptor).value
            values[name] = type(default)(value)
        design: dict[str, float] = {}
        family = family_for_pattern(values["pattern"])
        if family is not None:
            for parameter in family.parameters:
                name = DESIGN_PREFIX + parameter.name
                value = node.declare_parameter(name, parameter.default, design_descriptor(family, parameter.name)).value
                error = check_design_value(family, parameter.name, value)
                if error:
                    raise ValueError(error)
                design[parameter.name] = float(value)
        return cls(**values, design=design)


_PARAMETER_HELP = {
    "pattern": "pattern file or built-in name",
    "preset": f"accuracy preset: {', '.join(PRESET_NAMES)}",
    "real_time_factor": "sim s per wall s; 0 runs as fast as it can",
    "publish_rate_hz": "joint_states rate, wall-clock Hz",
    "flex_rate_hz": "flex_state, flex_markers and object_poses rate, wall-clock Hz",
    "clock_rate_hz": f"/clock rate, wall-clock Hz (capped at {MAX_CLOCK_RATE_HZ:g})",
    "step_count": "steps advanced by one step service call",
    "episode_seconds": "evaluate episode length, s; 0: the pattern's task length",
    "start_paused": "begin paused (set_pause false starts it)",
    "publish_clock": "publish /clock (the live node; false on evaluation-only nodes: one clock per graph)",
    "publish_tf": "publish /tf: world -> objects, motor horns, sheet (false on evaluation-only nodes)",
}


def design_descriptor(family: DesignFamily, name: str) -> ParameterDescriptor:
    """The descriptor of ``design.<name>``: the registry's range as ``floating_point_range`` (tools
    show a slider) and its unit and meaning as the description. Dynamically typed, so an integer
    override (``-p design.fold_angle_deg:=150``) is accepted: the node stores it as a double."""
    p = family.parameter(name)
    lo, hi = p.bounds
    return ParameterDescriptor(description=f"{family.name} design parameter, {p.unit}: {p.description}",
                               floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi, step=0.0)],
                               dynamic_typing=True)


def check_design_value(family: DesignFamily, name: str, value: Any) -> str:
    """'' when ``value`` is a valid ``design.<name>``, else the reason."""
    reason = family.problem(name, value)
    return f"{DESIGN_PREFIX}{reason}" if reason else ""


def jsonable(value: Any) -> Any:
    """Numpy scalars and arrays to plain JSON types (non-finite floats to None)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value if value is None or isinstance(value, str) else str(value)


PANEL_COLOURS = ((0.95, 0.55, 0.2), (0.3, 0.6, 0.9), (0.45, 0.8, 0.45), (0.85, 0.4, 0.7), (0.9, 0.85, 0.3),
                 (0.55, 0.45, 0.85))


class SimNode(Node):
    """The simulation node; see the module docstring for its interface."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.config = SimNodeConfig.declare(self)
        self.family = family_for_pattern(self.config.pattern)
        self._design = dict(self.config.design)           # current design.* values (under live.lock)
        self._design_logged = False                       # a design change was logged at info
        self._evaluate_design_logged = False              # an evaluate_design request was logged at info
        self._live_design = dict(self._design)            # design the live model was built with
        self.live = LiveSimulation(self._build(self._live_design), self.config.real_time_factor,
                                   start_paused=self.config.start_paused, on_divergence=self._on_divergence)
        self._rtf_sample = (time.perf_counter(), 0.0)
        self._measured_rtf = 0.0
        self._eval_cache: tuple[tuple, Simulation] | None = None
        self._state_messages: StateMessages | None = None
        self._clock_message = packed_or_plain(clock_message, 0)
        self._stop = threading.Event()
        self._wake = threading.Event()

        diagnostics = MutuallyExclusiveCallbackGroup()
        services = ReentrantCallbackGroup()
        evaluation = MutuallyExclusiveCallbackGroup()
        self._joint_pub = self.create_publisher(JointState, "joint_states", 10)
        self._flex_pub = self.create_publisher(PointCloud2, "flex_state", 10)
        self._marker_pub = self.create_publisher(MarkerArray, "flex_markers", 10)
        self._pose_pub = self.create_publisher(PoseArray, "object_poses", 10)
        self._object_marker_pub = self.create_publisher(MarkerArray, "object_markers", 10)
        self._clock_pub = self.create_publisher(Clock, "/clock", 10) if self.config.publish_clock else None
        self._tf_pub = self.create_publisher(TFMessage, TF_TOPIC, tf_qos()) \
            if self.config.publish_tf and TFMessage is not None else None
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # commands in their own exclusive group: applied one at a time, in the order they came
        self.create_subscription(Float64MultiArray, "commands", self._on_commands, 10,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(Trigger, "reset", self._on_reset, callback_group=services)
        self.create_service(SetBool, "set_pause", self._on_set_pause, callback_group=services)
        self.create_service(Trigger, "step", self._on_step, callback_group=services)
        self.create_service(Trigger, "run_profile", self._on_run_profile, callback_group=services)
        self.create_service(Trigger, "evaluate", self._on_evaluate, callback_group=evaluation)
        # the same group: one episode at a time, and a queued evaluate_design waits in DDS, not here
        self.create_service(SetParametersAtomically, "evaluate_design", self._on_evaluate_design,
                            callback_group=evaluation)
        # the physics thread publishes every topic when its period is due (wall clock): an executor
        # timer costs about a millisecond of Python per wake-up, ten times what a publish does
        self._periods = {"joints": 1.0 / self.config.publish_rate_hz, "flex": 1.0 / self.config.flex_rate_hz}
        if self._clock_pub is not None:
            self._periods["clock"] = 1.0 / min(self.config.clock_rate_hz, MAX_CLOCK_RATE_HZ)
        self._due = {name: 0.0 for name in self._periods}
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, callback_group=diagnostics)
        # an integer override was declared as given (dynamic typing): store it as the double it means
        for name, value in self._design.items():
            if self.get_parameter(DESIGN_PREFIX + name).type_ != Parameter.Type.DOUBLE:
                self.set_parameters([Parameter(DESIGN_PREFIX + name, Parameter.Type.DOUBLE, value)])
        self.add_pre_set_parameters_callback(self._as_doubles)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self.context.on_shutdown(self._stop.set)  # SIGINT: stop stepping and publishing at once
        # the physics thread builds the state messages; this thread hands them to DDS
        self._sender = Sender("sim_node publishing", lambda: self._stop.is_set() or not self.context.ok(),
                              lambda text: self.get_logger().error(text))
        self._thread = threading.Thread(target=self._physics_loop, name="sim_node physics", daemon=True)
        self._thread.start()
        design = f", design {self._design}" if self._design else ""
        sim = self.live.sim
        self.get_logger().info(
            f"simulating '{sim.pattern.name}' (preset {self.config.preset}, timestep {self.live.dt:g} s, "
            f"real_time_factor {self.config.real_time_factor:g}{design}); joints: {', '.join(sim.control_names)}")
        if self.config.publish_tf and TFMessage is None:
            self.get_logger().info("no /tf: tf2_msgs is not installed (the PyPI wheels lack it; a ROS install has "
                                   "it); object_markers names the objects")

    # --- model -----------------------------------------------------------------------------
    def _build(self, design: dict[str, float]) -> Simulation:
        return Simulation.from_preset(load_sim_pattern(self.config.pattern, design), self.config.preset)

    # --- physics thread ----------------------------------------------------------------------
    def _physics_loop(self) -> None:
        """Step the live simulation (LiveSimulation paces it) and publish what is due."""
        rtf = self.config.real_time_factor
        next_publish = 0.0
        while not self._stop.is_set():
            # a chunk ends by the next publish, so the topics keep their rates however slow a step is
            taken = self.live.advance_due(budget_s=next_publish)
            try:
                next_publish = self._publish_due()
            except _rclpy.RCLError:
                if self._stop.is_set() or not self.context.ok():
                    return  # SIGINT shut the context down under us: nothing left to publish to
                raise
            if self.live.paused:
                self._wake.wait(min(0.05, next_publish))
                self._wake.clear()
            elif taken == 0:
                time.sleep(min(0.002, self.live.dt / rtf if rtf > 0 else 0.002, next_publish))
            # else straight on: the other threads (publishing, services) take the interpreter lock
            # while mj_step runs without it, rather than in a handover here

    def _on_divergence(self, text: str) -> None:
        """LiveSimulation's divergence policy has run (reset and paused): log and report it."""
        self.get_logger().error(f"{text}; reset and paused (set_pause false resumes)")
        self._publish_diagnostics()

    # --- commands ----------------------------------------------------------------------------
    def _on_commands(self, msg: Float64MultiArray) -> None:
        try:
            targets = parse_commands(msg, self.live.sim.control_names)
        except ValueError as error:
            self.live.reject(str(error))
            self.get_logger().warning(f"commands rejected, not applied: {error}")
            return
        try:
            self.live.command(targets)
        except ValueError as error:
            self.get_logger().warning(f"commands rejected, not applied: {error}")

    # --- services ----------------------------------------------------------------------------
    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Reset the live simulation to its start pose (t = 0); rebuild it first when design.*
        changed. The pause state is kept. Refused while a profile runs, as on the hardware (the
        profile owns the motors until its reply)."""
        with self.live.lock:
            if self.live.profile is not None:
                response.success = False
                response.message = "reset: a run_profile is in progress; reset after its reply"
                return response
            rebuilt = ""
            if self._design != self._live_design:
                try:
                    sim = self._build(self._design)
                except (PatternError, ValueError) as error:
                    response.success = False
                    response.message = f"reset: the design {self._design} does not build: {error}"
                    return response
                self.live.replace(sim)
                self._live_design = dict(self._design)
                rebuilt = f"; model rebuilt for design {self._live_design}"
            else:
                self.live.reset()
            response.success = True
            response.message = f"reset to t=0 ({'paused' if self.live.paused else 'running'}){rebuilt}"
        return response

    def _on_set_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        """data=True pauses the physics, False resumes it (pacing restarts from now)."""
        with self.live.lock:
            was = self.live.set_paused(bool(request.data))
            paused = self.live.paused
            response.success = True
            response.message = f"{'paused' if paused else 'running'} at sim t={self.live.sim.time:.4f} s" + \
                ("" if was != paused else " (unchanged)")
        self._wake.set()
        return response

    def _on_step(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """While paused, advance exactly step_count steps (following an active profile); reply when done."""
        try:
            response.message = self.live.step(self.config.step_count)
            response.success = True
        except ValueError as error:
            response.success, response.message = False, str(error)
        return response

    def _on_run_profile(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Run the pattern's actuation profile from now; reply when it has finished (or failed)."""
        try:
            profile = self.live.start_profile()
        except ValueError as error:
            response.success, response.message = False, str(error)
            return response
        rtf = self.config.real_time_factor
        limit = SERVICE_WAIT_MARGIN_S + ((profile.end_s - profile.start_s) / rtf if rtf > 0 else 0.0)
        response.success, response.message = self.live.wait_profile(profile, limit, self._stop)
        return response

    def _on_evaluate(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """One episode of the task with the current design (``_evaluate``)."""
        with self.live.lock:
            design = dict(self._design)
        response.success, response.message = self._evaluate(design)
        return response

    def _on_evaluate_design(self, request: SetParametersAtomically.Request,
                            response: SetParametersAtomically.Response) -> SetParametersAtomically.Response:
        """One episode of the task with the design in the request, for this call only.

        The request's parameters are ``design.<name>`` values (double or integer, each in its range;
        a name not given takes the node's current value); the node's own design parameters are not
        changed, so optimizers sharing a node cannot change each other's designs, and a client may
        queue its next design while this one runs. ``result.successful`` and ``result.reason`` are
        ``evaluate``'s ``success`` and JSON ``message``; a refused request has ``successful`` false and
        the reason as a plain line (not JSON), and runs nothing.
        """
        design, refusal = self._requested_design(request.parameters)
        if refusal:
            response.result = SetParametersResult(successful=False, reason=refusal)
            return response
        if not self._evaluate_design_logged:  # the first at info; a study sends one per evaluation
            self._evaluate_design_logged = True
            self.get_logger().info(f"evaluate_design: first request, design {design} (later ones are not logged)")
        success, message = self._evaluate(design)
        response.result = SetParametersResult(successful=success, reason=message)
        return response

    def _requested_design(self, parameters) -> tuple[dict[str, float], str]:
        """The design of an ``evaluate_design`` request (rcl_interfaces/Parameter messages over the
        node's current design) and '', or ({}, the reason naming the parameter) when it is refused."""
        if self.family is None:
            return {}, f"evaluate_design: pattern '{self.config.pattern}' has no design parameters"
        with self.live.lock:
            design = dict(self._design)
        given = set()
        for message in parameters:
            try:
                value = Parameter.from_parameter_msg(message).value
            except ValueError:  # a type number rclpy does not know
                return {}, f"evaluate_design: {message.name} has an unknown parameter type {message.value.type}"
            name = message.name.removeprefix(DESIGN_PREFIX)
            error = check_design_value(self.family, name, value) if name != message.name \
                else f"'{message.name}' is not a design parameter (they are {DESIGN_PREFIX}<name>)"
            if not error and name in given:
                error = f"{message.name} is given twice"
            if error:
                return {}, f"evaluate_design: {error}"
            given.add(name)
            design[name] = float(value)
        return design, ""

    def _evaluate(self, design: dict[str, float]) -> tuple[bool, str]:
        """One episode of the task with ``design`` on a separate Simulation (cached per design);
        returns (success: the episode ran without diverging, the reply's JSON).

        The JSON: for the catapult family an ``Evaluation.to_dict()`` (scored by
        ``optimize.objective.score_throw``, the same rule as in-process), with the node's context
        beside it: ``pattern``, ``design``, ``metrics`` (the task's read-outs), ``rebuilt``, ``steps``,
        ``episode_wall_time_s``, ``max_edge_strain``, ``warnings``. Other patterns carry the context
        with ``stable``, ``sim_time_s``, ``wall_time_s`` and ``error``.
        """
        start = time.perf_counter()
        key = tuple(sorted(design.items()))
        context: dict[str, Any] = {"pattern": self.config.pattern, "design": design, "preset": self.config.preset}
        rebuilt = self._eval_cache is None or self._eval_cache[0] != key
        try:
            if rebuilt:
                self._eval_cache = None
                self._eval_cache = (key, self._build(design))
            sim = self._eval_cache[1]
            seconds = self.config.episode_seconds or None
            report = run_episode(sim, seconds, controller=controller_for(sim.pattern), until_decided=True)
        except Exception as error:  # noqa: BLE001 - a design that does not build or run is a failed episode
            self._eval_cache = None
            reason = f"{type(error).__name__}: {error}"
            self.get_logger().error(f"evaluate with design {design}: {reason}")
            context.update(metrics={}, stable=False, sim_time_s=0.0, rebuilt=rebuilt, error=reason)
            if self._is_throw_study():
                context.update(failed_throw(design, self.config.preset, reason, time.perf_counter() - start).to_dict())
            context["wall_time_s"] = time.perf_counter() - start
            return False, json.dumps(jsonable(context))
        if not report.stable:
            self._eval_cache = None  # the diverged instance is dropped; the next evaluate builds afresh
            self.live.count_divergence(f"evaluate {report.divergence}")
            self.get_logger().error(f"evaluate with design {design}: diverged: {report.divergence}")
            self._publish_diagnostics()
        context.update(metrics=report.metric_values(), stable=report.stable, sim_time_s=report.seconds, steps=report.steps,
                       episode_wall_time_s=report.wall_time_s, rebuilt=rebuilt,
                       max_edge_strain=report.max_edge_strain, warnings=report.warnings,
                       error="" if report.stable else f"diverged: {report.divergence}")
        if self._is_throw_study():
            context.update(score_throw(design, report, self.config.preset, time.perf_counter() - start).to_dict())
        context.setdefault("wall_time_s", time.perf_counter() - start)
        return bool(context["stable"]), json.dumps(jsonable(context))

    def _is_throw_study(self) -> bool:
        """The catapult family: its evaluations are the design study's Evaluations."""
        return self.family is CATAPULT

    # --- parameters --------------------------------------------------------------------------
    def _as_doubles(self, parameters: list[Parameter]) -> list[Parameter]:
        """An integer set to a design.* parameter becomes the double it means (the type stays double)."""
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.name.startswith(DESIGN_PREFIX) and p.type_ == Parameter.Type.INTEGER else p
                for p in parameters]

    def _check_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        for p in parameters:
            if not p.name.startswith(DESIGN_PREFIX):
                continue
            if self.family is None:
                return SetParametersResult(successful=False, reason=f"{p.name}: pattern '{self.config.pattern}' "
                                                                    f"has no design parameters")
            error = check_design_value(self.family, p.name[len(DESIGN_PREFIX):], p.value)
            if error:
                return SetParametersResult(successful=False, reason=error)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        with self.live.lock:
            for p in parameters:
                if p.name.startswith(DESIGN_PREFIX):
                    self._design[p.name[len(DESIGN_PREFIX):]] = float(p.value)
            changed = self._design != self._live_design
        if changed:
            # the first change at info, the rest at debug: a study sends one per evaluation, and an
            # info line (console and /rosout) costs half of a set_parameters round trip
            text = f"design now {self._design}: evaluate uses it; the live model is rebuilt at the next reset"
            if self._design_logged:
                self.get_logger().debug(text)
            else:
                self._design_logged = True
                self.get_logger().info(text + " (later changes are logged at debug level)")

    # --- publishing --------------------------------------------------------------------------
    def _publish_due(self) -> float:
        """Publish each topic whose period has come round (wall clock, physics thread); returns
        the wall seconds until the next one is due. /tf goes with joint_states (the state rate)."""
        now = time.monotonic()
        publishers = {"joints": self._publish_joints, "flex": self._publish_flex, "clock": self._publish_clock}
        for name, period in self._periods.items():
            if now >= self._due[name]:
                # next slot on the period grid; after a stall start afresh rather than burst
                self._due[name] = max(self._due[name] + period, now)
                publishers[name]()
        return max(0.0, min(self._due.values()) - time.monotonic())

    def _packed(self, sim: Simulation) -> "StateMessages":
        """The state topics' packed messages for ``sim`` (made again when a rebuild swapped it)."""
        if self._state_messages is None or self._state_messages.sim is not sim:
            self._state_messages = StateMessages(sim)
            if self._state_messages.unpacked:
                self.get_logger().warning(f"publishing some state topics unpacked: {self._state_messages.unpacked}")
        return self._state_messages

    def _publish_joints(self) -> None:
        """joint_states (and /tf) at the state rate; nothing is built for a topic nobody subscribes to."""
        joints, tf = _wanted(self._joint_pub), self._tf_pub is not None and _wanted(self._tf_pub)
        if not (joints or tf):
            return
        with self.live.lock:
            sim = self.live.sim
            t = sim.time
            packed = self._packed(sim)
            values = StateMessages.joint_values(sim) if joints else None
            frames = scene_frames(sim) if tf else []
        if joints:
            self._sender.send(self._joint_pub, packed.joints.pack(t, values))
        if tf:
            self._sender.send(self._tf_pub, tf_message([transform_stamped(WORLD_FRAME, f.name, f.position,
                                                                          f.quaternion, t) for f in frames]))

    def _publish_flex(self) -> None:
        """flex_state, flex_markers, object_poses and object_markers, with one stamp."""
        wanted = [_wanted(p) for p in (self._flex_pub, self._marker_pub, self._pose_pub, self._object_marker_pub)]
        if not any(wanted):
            return
        with self.live.lock:
            sim = self.live.sim
            t = sim.time
            packed = self._packed(sim)
            vertices = sim.flex_vertices()
            triangles = StateMessages.triangle_values(sim) if wanted[1] else None
            objects = StateMessages.object_values(sim) if wanted[2] or wanted[3] else None
        if wanted[0]:
            # a non-finite vertex makes the cloud not dense, a field the packed layout holds fixed
            finite = bool(np.isfinite(vertices).all())
            self._sender.send(self._flex_pub, packed.cloud.pack(t, vertices) if finite else
                              point_cloud_msg(vertices, t, WORLD_FRAME))
        if wanted[1]:
            self._sender.send(self._marker_pub, packed.panels.pack(t, triangles))
        if wanted[2]:
            self._sender.send(self._pose_pub, packed.poses.pack(t, objects))
        if wanted[3]:
            self._sender.send(self._object_marker_pub, packed.object_markers.pack(t, objects))

    def _publish_clock(self) -> None:
        """/clock: the live sim time (back to 0 after a reset)."""
        with self.live.lock:
            t = self.live.sim.time
        if _wanted(self._clock_pub):
            self._sender.send(self._clock_pub, self._clock_message.pack(t))

    def _publish_diagnostics(self) -> None:
        live = self.live
        with live.lock:
            now = time.perf_counter()
            wall0, stepped0 = self._rtf_sample
            if now - wall0 >= 0.5 * DIAGNOSTICS_PERIOD_S:
                self._measured_rtf = (live.stepped_s - stepped0) / (now - wall0)
                self._rtf_sample = (now, live.stepped_s)
            if live.diverged:
                level, text = ERROR, f"{live.last_divergence}; reset and paused"
            elif live.paused:
                level, text = OK, "paused"
            else:
                target = self.config.real_time_factor
                slow = target > 0 and self._measured_rtf < 0.8 * target
                level = WARN if slow else OK
                text = f"running at real-time factor {self._measured_rtf:.2f}" + \
                       (f" (asked for {target:g})" if slow else "")
            values = {
                **interface_values("sim", live.sim.control_names, live.rejected, live.last_rejection),
                "real_time_factor": f"{self._measured_rtf:.4f}",
                "real_time_factor_target": f"{self.config.real_time_factor:g}",
                "sim_time_s": f"{live.sim.time:.6f}",
                "stepped_sim_s": f"{live.stepped_s:.6f}",
                "paused": str(live.paused).lower(),
                "stable": str(not live.diverged).lower(),
                "divergences": str(live.divergences),
                "last_divergence": live.last_divergence,
                "pattern": live.sim.pattern.name,
                "preset": self.config.preset,
                "design": json.dumps(self._live_design),
            }
            t = live.sim.time
        status = diagnostic_status(diagnostic_name(self.get_fully_qualified_name(), INTERFACE_STATUS), level, text,
                                   values, hardware_id="mujoco")
        try:
            self._diag_pub.publish(diagnostic_array([status], t))
        except _rclpy.RCLError:
            if self.context.ok():
                raise  # shutting down (SIGINT) is the only time a publish may fail

    def destroy_node(self) -> None:
        """Stop the physics thread (and any waiting run_profile) before the node goes."""
        self._stop.set()
        self._wake.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self._sender.close()
        super().destroy_node()


def panel_markers(panels: list[tuple[str, np.ndarray]], time_s: float) -> MarkerArray:
    """One TRIANGLE_LIST marker per panel from (name, (T, 3, 3) corners in m), frame ``world``."""
    out = MarkerArray()
    for i, (name, triangles) in enumerate(panels):
        marker = Marker(header=_world_header(time_s), ns=name, id=i,
                        type=Marker.TRIANGLE_LIST, action=Marker.ADD)
        marker.pose.orientation.w = 1.0
        marker.scale.x = marker.scale.y = marker.scale.z = 1.0
        r, g, b = PANEL_COLOURS[i % len(PANEL_COLOURS)]
        marker.color = ColorRGBA(r=r, g=g, b=b, a=0.9)
        marker.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in triangles.reshape(-1, 3)]
        out.markers.append(marker)
    return out


def _wanted(publisher) -> bool:
    """Whether anyone subscribes: a message nobody receives is not built (nor sent)."""
    return publisher.get_subscription_count() > 0


def clock_message(time_s: float, values: np.ndarray | None = None) -> Clock:
    """/clock at ``time_s`` (sim s)."""
    return Clock(clock=stamp(time_s))


def object_poses(objects: list[tuple[SceneObject, Pose]], header: Header) -> PoseArray:
    """The scene's rigid bodies in pattern order."""
    return PoseArray(header=header, poses=[pose for _, pose in objects])


class StateMessages:
    """The state topics of one Simulation as ``ros.packed.PackedMessage``s: built once per model
    by the same functions the topics are defined by (``joint_state_msg``, ``point_cloud_msg``,
    ``panel_markers``, ``object_poses``, ``object_markers``, ``clock_message``), then only their
    numbers and stamps change. The ``*_values`` read-outs give each one's values, in its order."""

    def __init__(self, sim: Simulation):
        self.sim = sim
        names = list(sim.control_names)
        n = len(names)
        panels = [(name, triangles.shape) for name, triangles in sim.panel_triangles()]
        ends = np.cumsum([0] + [int(np.prod(shape)) for _, shape in panels])
        objects = list(sim.pattern.objects)

        def with_poses(values: np.ndarray) -> list[tuple[SceneObject, Pose]]:
            return [(o, _pose(values[7 * i:7 * i + 3], values[7 * i + 3:7 * i + 7])) for i, o in enumerate(objects)]

        self.joints = packed_or_plain(lambda t, v: joint_state_msg(names, v[:n], v[n:2 * n], t, efforts=v[2 * n:]),
                                      3 * n)
        self.cloud = packed_or_plain(lambda t, v: point_cloud_msg(v.reshape(-1, 3), t, WORLD_FRAME),
                                     sim.flex_vertices().size, np.float32)
        self.panels = packed_or_plain(lambda t, v: panel_markers(
            [(name, v[a:b].reshape(shape)) for (name, shape), a, b in zip(panels, ends[:-1], ends[1:])], t), ends[-1])
        self.poses = packed_or_plain(lambda t, v: object_poses(with_poses(v), _world_header(t)), 7 * len(objects))
        self.object_markers = packed_or_plain(lambda t, v: object_markers(with_poses(v), _world_header(t)),
                                              7 * len(objects))
        plain = [m.reason for m in (self.joints, self.cloud, self.panels, self.poses, self.object_markers)
                 if isinstance(m, PlainMessage)]
        self.unpacked = "; ".join(plain)     # why a topic is built the slow way ('' when none is)

    @staticmethod
    def joint_values(sim: Simulation) -> np.ndarray:
        """(3N,) positions, velocities, efforts of the controls (``joint_states``' order)."""
        return np.concatenate([sim.joint_positions(), sim.joint_velocities(), joint_efforts(sim)])

    @staticmethod
    def triangle_values(sim: Simulation) -> np.ndarray:
        """Every panel's triangle corners, panel by panel, m."""
        return np.concatenate([triangles.reshape(-1) for _, triangles in sim.panel_triangles()])

    @staticmethod
    def object_values(sim: Simulation) -> np.ndarray:
        """(7 O,) each object's position (3, m) and quaternion (4, w x y z), pattern order."""
        return np.array([v for o in sim.pattern.objects
                         for v in (*sim.object_position(o.name), *sim.object_quaternion(o.name))], dtype=float)


def _world_header(time_s: float) -> Header:
    return Header(stamp=stamp(time_s), frame_id=WORLD_FRAME)


def _pose(position: np.ndarray, quaternion_wxyz: np.ndarray) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = (float(v) for v in quaternion_wxyz)
    return pose


OBJECT_COLOUR = ColorRGBA(r=0.85, g=0.2, b=0.2, a=1.0)


def object_markers(objects: list[tuple[SceneObject, Pose]], header: Header) -> MarkerArray:
    """One marker per scene object, pattern order: ``ns`` = the object's name, its shape (SPHERE or
    CUBE) and full size in m, at its pose."""
    out = MarkerArray()
    for i, (obj, pose) in enumerate(objects):
        sphere = obj.shape == "sphere"
        marker = Marker(header=header, ns=obj.name, id=i, type=Marker.SPHERE if sphere else Marker.CUBE,
                        action=Marker.ADD, pose=pose, color=OBJECT_COLOUR)
        marker.scale.x, marker.scale.y, marker.scale.z = (2.0 * obj.size[0],) * 3 if sphere else \
            (2.0 * float(v) for v in obj.size)
        out.markers.append(marker)
    return out


def main(args: list[str] | None = None) -> int:
    """Run the sim node until SIGINT; 0 on a clean stop, 2 when the parameters or pattern are wrong."""
    try:
        return spin_node(SimNode, args, threads=EXECUTOR_THREADS)
    except (PatternError, ValueError, KeyError, FileNotFoundError) as error:
        print(f"sim_node: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
