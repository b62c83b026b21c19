"""Conversions between the core's arrays (SI units, radians) and ROS messages.

The only modules that import rclpy and the message packages are these helpers and the nodes.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_msgs.msg import Float64MultiArray, Header

OK, WARN, ERROR, STALE = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE


def stamp(seconds: float) -> Time:
    """A ROS time from seconds (sim time or wall time)."""
    # round to whole nanoseconds first, so 3.9999999999 s is 4 s + 0 ns, not 3 s + 0 ns
    sec, nanosec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
    return Time(sec=int(sec), nanosec=int(nanosec))


def joint_state_msg(names: Sequence[str], positions: np.ndarray, velocities: np.ndarray, time_s: float,
                    frame_id: str = "") -> JointState:
    """JointState of the actuated joints: positions (N,) rad or m, velocities (N,) rad/s or m/s."""
    msg = JointState()
    msg.header = Header(stamp=stamp(time_s), frame_id=frame_id)
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    msg.velocity = [float(v) for v in velocities]
    return msg


def parse_commands(msg: Float64MultiArray, names: Sequence[str]) -> np.ndarray:
    """Targets (N,) from a commands message in joint_states order.

    Raises ValueError saying what is wrong (length, non-finite values): a bad command is refused,
    never applied.
    """
    data = np.asarray(msg.data, dtype=float)
    if data.shape != (len(names),):
        raise ValueError(f"commands need {len(names)} values ({', '.join(names)}), got {data.size}")
    bad = [n for n, v in zip(names, data) if not np.isfinite(v)]
    if bad:
        raise ValueError(f"commands for {', '.join(bad)} are not finite")
    return data


def point_cloud_msg(points: np.ndarray, time_s: float, frame_id: str = "world") -> PointCloud2:
    """PointCloud2 of (V, 3) float points in metres (x, y, z as float32)."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    msg = PointCloud2()
    msg.header = Header(stamp=stamp(time_s), frame_id=frame_id)
    msg.height, msg.width = 1, len(pts)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate("xyz")]
    msg.is_bigendian = False
    msg.point_step = 12
    msg.row_step = 12 * len(pts)
    msg.is_dense = bool(np.isfinite(pts).all())
    msg.data = pts.tobytes()
    return msg


def diagnostic_status(name: str, level: int, message: str, values: dict | None = None,
                      hardware_id: str = "") -> DiagnosticStatus:
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in (values or {}).items()]
    return status


def diagnostic_array(statuses: Iterable[DiagnosticStatus], time_s: float) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header = Header(stamp=stamp(time_s))
    msg.status = list(statuses)
    return msg
