"""The node set as separate processes, without launch (``origami bringup --mode sim|hardware``).

Process safety: no child outlives bringup, and the dynamixel node always gets the chance to turn
torque off.

- Ctrl-C, SIGTERM or SIGHUP (the terminal or the SSH session closed) stops every process cleanly:
  each child's process group gets SIGINT (the dynamixel node turns torque off on it) and is
  killed only if it does not exit within STOP_TIMEOUT_S.
- Bringup's own death (SIGKILL, a crash) cannot run any handler, so each child asks the kernel
  for SIGTERM when bringup dies: ``prctl(PR_SET_PDEATHSIG, SIGTERM)`` in the child between fork
  and exec (``preexec_fn``). Both nodes stop on SIGTERM as on SIGINT (the dynamixel node with
  torque off). A pipe the children watch would be portable, but every node would need a thread
  reading it and a child that does not (a future node, a third-party one) would still be
  orphaned; the death signal needs nothing from the child. It is Linux only (elsewhere the
  children start without it), and it fires when the *thread* that forked the child exits: bringup
  starts every child from its main thread, which lives until bringup does.

The children run in their own sessions, so a terminal's SIGINT (Ctrl-C) and SIGHUP reach only
bringup, which then stops them in order, rather than every process at once.

Lifecycle: in hardware mode the dynamixel node starts with ``autostart:=false`` and bringup walks it
through configure and activate (``origami_ros.ros.lifecycle.drive_to_active``; torque goes on only
at activate). A transition that fails stops the whole set with exit code 1. On stop, bringup first
asks the node to deactivate (torque off over the lifecycle, within DEACTIVATE_TIMEOUT_S), then
sends SIGINT as to every child; the node turns torque off on that signal too, so a node that does
not answer the deactivate still ends with torque off.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from typing import Callable

STOP_TIMEOUT_S = 10.0
ACTIVATE_TIMEOUT_S = 60.0       # the node's start (rclpy import, emulator) and configure, on a loaded machine
DEACTIVATE_TIMEOUT_S = 5.0      # a stop waits this long for the lifecycle deactivate before SIGINT
DYNAMIXEL_NODE = "dynamixel_node"
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
PR_SET_PDEATHSIG = 1            # <linux/prctl.h>
EVALUATION_NAMESPACE = "eval"   # bringup's evaluation-only sim nodes live in <ns>/eval1, <ns>/eval2, ...


def _ros_args(namespace: str | None) -> list[str]:
    return ["--ros-args"] + (["-r", f"__ns:=/{namespace.strip('/')}"] if namespace else [])


def sim_node_command(pattern: str | None, preset: str | None, namespace: str | None = None,
                     evaluation_only: bool = False) -> list[str]:
    """The command line of one sim node.

    evaluation_only: a node that only serves ``evaluate`` (``origami optimize --via-ros``,
    bringup's extra ``--sim-nodes``): it starts paused, leaving the CPU to evaluations, and does
    not publish ``/clock``, which belongs to the one live node.
    """
    params = ["-p", f"pattern:={pattern or 'catapult'}"]
    if preset:
        params += ["-p", f"preset:={preset}"]
    if evaluation_only:
        params += ["-p", "start_paused:=true", "-p", "publish_clock:=false"]
    return [sys.executable, "-m", "origami_ros.nodes.sim_node", *_ros_args(namespace), *params]


def evaluation_namespaces(namespace: str | None, count: int) -> list[str]:
    """The namespaces of ``count`` evaluation-only sim nodes beside the live one."""
    base = namespace.strip("/") + "/" if namespace else ""
    return [f"{base}{EVALUATION_NAMESPACE}{i}" for i in range(1, count + 1)]


def node_commands(mode: str, pattern: str | None, port: str | None, namespace: str | None, emulate: bool,
                  preset: str | None, sim_nodes: int = 1) -> list[list[str]]:
    """The command line of each node of the set.

    sim mode: ``sim_nodes`` sim nodes, the first the live one (in ``namespace``, publishing
    ``/clock``), the others evaluation-only (``evaluation_namespaces``).
    """
    if mode == "sim":
        if sim_nodes < 1:
            raise ValueError(f"--sim-nodes must be >= 1, got {sim_nodes}")
        return [sim_node_command(pattern, preset, namespace)] + \
            [sim_node_command(pattern, preset, ns, evaluation_only=True)
             for ns in evaluation_namespaces(namespace, sim_nodes - 1)]
    ros_args = _ros_args(namespace)
    params = ["-p", "autostart:=false"]          # bringup walks its lifecycle (drive_managed_nodes_to_active)
    if port:
        params += ["-p", f"port:={port}"]
    if emulate:
        params += ["-p", "emulate:=true"]
    return [[sys.executable, "-m", "origami_ros.nodes.dynamixel_node", *ros_args, *params]]


def recorder_command(out: str, namespace: str | None = None) -> list[str]:
    """The command line of a recorder node (``nodes.recorder``) writing every topic to the bag ``out``."""
    return [sys.executable, "-m", "origami_ros.nodes.recorder", *_ros_args(namespace), "-p", f"out:={out}"]


def _die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child get SIGTERM when this process dies (Linux), or None
    where the kernel has no such request. libc is loaded here, before the fork: between fork and
    exec the child must not import or allocate more than it has to."""
    if not sys.platform.startswith("linux"):
        return None
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    parent = os.getpid()

    def preexec() -> None:
        if prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
        if os.getppid() != parent:  # the parent died before the request took hold: follow it now
            os.kill(os.getpid(), signal.SIGTERM)

    return preexec


def start_children(commands: list[list[str]], **popen: object) -> list[subprocess.Popen]:
    """Start each command in its own session, bound to die with this process (see the module doc)."""
    preexec = _die_with_parent()
    return [subprocess.Popen(cmd, start_new_session=True, preexec_fn=preexec, **popen) for cmd in commands]


def stop_process_groups(children: list[subprocess.Popen], timeout_s: float = STOP_TIMEOUT_S) -> None:
    """SIGINT every child's process group (the dynamixel node turns torque off on it); SIGKILL the
    groups still running after ``timeout_s``."""
    for c in children:
        if c.poll() is None:
            os.killpg(c.pid, signal.SIGINT)
    deadline = time.monotonic() + timeout_s
    for c in children:
        try:
            c.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(c.pid, signal.SIGKILL)
            c.wait()


class _StopRequested(Exception):
    """A stop signal came while bringup was waiting on a lifecycle transition."""


def drive_managed_nodes_to_active(mode: str, namespace: str | None) -> None:
    """Walk the set's lifecycle nodes (in hardware mode the dynamixel node) through configure and
    activate; ``LifecycleError`` when a transition fails or the node does not answer in time."""
    if mode != "hardware":
        return
    from ..ros.lifecycle import drive_to_active
    drive_to_active(DYNAMIXEL_NODE, namespace=namespace or "", timeout_s=ACTIVATE_TIMEOUT_S)


def deactivate_managed_nodes(mode: str, namespace: str | None) -> str | None:
    """Ask the set's lifecycle nodes to deactivate (torque off) before they are signalled; what went
    wrong, or None. Best effort: the nodes turn torque off on SIGINT anyway."""
    if mode != "hardware":
        return None
    from ..ros.lifecycle import LifecycleError, deactivate_if_active
    try:
        deactivate_if_active(DYNAMIXEL_NODE, namespace or "", timeout_s=DEACTIVATE_TIMEOUT_S)
    except LifecycleError as error:
        return str(error)
    return None


def run(commands: list[list[str]], mode: str = "sim", namespace: str | None = None) -> int:
    """Start every command (``start_children``), walk the lifecycle nodes to active, and wait; on
    SIGINT, SIGTERM or SIGHUP stop them all (deactivating the lifecycle nodes first)."""
    stopping = {"signal": 0, "interruptible": False}

    def stop(signum, frame):  # noqa: ARG001 - signal handler signature
        stopping["signal"] = signum
        if stopping["interruptible"]:      # only inside the lifecycle walk, which holds no child half-started
            stopping["interruptible"] = False
            raise _StopRequested

    # handlers first, so a signal that comes while the children start still stops them
    previous = {s: signal.signal(s, stop) for s in STOP_SIGNALS}
    children: list[subprocess.Popen] = []
    failed = False
    try:
        children = start_children(commands)
        if not stopping["signal"]:
            from ..ros.lifecycle import LifecycleError
            try:
                stopping["interruptible"] = True
                drive_managed_nodes_to_active(mode, namespace)
            except LifecycleError as error:
                print(f"bringup: {error}; stopping the set", file=sys.stderr, flush=True)
                failed = True
            except _StopRequested:
                pass
            finally:
                stopping["interruptible"] = False
        while not failed and not stopping["signal"] and all(c.poll() is None for c in children):
            time.sleep(0.1)
    finally:
        stopping["interruptible"] = False
        if children and any(c.poll() is None for c in children):
            problem = deactivate_managed_nodes(mode, namespace)
            if problem:
                print(f"bringup: deactivate before stopping: {problem} (SIGINT turns torque off)",
                      file=sys.stderr, flush=True)
        stop_process_groups(children)
        for s, handler in previous.items():
            signal.signal(s, handler)
    if failed:
        return 1
    codes = [c.returncode for c in children]
    return 0 if stopping["signal"] or all(code == 0 for code in codes) else max(abs(c or 0) for c in codes)
