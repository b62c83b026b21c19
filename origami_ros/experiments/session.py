"""The ROS shell of a trial (``origami trial``): start the node set, throw, record, keep each throw.

For each throw: ``reset`` homes the motors (on the hardware: back to 0 rad at the profile speed; in
the simulation: the settled start), a bag is opened (``experiments.bag``, one folder per throw), the
``run_profile`` reply is awaited with PRE_ROLL_S before and POST_ROLL_S after it recorded (the sphere
is still flying when the horns arrive), the bag is closed, the distance is asked for, and the throw
goes into trial.json (``experiments.trial``) before the next one starts. Every bag holds the same
topics, in sim and on hardware: TRIAL_TOPICS.

The nodes are ``origami bringup``'s (``nodes.bringup``): children that die with this process, the
dynamixel node walked to active and deactivated (torque off) at the end.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Callable

from ..nodes import bringup
from .bag import BagWriter, read_joint_states
from .trial import Throw, Trial, summarize_motion

# the topics both modes publish with the same types (sensor_msgs/JointState,
# std_msgs/Float64MultiArray, diagnostic_msgs/DiagnosticArray)
TRIAL_TOPICS = ("joint_states", "commands", "/diagnostics")
PRE_ROLL_S = 0.3
POST_ROLL_S = 1.0
SERVICE_TIMEOUT_S = 60.0          # a node's start on a loaded machine (rclpy import, model build, emulator)
DistanceFor = Callable[[int], tuple[float, str]]


class TrialError(RuntimeError):
    """The node set did not come up or a throw failed; the message says which step."""


def sim_commands(design: dict[str, float], preset: str | None, namespace: str | None) -> list[list[str]]:
    """The sim node of a trial: the catapult at ``design`` (``design.<name>`` parameters)."""
    command = bringup.sim_node_command("catapult", preset, namespace)
    command += [arg for name, value in design.items() for arg in ("-p", f"design.{name}:={float(value)!r}")]
    return [command]


def run_trial(trial: Trial, throws: int, distance_for: DistanceFor, *, port: str | None = None,
              preset: str | None = None, namespace: str | None = None,
              report: Callable[[str], None] = print) -> list[Throw]:
    """Throw ``throws`` times into ``trial`` with the nodes of its mode; the new throws.

    distance_for(index) -> (distance m, source) is called after each throw's bag is closed.
    """
    # ROS is imported here, not at the top: the trial's bookkeeping (``experiments.trial``) and the CLI's
    # argument checks run without it
    from std_srvs.srv import Trigger

    from ..nodes.recorder import TopicRecorder
    from ..ros.probe import close_probe, open_probe, spin_until_shutdown

    record = trial.record
    mode = record.mode
    if mode == "sim":
        commands = sim_commands(dict(record.design), preset, namespace)
    else:
        commands = bringup.node_commands("hardware", None, port, namespace, record.emulated, None)
    children = bringup.start_children(commands)
    context = node = executor = None
    done: list[Throw] = []
    try:
        if mode == "hardware":
            from ..ros.lifecycle import LifecycleError
            try:
                bringup.drive_managed_nodes_to_active(mode, namespace)
            except LifecycleError as error:
                raise TrialError(f"the dynamixel node did not become active: {error}") from None
        context, node, executor = open_probe("origami_trial", int(os.environ.get("ROS_DOMAIN_ID", "0")),
                                             namespace or "")
        thread = threading.Thread(target=spin_until_shutdown, args=(context, executor), daemon=True)
        thread.start()
        recorder = TopicRecorder(node, TRIAL_TOPICS)
        clients = {name: node.create_client(Trigger, name) for name in ("reset", "run_profile")}
        deadline = time.monotonic() + SERVICE_TIMEOUT_S
        for name, client in clients.items():
            if not client.wait_for_service(timeout_sec=max(0.1, deadline - time.monotonic())):
                raise TrialError(f"service {name} never appeared (is the node set up? see its output)")
        while set(recorder.missing()) - {node.resolve_topic_name("commands")} and time.monotonic() < deadline:
            recorder.discover()
            time.sleep(0.1)
        recorder.discover()

        def call(name: str) -> str:
            future = clients[name].call_async(Trigger.Request())
            end = time.monotonic() + SERVICE_TIMEOUT_S
            while not future.done():
                if time.monotonic() > end:
                    raise TrialError(f"{name}: no reply in {SERVICE_TIMEOUT_S:g} s")
                if any(c.poll() is not None for c in children):
                    raise TrialError(f"{name}: a node of the set exited (code "
                                     f"{[c.returncode for c in children]})")
                time.sleep(0.01)
            reply = future.result()
            if not reply.success:
                raise TrialError(f"{name} failed: {reply.message}")
            return reply.message

        for _ in range(throws):
            bag_path = trial.next_bag()
            call("reset")
            recorder.discover()
            bag = BagWriter(bag_path)
            recorder.writer = bag
            time.sleep(PRE_ROLL_S)
            message = call("run_profile")
            time.sleep(POST_ROLL_S)
            recorder.writer = None
            bag.close()
            report(f"throw {len(trial.record.throws) + 1}: {message}; bag {bag_path}")
            motion = summarize_motion(read_joint_states(bag_path), trial.profile,
                                      currents_in_amperes=mode == "hardware")
            distance, source = distance_for(len(trial.record.throws) + 1)
            done.append(trial.add_throw(distance, source, bag_path, motion))
            report(f"throw {done[-1].index}: {100 * distance:.1f} cm ({source}), peak "
                   f"{motion.peak_velocity_rad_s:.2f} rad/s, tracking rms {motion.tracking_rms_rad:.4f} rad")
        call("reset")
    finally:
        if node is not None:
            close_probe(context, node, executor)
        problem = bringup.deactivate_managed_nodes(mode, namespace) if any(c.poll() is None for c in children) \
            else None
        if problem:
            report(f"deactivate before stopping: {problem} (SIGINT turns torque off)")
        bringup.stop_process_groups(children)
    return done
