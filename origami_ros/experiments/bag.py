"""rosbag2 bags in MCAP storage (Jazzy's default), written and read with ``rosbags``.

The bag format is the library's: ``rosbags.rosbag2.Writer(path, version=9, storage_plugin=MCAP)``
writes the MCAP file and the ``metadata.yaml`` that ``ros2 bag info``/``play`` read, with Jazzy's
message definitions (``get_typestore(Stores.ROS2_JAZZY)``) so Foxglove decodes every channel.
Messages arrive here already serialized (CDR, as rclpy's ``raw=True`` subscriptions hand them
over, or as ``serialize`` makes them), so a recording never re-encodes what the graph sent.
No rclpy here: the recorder node (``nodes.recorder``) and the trial session feed this writer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

# QoS a subscriber offers in the bag's metadata is the publishers'; these are the names rosbag2 writes
STORAGE_ID = "mcap"
BAG_VERSION = 9


def typestore():
    """Jazzy's message definitions (``rosbags.typesys``)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@dataclass(frozen=True)
class OfferedQos:
    """What a topic's publishers offer: reliable (else best effort) and latched (transient local,
    else volatile). The rest of the profile is left to the player's defaults (history, depth 0,
    no deadline, lifespan or lease), as rosbag2 records an unknown history."""

    reliable: bool = True
    latched: bool = False

    def profile(self):
        from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

        zero = QosTime(0, 0)
        return Qos(QosHistory.UNKNOWN, 0, QosReliability.RELIABLE if self.reliable else QosReliability.BEST_EFFORT,
                   QosDurability.TRANSIENT_LOCAL if self.latched else QosDurability.VOLATILE, zero, zero,
                   QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """One rosbag2 bag at ``path`` (a folder that must not exist yet), MCAP storage.

    ``add_topic`` before the first message of a topic; ``write`` takes serialized CDR bytes and the
    receive time (ns since the epoch, as ``ros2 bag record`` stamps its messages). ``close`` writes
    ``metadata.yaml``; a bag not closed (its process killed) keeps its MCAP file but no metadata.
    """

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"bag {self.path}: already exists (choose a new folder)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._types = typestore()
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def add_topic(self, topic: str, msgtype: str, offered: "OfferedQos | None" = None) -> None:
        """Record ``topic`` of ``msgtype`` ('sensor_msgs/msg/JointState'), its publishers' QoS
        ``offered`` (in metadata.yaml, so ``ros2 bag play`` publishes as they did: a latched topic
        latched); ValueError for a type Jazzy lacks."""
        if topic in self._connections:
            return
        if msgtype not in self._types.fielddefs:
            raise ValueError(f"bag {self.path}: topic {topic}: type {msgtype} is not a Jazzy message type")
        profiles = [offered.profile()] if offered is not None else []
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=self._types,
                                                               offered_qos_profiles=profiles)
        self.counts[topic] = 0

    @property
    def topics(self) -> tuple[str, ...]:
        return tuple(self._connections)

    def write(self, topic: str, data: bytes | memoryview, stamp_ns: int) -> None:
        self._writer.write(self._connections[topic], int(stamp_ns), bytes(data))
        self.counts[topic] += 1

    def write_message(self, topic: str, message: Any, msgtype: str, stamp_ns: int) -> None:
        """Serialize a rosbags message object (``typestore().types[msgtype](...)``) and write it."""
        self.add_topic(topic, msgtype)
        self.write(topic, self._types.serialize_cdr(message, msgtype), stamp_ns)

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class JointSeries:
    """A joint_states topic read from a bag.

    names: joint names. time: (K,) s, header stamps. position: (K, N) rad. velocity: (K, N) rad/s.
    effort: (K, N) as published (A on the Dynamixel node where the motors measure current, N m in the
    simulation), or (K, 0) when the messages carry none.
    """

    names: tuple[str, ...]
    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def read_messages(path: str | Path, topics: tuple[str, ...] | None = None) -> Iterator[tuple[str, str, int, Any]]:
    """(topic, msgtype, log time ns, decoded message) of every message, in log-time order."""
    from rosbags.highlevel import AnyReader

    path = Path(path)
    if not (path / "metadata.yaml").exists():
        raise OSError(f"bag {path}: no metadata.yaml (not a rosbag2 bag, or its recording was cut off)")
    with AnyReader([path], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, stamp_ns, raw in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, stamp_ns, reader.deserialize(raw, connection.msgtype)


def read_joint_states(path: str | Path, topic: str = "joint_states") -> JointSeries:
    """Every JointState on ``topic`` ('joint_states' matches it under any namespace); OSError when none."""
    rows, names = [], None
    for name, _, _, msg in read_messages(path):
        if name.rstrip("/").split("/")[-1] != topic.strip("/").split("/")[-1]:
            continue
        names = names or tuple(msg.name)
        if tuple(msg.name) != names:
            continue
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        rows.append((stamp, list(msg.position), list(msg.velocity), list(msg.effort)))
    if not rows:
        raise OSError(f"bag {path}: no {topic} messages")
    n = len(names)
    efforts = [r[3] for r in rows]
    effort = np.array(efforts, dtype=float) if all(len(e) == n for e in efforts) else np.zeros((len(rows), 0))
    return JointSeries(names, np.array([r[0] for r in rows]), np.array([r[1] for r in rows], dtype=float),
                       np.array([r[2] if len(r[2]) == n else [np.nan] * n for r in rows], dtype=float), effort)
