"""sim_node over real DDS: the node in a subprocess, a test-side rclpy node here, an isolated domain.

The catapult node runs flat out (real_time_factor 0) for the whole module; the tests share it and
run in file order (pause and step, reset, profile, evaluate, design change, SIGINT last). A second
node, namespaced, simulates a test-only pattern whose actuators are far too stiff for the timestep:
idle it is fine, a valid command flings its sphere at kilometres per second within a few steps.
"""

from __future__ import annotations

import json
import math
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PoseArray  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState, PointCloud2  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from origami_ros.resources import builtin_patterns, config_dir, patterns_dir  # noqa: E402
from origami_ros.ros.probe import close_probe, open_probe, spin_until_shutdown
from ros_harness import REPO, NodeProcess, call_service, domain_for_this_run, wait_for  # noqa: E402

STEP_COUNT = 100
TIMESTEP_S = 0.0005          # the default preset's step
START_S = 30.0               # node start and discovery on a loaded 2-core machine
SERVICE_S = 30.0
THROW_DEG = 75.0


def _t(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


class Listener:
    """The test-side node: latest message per topic, service calls with bounded waits."""

    def __init__(self, domain: int, namespace: str = ""):
        self.context, self.node, self.executor = open_probe("sim_node_test", domain)
        self.latest: dict[str, object] = {}
        self.joint_stamps: list[float] = []
        self.joint_efforts: list[list[float]] = []
        self.counts: dict[str, int] = {}
        self.diagnostics: list = []
        self._lock = threading.Lock()
        for topic, kind in (("joint_states", JointState), ("flex_state", PointCloud2), ("flex_markers", MarkerArray),
                            ("object_poses", PoseArray), ("/clock", Clock), ("/diagnostics", DiagnosticArray),
                            ("unstable/joint_states", JointState), ("object_markers", MarkerArray)):
            self.node.create_subscription(kind, topic, self._store(topic), 10)
        self.commands = self.node.create_publisher(Float64MultiArray, "commands", 10)
        self.unstable_commands = self.node.create_publisher(Float64MultiArray, "unstable/commands", 10)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        spin_until_shutdown(self.context, self.executor)

    def _store(self, topic: str):
        def callback(msg) -> None:
            with self._lock:
                self.latest[topic] = msg
                self.counts[topic] = self.counts.get(topic, 0) + 1
                if topic == "joint_states":
                    self.joint_stamps.append(_t(msg.header.stamp))
                    self.joint_efforts.append(list(msg.effort))
                if topic == "/diagnostics":
                    self.diagnostics.extend(msg.status)
        return callback

    def get(self, topic: str):
        with self._lock:
            return self.latest.get(topic)

    def wait_message(self, topic: str, timeout: float = START_S, predicate=lambda m: True):
        found = {}

        def ready() -> bool:
            msg = self.get(topic)
            if msg is not None and predicate(msg):
                found["msg"] = msg
                return True
            return False

        wait_for(ready, timeout, what=f"a message on {topic}")
        return found["msg"]

    def call(self, kind, name: str, request, timeout: float = SERVICE_S):
        return call_service(self.node, kind, name, request, timeout)

    def trigger(self, name: str, timeout: float = SERVICE_S) -> Trigger.Response:
        return self.call(Trigger, name, Trigger.Request(), timeout)

    def pause(self, paused: bool, prefix: str = "") -> SetBool.Response:
        return self.call(SetBool, f"{prefix}set_pause", SetBool.Request(data=paused))

    def set_design(self, name: str, value: float) -> SetParameters.Response:
        parameter = ParameterMsg(name=f"design.{name}",
                                 value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
        return self.call(SetParameters, "sim_node/set_parameters", SetParameters.Request(parameters=[parameter]))

    def status(self, name: str, predicate=lambda s: True, timeout: float = 10.0):
        found = {}

        def ready() -> bool:
            with self._lock:
                for s in reversed(self.diagnostics):
                    if s.name.startswith(name) and predicate(s):
                        found["s"] = s
                        return True
            return False

        wait_for(ready, timeout, what=f"a /diagnostics status of {name}")
        return found["s"]

    def wait_joint_stamp(self, t: float, timeout: float = 10.0, after: int = 0) -> int:
        """Wait for a joint_states message stamped ``t`` s (to 0.1 us, far below a step) at index
        ``after`` or later in ``joint_stamps``; its index."""
        found = {"checked": after - 1}

        def ready() -> bool:
            with self._lock:
                for i in range(len(self.joint_stamps) - 1, found["checked"], -1):
                    if abs(self.joint_stamps[i] - t) < 1e-7:
                        found["i"] = i
                        return True
                found["checked"] = len(self.joint_stamps) - 1
            return False

        wait_for(ready, timeout, what=f"joint_states stamped {t} s")
        return found["i"]

    def close(self) -> None:
        close_probe(self.context, self.node, self.executor)
        self._thread.join(timeout=5)


def values(status) -> dict:
    return {kv.key: kv.value for kv in status.values}


@pytest.fixture(scope="module")
def domain() -> int:
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return domain_for_this_run(100)


@pytest.fixture(scope="module")
def sim_node(domain, tmp_path_factory):
    log = tmp_path_factory.mktemp("sim_node") / "sim_node.log"
    proc = NodeProcess("origami_ros.nodes.sim_node",
                       ["--ros-args", "--params-file", str(REPO / "config" / "sim_catapult.yaml"),
                        "-p", "pattern:=catapult", "-p", "real_time_factor:=0", "-p", f"step_count:={STEP_COUNT}"],
                       domain, log)
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def ros(domain, sim_node):
    listener = Listener(domain)
    try:
        listener.wait_message("joint_states")
    except TimeoutError:
        listener.close()
        raise AssertionError(f"sim_node sent no joint_states; its output:\n{sim_node.output()}")
    yield listener
    listener.close()


@pytest.fixture(scope="module")
def catapult_sim():
    from origami_ros.designs.catapult import catapult
    from origami_ros.sim import Simulation

    return Simulation.from_preset(catapult(), "default")


def test_every_config_names_a_pattern_and_known_parameters():
    known = {"pattern", "preset", "real_time_factor", "publish_rate_hz", "flex_rate_hz", "clock_rate_hz",
             "step_count", "episode_seconds", "design"}
    for name in builtin_patterns():
        data = yaml.safe_load((config_dir() / f"sim_{name}.yaml").read_text())
        params = data["sim_node"]["ros__parameters"]
        assert params["pattern"] == name and (patterns_dir() / f"{name}.yaml").exists()
        assert set(params) <= known, f"sim_{name}.yaml: unknown {set(params) - known}"


def test_packed_state_messages_read_back_as_the_messages_they_stand_for():
    """The node publishes its state topics as packed bytes (ros.packed): read back, each is the
    message the topic is defined by, built the ordinary way from the same state."""
    from rclpy.serialization import deserialize_message, serialize_message

    from origami_ros.designs.catapult import catapult
    from origami_ros.nodes.sim_node import (WORLD_FRAME, StateMessages, _pose, _world_header, clock_message,
                                            object_markers, panel_markers)
    from origami_ros.ros.messages import joint_state_msg, point_cloud_msg
    from origami_ros.ros.packed import PackedMessage
    from origami_ros.sim import Simulation
    from origami_ros.sim.live import joint_efforts

    sim = Simulation.from_preset(catapult(), "default")
    # several in a row: each serialization leaves the last one's bytes (sentinels) in CDR's padding
    every = [StateMessages(sim) for _ in range(4)]
    assert all(not p.unpacked for p in every)
    packed = every[-1]
    clock = PackedMessage(clock_message, 0)
    sim.data.ctrl[:] = 0.3                          # a state in motion: every value differs from the start
    sim.step(150)
    t = sim.time
    objects = [(o, _pose(sim.object_position(o.name), sim.object_quaternion(o.name))) for o in sim.pattern.objects]
    expected = {
        "joints": joint_state_msg(sim.control_names, sim.joint_positions(), sim.joint_velocities(), t,
                                  efforts=joint_efforts(sim)),
        "cloud": point_cloud_msg(sim.flex_vertices(), t, WORLD_FRAME),
        "panels": panel_markers(sim.panel_triangles(), t),
        "poses": PoseArray(header=_world_header(t), poses=[pose for _, pose in objects]),
        "object_markers": object_markers(objects, _world_header(t)),
    }
    got = {
        "joints": packed.joints.pack(t, StateMessages.joint_values(sim)),
        "cloud": packed.cloud.pack(t, sim.flex_vertices()),
        "panels": packed.panels.pack(t, StateMessages.triangle_values(sim)),
        "poses": packed.poses.pack(t, StateMessages.object_values(sim)),
        "object_markers": packed.object_markers.pack(t, StateMessages.object_values(sim)),
    }
    for name, message in expected.items():
        # both read back, so float32 fields (colours) compare as what travels
        assert deserialize_message(got[name], type(message)) == \
            deserialize_message(serialize_message(message), type(message)), name
    assert deserialize_message(clock.pack(t), Clock) == Clock(clock=_world_header(t).stamp)
    assert t > 0.05 and abs(expected["joints"].position[0]) > 1e-3


def test_a_layout_the_sentinels_cannot_find_is_refused():
    from origami_ros.ros.messages import stamp
    from origami_ros.ros.packed import PackedMessage

    with pytest.raises(ValueError, match="value 0 occurs 0 times"):      # a build that drops its values
        PackedMessage(lambda t, v: Clock(clock=stamp(t)), 1)
    with pytest.raises(ValueError, match="no header carries"):           # a build that ignores the time
        PackedMessage(lambda t, v: Clock(), 0)


def test_the_sender_publishes_in_order_and_drops_the_newest_past_its_backlog():
    from origami_ros.ros.sender import MAX_BACKLOG, Sender

    entered, release, published = threading.Event(), threading.Event(), []

    class Gate:
        topic_name = "gate"

        def publish(self, message):
            entered.set()
            assert release.wait(10.0)
            published.append(message)

    sender = Sender("test sender", lambda: False, lambda text: None)
    sender.send(Gate(), 0)
    assert entered.wait(10.0)                    # the thread holds message 0; the queue is empty
    for i in range(1, MAX_BACKLOG + 6):
        sender.send(Gate(), i)
    release.set()
    sender.close()
    assert published == list(range(MAX_BACKLOG + 1)) and sender.dropped == 5


def test_topics_have_the_promised_names_types_and_sizes(ros, catapult_sim):
    joints = ros.wait_message("joint_states")
    assert list(joints.name) == ["left_motor", "right_motor"]
    assert len(joints.position) == len(joints.velocity) == 2
    cloud = ros.wait_message("flex_state")
    assert cloud.width * cloud.height == catapult_sim.flex_vertices().shape[0] and cloud.header.frame_id == "world"
    markers = ros.wait_message("flex_markers")
    panels = catapult_sim.panel_triangles()
    assert len(markers.markers) == len(panels)
    for marker, (_, triangles) in zip(markers.markers, panels):
        assert marker.type == Marker.TRIANGLE_LIST and marker.header.frame_id == "world"
        assert len(marker.points) == triangles.shape[0] * 3
    assert len(ros.wait_message("object_poses").poses) == 1
    first = _t(ros.wait_message("/clock").clock)
    ros.wait_message("/clock", 10.0, lambda m: _t(m.clock) > first)
    status = ros.status("/sim_node", lambda s: "real_time_factor" in values(s))
    assert float(values(status)["real_time_factor"]) > 0


def test_scene_frames_are_the_objects_horns_and_sheet(catapult_sim):
    from origami_ros.sim.live import horn_frame, scene_frames

    sim = catapult_sim
    sim.reset()
    sim.set_targets(np.array([0.5, 0.5]))
    sim.step(1200)                                       # 0.6 s: both horns have turned, at 2.09 rad/s, and stopped
    frames = {f.name: f for f in scene_frames(sim)}
    assert set(frames) == {"ball", horn_frame("left_motor"), horn_frame("right_motor"), "sheet"}
    assert frames["ball"].position == pytest.approx(sim.object_position("ball"))
    assert frames["ball"].quaternion == pytest.approx(sim.object_quaternion("ball"))
    # a horn's frame turns about its motor's axis by the joint angle
    for motor, angle in zip(sim.pattern.motors, sim.joint_positions()):
        quaternion = frames[horn_frame(motor.name)].quaternion
        expected = np.r_[math.cos(angle / 2), math.sin(angle / 2) * np.asarray(motor.axis)]
        assert quaternion == pytest.approx(expected, abs=1e-6)
        assert frames[horn_frame(motor.name)].position == pytest.approx(motor.pivot)
    assert frames["sheet"].position == pytest.approx(sim.sheet_centroid())


def test_joint_efforts_are_the_motor_torques(catapult_sim):
    from origami_ros.sim.live import joint_efforts

    sim = catapult_sim
    sim.reset()
    sim.set_targets(np.array([0.5, 0.5]))
    sim.step(20)                                         # 10 ms into the step: the motors work
    efforts = joint_efforts(sim)
    assert efforts.shape == (2,) and np.all(np.abs(efforts) > 0.01), efforts
    ids = [sim.model.actuator(f"motor_{name}").id for name in sim.control_names]
    # a hinge with gear 1: the joint's effort is the actuator's force, N m
    assert efforts == pytest.approx(sim.data.actuator_force[ids])


def test_object_markers_name_the_objects_at_their_poses(ros):
    ros.wait_message("object_markers")
    pair = {}

    def same_stamp() -> bool:
        # published right after object_poses, from the same read-out: a pair with one stamp
        with ros._lock:
            markers, poses = ros.latest["object_markers"], ros.latest.get("object_poses")
        pair.update(markers=markers, poses=poses)
        return poses is not None and poses.header.stamp == markers.markers[0].header.stamp

    wait_for(same_stamp, 10.0, interval=0.005, what="object_markers and object_poses of one moment")
    (marker,) = pair["markers"].markers
    assert (marker.ns, marker.type, marker.header.frame_id) == ("ball", Marker.SPHERE, "world")
    assert (marker.scale.x, marker.scale.y, marker.scale.z) == pytest.approx((0.02, 0.02, 0.02))
    assert pair["poses"].poses[0] == marker.pose


def test_a_scene_frame_becomes_a_transform_in_ros_order():
    from origami_ros.ros.messages import TFMessage, tf_message, transform_stamped

    # MuJoCo's quaternion is w, x, y, z; geometry_msgs' fields are named, so the order must map
    msg = transform_stamped("world", "ball", np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.5, -0.5, 0.5]), 1.25)
    t, r = msg.transform.translation, msg.transform.rotation
    assert (msg.header.frame_id, msg.child_frame_id) == ("world", "ball")
    assert (t.x, t.y, t.z, r.w, r.x, r.y, r.z) == (0.1, -0.2, 0.3, 0.5, 0.5, -0.5, 0.5)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 250_000_000)
    if TFMessage is None:
        with pytest.raises(RuntimeError, match="tf2_msgs is not installed"):
            tf_message([msg])
    else:
        assert list(tf_message([msg]).transforms) == [msg]


def test_tf_carries_world_to_the_ball_horns_and_sheet(ros):
    tf2_msgs = pytest.importorskip("tf2_msgs.msg", reason="tf2_msgs is not in the PyPI wheels: no /tf here")
    from origami_ros.ros.messages import tf_qos

    seen: dict[str, object] = {}
    ros.node.create_subscription(tf2_msgs.TFMessage, "/tf",
                                 lambda m: seen.update({t.child_frame_id: t for t in m.transforms}), tf_qos())
    wait_for(lambda: {"ball", "left_motor_horn", "right_motor_horn", "sheet"} <= set(seen), 10.0, what="/tf frames")
    assert all(t.header.frame_id == "world" for t in seen.values())
    assert seen["ball"].transform.translation.z > 0


def test_bad_commands_are_refused_and_never_applied(ros):
    assert ros.trigger("reset").success
    before = int(values(ros.status("/sim_node"))["commands_rejected"])
    for data in ([0.5], [float("nan"), 0.5], [1.45, 1.45]):   # wrong length, NaN, a 1.45 rad jump from 0
        ros.commands.publish(Float64MultiArray(data=data))
    status = ros.status("/sim_node", lambda s: int(values(s)["commands_rejected"]) >= before + 3)
    assert "jumps 1.45 rad" in values(status)["last_rejection"] and "max step 1.4 rad" in values(status)["last_rejection"]
    ros.commands.publish(Float64MultiArray(data=[2.5, 0.5]))   # above 90 deg
    status = ros.status("/sim_node", lambda s: int(values(s)["commands_rejected"]) >= before + 4)
    assert "outside its range" in values(status)["last_rejection"]
    # a state from 0.2 sim s after the node had refused them: a target of 2.5 rad, had it been
    # applied, would have moved the motors well past 5 deg by then
    after = float(values(status)["sim_time_s"]) + 0.2
    joints = ros.wait_message("joint_states", 10.0, lambda m: _t(m.header.stamp) >= after)
    assert np.abs(joints.position).max() < math.radians(5)
    ros.commands.publish(Float64MultiArray(data=[0.3, 0.3]))
    ros.wait_message("joint_states", 10.0, lambda m: np.allclose(m.position, 0.3, atol=0.03))


def test_pause_then_step_advances_exactly_step_count_steps(ros):
    assert ros.pause(True).success
    assert ros.trigger("reset").success
    with ros._lock:
        replied = len(ros.joint_stamps)
    # paused at t = 0 after the reply: every later state is stamped 0 until a step (a 0 stamp from
    # an earlier reset, while running, may still sit in the list before this index)
    since = ros.wait_joint_stamp(0.0, after=replied)
    for k in (1, 2):
        reply = ros.trigger("step")
        assert reply.success, reply.message
        # exactly k * step_count steps: a free-running or over-stepping node never shows this stamp
        ros.wait_joint_stamp(k * STEP_COUNT * TIMESTEP_S)
    with ros._lock:
        stamps = ros.joint_stamps[since:]
    steps = {round(t / TIMESTEP_S) for t in stamps}
    assert steps == {0, STEP_COUNT, 2 * STEP_COUNT}, "paused at t = 0, the node moved only by step"
    assert ros.pause(False).success
    assert not ros.trigger("step").success, "step must refuse while running"


def test_clock_follows_clock_rate_hz(tmp_path):
    """A node in a domain of its own with /clock at 25 Hz. The node never publishes faster than
    its rate (each message waits for its slot on a wall-clock grid), so N messages span at least
    about N / 25 s however loaded the machine is; at the default 100 Hz they would come 4 times as
    fast. One-sided on purpose: load may slow /clock down, never speed it up."""
    clock_hz, messages, slack = 25.0, 30, 3
    domain = domain_for_this_run(101)
    node = NodeProcess("origami_ros.nodes.sim_node",
                       ["--ros-args", "-p", "pattern:=two_panel_fold", "-p", f"clock_rate_hz:={clock_hz}"],
                       domain, tmp_path / "clock.log")
    context, probe, executor = open_probe("clock_rate_test", domain)
    received: list[float] = []
    probe.create_subscription(Clock, "/clock", lambda _m: received.append(time.monotonic()), 100)
    spinner = threading.Thread(target=spin_until_shutdown, args=(context, executor), daemon=True)
    spinner.start()
    try:
        wait_for(lambda: len(received) >= messages, START_S, what=f"{messages} /clock messages; log:\n{node.output()}")
        arrivals = list(received[:messages])
    finally:
        close_probe(context, probe, executor)
        spinner.join(timeout=5)
        code = node.stop()
    span = arrivals[-1] - arrivals[0]
    assert span >= (messages - 1 - slack) / clock_hz, f"{messages} /clock messages in {span:.3f} s"
    assert code == 0, node.output()


def test_run_profile_turns_both_motors_75_degrees(ros):
    assert ros.trigger("reset").success
    with ros._lock:
        since = len(ros.joint_efforts)
    reply = ros.trigger("run_profile", 60.0)
    assert reply.success, reply.message
    with ros._lock:
        efforts = ros.joint_efforts[since:]
    # joint_states carry the motors' torque (N m) while they push the sheet through the throw
    assert efforts and all(len(e) == 2 for e in efforts)
    assert max(abs(v) for e in efforts for v in e) > 1e-4, "no effort while the motors pushed"
    assert "75.0" in reply.message
    # the profile is over: both motors hold 75 deg (read right after the reply), a loaded horn under
    # position P control a few degrees short (test_motor_model.py checks the P law's balance)
    joints = ros.wait_message("joint_states", 5.0)
    assert np.degrees(joints.position) == pytest.approx([THROW_DEG, THROW_DEG], abs=4.0)


def test_evaluate_scores_the_default_catapult_the_same_twice(ros):
    from origami_ros.designs import CATAPULT
    from origami_ros.optimize.objective import Evaluation, evaluate

    DEFAULT_DESIGN = CATAPULT.design({})

    ros.wait_message("joint_states", 5.0)
    with ros._lock:
        published_before = len(ros.joint_stamps)
    first = json.loads(ros.trigger("evaluate", 60.0).message)
    second = json.loads(ros.trigger("evaluate", 60.0).message)
    with ros._lock:
        published_during = len(ros.joint_stamps) - published_before
    for result in (first, second):
        assert {"metrics", "stable", "sim_time_s", "wall_time_s", "design"} <= set(result)
        assert result["stable"] and result["design"] == DEFAULT_DESIGN
    in_process = evaluate(*DEFAULT_DESIGN.values())
    scored = Evaluation.from_dict(first)   # the reply is an Evaluation, scored as in-process
    assert (scored.distance_m, scored.stable, scored.launched, scored.error) == \
        (in_process.distance_m, in_process.stable, in_process.launched, in_process.error)
    assert first["metrics"]["distance_m"] > 0.15
    assert second["metrics"] == first["metrics"] and not second["rebuilt"]
    assert first["metrics"]["distance_m"] == pytest.approx(in_process.distance_m, abs=1e-9)
    # the live node kept publishing while the evaluations ran in their own thread
    assert published_during >= 5, f"{published_during} joint_states during two evaluations"


def test_evaluate_follows_a_design_set_through_the_parameter_service(ros):
    from origami_ros.optimize.objective import evaluate

    refused = ros.set_design("fold_angle_deg", 300.0)
    # refused by the descriptor's floating_point_range, in rclpy's words
    assert not refused.results[0].successful and "out of range" in refused.results[0].reason
    assert ros.set_design("fold_angle_deg", 150.0).results[0].successful
    result = json.loads(ros.trigger("evaluate", 60.0).message)
    assert result["design"]["fold_angle_deg"] == 150.0 and result["rebuilt"]
    assert result["metrics"]["distance_m"] == pytest.approx(evaluate(150.0, 0.11).distance_m, abs=1e-9)
    reply = ros.trigger("reset")   # the live model follows the design at reset
    assert reply.success and "rebuilt" in reply.message


def _design_request(**values):
    from rcl_interfaces.srv import SetParametersAtomically

    def value(v):
        if isinstance(v, str):
            return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)

    return SetParametersAtomically.Request(parameters=[ParameterMsg(name=name.replace("__", "."), value=value(v))
                                                       for name, v in values.items()])


def test_evaluate_design_runs_the_design_it_carries_and_leaves_the_nodes_own(ros):
    from rcl_interfaces.srv import GetParameters, SetParametersAtomically

    from origami_ros.optimize.objective import Evaluation, evaluate

    def own_fold_angle() -> float:
        reply = ros.call(GetParameters, "sim_node/get_parameters", GetParameters.Request(names=["design.fold_angle_deg"]))
        return reply.values[0].double_value

    before = own_fold_angle()
    # two calls queued at once: each reply is the episode of its own design
    client = ros.node.create_client(SetParametersAtomically, "evaluate_design")
    try:
        assert client.wait_for_service(timeout_sec=SERVICE_S)
        designs = [(140.0, 0.12), (160.0, 0.1)]
        futures = [client.call_async(_design_request(design__fold_angle_deg=a, design__arm_length_m=b))
                   for a, b in designs]
        wait_for(lambda: all(f.done() for f in futures), 120.0, what="two queued evaluate_design replies")
    finally:
        ros.node.destroy_client(client)
    for (a, b), future in zip(designs, futures):
        reply = json.loads(future.result().result.reason)
        assert reply["design"] == {"fold_angle_deg": a, "arm_length_m": b}
        assert Evaluation.from_dict(reply).distance_m == pytest.approx(evaluate(a, b).distance_m, abs=1e-9)
    # a parameter left out takes the node's own value; the node's own design is unchanged
    reply = json.loads(ros.call(SetParametersAtomically, "evaluate_design",
                                _design_request(design__arm_length_m=0.12), 60.0).result.reason)
    assert reply["design"] == {"fold_angle_deg": before, "arm_length_m": 0.12}
    assert own_fold_angle() == before


@pytest.mark.parametrize("values, reason", [
    ({"design__fold_angle_deg": 300.0}, "design.fold_angle_deg: 300 is outside [100, 226] deg"),
    ({"design__wing_span_m": 0.1}, "wing_span_m"),
    ({"design__arm_length_m": "long"}, "design.arm_length_m: expected a finite number"),
    ({"preset": 1.0}, "'preset' is not a design parameter"),
])
def test_evaluate_design_refuses_a_bad_design_in_one_line_and_runs_nothing(ros, values, reason):
    from rcl_interfaces.srv import SetParametersAtomically

    result = ros.call(SetParametersAtomically, "evaluate_design", _design_request(**values)).result
    assert not result.successful
    assert reason in result.reason and result.reason.startswith("evaluate_design: ") and "\n" not in result.reason


def test_design_parameters_carry_the_registrys_ranges_and_stay_doubles(ros):
    from rcl_interfaces.srv import DescribeParameters, GetParameters

    from origami_ros.designs import CATAPULT

    names = [f"design.{p.name}" for p in CATAPULT.parameters]
    described = ros.call(DescribeParameters, "sim_node/describe_parameters", DescribeParameters.Request(names=names))
    for parameter, descriptor in zip(CATAPULT.parameters, described.descriptors):
        (declared,) = descriptor.floating_point_range
        assert (declared.from_value, declared.to_value) == parameter.bounds
    # an integer set to a double parameter is stored as the double it means
    as_int = ParameterMsg(name="design.fold_angle_deg",
                          value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=150))
    reply = ros.call(SetParameters, "sim_node/set_parameters", SetParameters.Request(parameters=[as_int]))
    assert reply.results[0].successful, reply.results[0].reason
    (value,) = ros.call(GetParameters, "sim_node/get_parameters", GetParameters.Request(names=[as_int.name])).values
    assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == 150.0


def _unstable_pattern(path: Path) -> Path:
    data = yaml.safe_load((patterns_dir() / "two_panel_fold.yaml").read_text())
    data["name"] = "stiff_two_panel"
    data["actuators"] = [dict(a, kp=1.0e7, kv=0.0, range=[0.0, 1.0]) for a in data["actuators"]]
    data["profile"] = []
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_divergence_is_caught_reported_and_the_node_keeps_serving(ros, domain, tmp_path):
    pattern = _unstable_pattern(tmp_path / "stiff_two_panel.yaml")
    node = NodeProcess("origami_ros.nodes.sim_node",
                       ["--ros-args", "-r", "__ns:=/unstable", "-p", f"pattern:={pattern}",
                        "-p", "real_time_factor:=0"], domain, tmp_path / "unstable.log")
    try:
        ros.wait_message("unstable/joint_states")
        time.sleep(0.5)  # let the node see our commands publisher
        wait_for(lambda: ros.node.count_subscribers("unstable/commands") > 0, 10.0, what="the commands subscriber")
        ros.unstable_commands.publish(Float64MultiArray(data=[1.0, 1.0]))
        status = ros.status("/unstable/sim_node", lambda s: s.level == DiagnosticStatus.ERROR and "diverged" in s.message)
        assert "speed" in values(status)["last_divergence"]
        step = ros.trigger("unstable/step")   # paused after the divergence: stepping works
        assert step.success, step.message
        assert ros.trigger("unstable/reset").success
        assert ros.pause(False, "unstable/").success
        assert node.alive()
    finally:
        code = node.stop()
    assert code == 0, node.log.read_text()


def test_sigint_stops_the_node_cleanly(sim_node, ros):
    assert sim_node.alive()
    code = sim_node.stop(signal.SIGINT)
    out = sim_node.log.read_text()
    assert code == 0, f"exit code {code}:\n{out}"
    assert "Traceback" not in out, out
