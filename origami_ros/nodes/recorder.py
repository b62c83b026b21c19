"""recorder: the graph's topics into a rosbag2 bag in MCAP storage (``experiments.bag``).

``python -m origami_ros.nodes.recorder --ros-args -p out:=DIR [-p topics:="['joint_states']"]``
(``origami record OUT``, ``origami bringup --record DIR``). Parameters (read-only):
- ``out``: the bag folder, which must not exist yet;
- ``topics``: names to record, resolved against the node's namespace as the publishers' are; empty
  (the default) records every topic of the graph, as ``ros2 bag record --all`` does;
- ``duration_s``: stop after this many seconds of wall time (0: until SIGINT or SIGTERM).

Topics are looked up every DISCOVERY_PERIOD_S, so one that appears later is recorded from then on.
Each subscription is raw (rclpy hands over the CDR bytes it received), so nothing is decoded and
re-encoded, and takes its publishers' reliability and durability (a best-effort publisher is not
matched by a reliable subscriber; a latched one needs transient-local). Messages are stamped with
their wall-clock receive time, as ``ros2 bag record`` does; the messages keep their own header
stamps (sim time from the sim node). SIGINT or SIGTERM closes the bag, which writes its
``metadata.yaml``.
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
import time
from typing import Iterable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from ..experiments.bag import BagWriter, OfferedQos

DISCOVERY_PERIOD_S = 0.2
QUEUE_DEPTH = 100


def message_class(msgtype: str):
    """The rclpy message class of 'pkg/msg/Name'."""
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


class TopicRecorder:
    """Raw subscriptions on ``node`` for the wanted topics, written into ``writer`` while one is set.

    wanted: fully qualified topic names, or None for every topic. The writer may be swapped
    (``writer = BagWriter(...)`` per throw, ``None`` between throws) from another thread.
    """

    def __init__(self, node: Node, wanted: Iterable[str] | None, writer: BagWriter | None = None):
        self.node = node
        self.wanted = None if wanted is None else {self._resolve(t) for t in wanted}
        self._lock = threading.Lock()
        self._writer = writer
        self._subscriptions: dict[str, object] = {}
        self._types: dict[str, tuple[str, OfferedQos]] = {}
        self.unknown: dict[str, str] = {}

    def _resolve(self, topic: str) -> str:
        return self.node.resolve_topic_name(topic)

    @property
    def writer(self) -> BagWriter | None:
        return self._writer

    @writer.setter
    def writer(self, writer: BagWriter | None) -> None:
        with self._lock:
            self._writer = writer
            if writer is not None:
                for topic, (msgtype, offered) in self._types.items():
                    writer.add_topic(topic, msgtype, offered)

    def discover(self) -> None:
        """Subscribe to every wanted topic the graph has now and this recorder has not yet."""
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subscriptions or topic in self.unknown or (self.wanted is not None and
                                                                         topic not in self.wanted):
                continue
            msgtype = types[0]
            try:
                kind = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                self.unknown[topic] = msgtype
                self.node.get_logger().warning(f"not recording {topic}: its type {msgtype} is not installed")
                continue
            offered = self._offered(topic)
            with self._lock:
                if self._writer is not None:
                    try:
                        self._writer.add_topic(topic, msgtype, offered)
                    except ValueError as error:
                        self.unknown[topic] = msgtype
                        self.node.get_logger().warning(f"not recording {topic}: {error}")
                        continue
                self._types[topic] = (msgtype, offered)
            qos = QoSProfile(depth=QUEUE_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE if offered.reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if offered.latched else DurabilityPolicy.VOLATILE)
            self._subscriptions[topic] = self.node.create_subscription(
                kind, topic, lambda data, t=topic: self._on_message(t, data), qos, raw=True)

    def _offered(self, topic: str) -> OfferedQos:
        """The publishers' reliability (best effort if any is) and durability (latched if all are)."""
        publishers = self.node.get_publishers_info_by_topic(topic)
        best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers)
        latched = bool(publishers) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                           for p in publishers)
        return OfferedQos(reliable=not best_effort, latched=latched)

    def _on_message(self, topic: str, data: bytes) -> None:
        with self._lock:
            if self._writer is not None and not self._writer.closed:
                self._writer.write(topic, data, time.time_ns())

    def missing(self) -> list[str]:
        """Wanted topics not (yet) seen on the graph."""
        return sorted((self.wanted or set()) - set(self._subscriptions))


class RecorderNode(Node):
    def __init__(self):
        super().__init__("recorder")
        out = self.declare_parameter("out", "").value
        topics = list(self.declare_parameter("topics", [""]).value)
        self.duration_s = float(self.declare_parameter("duration_s", 0.0).value)
        topics = [t for t in topics if t]
        if not out:
            raise ValueError("parameter out: the bag folder to write is required")
        self.bag = BagWriter(out)
        self.recorder = TopicRecorder(self, topics or None, self.bag)
        self.started = time.monotonic()
        self.create_timer(DISCOVERY_PERIOD_S, self.recorder.discover)
        self.recorder.discover()
        self.get_logger().info(f"recording {'every topic' if not topics else ', '.join(topics)} into {out}")

    def close(self) -> None:
        self.recorder.writer = None
        self.bag.close()


def main(args: list[str] | None = None) -> int:
    """Record until SIGINT, SIGTERM or ``duration_s``; 0 after the bag is closed, 2 on a bad parameter
    or an existing ``out``. rclpy's signal handlers are off, so a signal ends spinning and the bag
    is closed (metadata.yaml written) while the context is still valid."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stopping = threading.Event()

    def on_signal(signum, frame) -> None:  # noqa: ARG001 - signal handler signature
        stopping.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = None
    try:
        try:
            node = RecorderNode()
        except (ValueError, OSError) as error:
            print(f"recorder: {error}", file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stopping.is_set():
            executor.spin_once(timeout_sec=0.05)
            if node.duration_s > 0 and time.monotonic() - node.started >= node.duration_s:
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()
            counts = ", ".join(f"{t} {n}" for t, n in node.bag.counts.items()) or "no messages"
            print(f"recorder: wrote {node.bag.path} ({counts})", file=sys.stderr, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
