"""Messages of a fixed layout, serialized once and rewritten in place for each publish.

A node that publishes the same message kinds at 20 to 100 Hz (``sim_node``: joint states, the flex
vertices and panel markers, object poses, the clock) spends most of its publishing time building
Python message objects and converting them to C: a MarkerArray of the catapult's panels costs
about 1.5 ms that way. Between two publishes only the stamps and the numbers change; the layout
(the names, the frame ids, every sequence's length) stays as long as the model does.

``PackedMessage(build, size)`` calls ``build(time_s, values)`` once with sentinel values, serializes
the message (``rclpy.serialization``, the CDR bytes rmw publishes), and finds where each value and
each stamp landed. ``pack(time_s, values)`` then writes the new values into a copy of those bytes,
at about 10 us: read back, they are ``build(time_s, values)`` (``test/test_sim_node.py`` checks
that; only CDR's padding bytes, which carry no value, may differ from a fresh serialization).
``Publisher.publish`` takes them as they are.

A build must put each of its ``values`` into the message unchanged (``float(v)``, or float32 where
``dtype`` says so) and stamp every header with ``ros.messages.stamp(time_s)``; a layout that depends
on the values (a sequence whose length follows them) cannot be packed. A layout whose sentinels are
not found exactly once raises ``ValueError`` at construction.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from rclpy.serialization import serialize_message

from .messages import stamp

# sentinels: integers far from any coordinate, frame id or length a message holds, exactly
# representable in the value's type (float32 holds integers exactly below 2**24)
_FIRST_SENTINEL = {np.dtype(np.float64): 2.0 ** 40, np.dtype(np.float32): 2.0 ** 23}
_MAX_VALUES = {np.dtype(np.float64): 2 ** 40, np.dtype(np.float32): 2 ** 23}
SENTINEL_TIME_S = 2_000_000_001.123456789   # a stamp no sim or wall clock shows
_LITTLE_ENDIAN_CDR = b"\x00\x01"            # the encapsulation header's representation id


def _stamp_bytes(time_s: float) -> bytes:
    t = stamp(time_s)
    return np.array([t.sec], "<i4").tobytes() + np.array([t.nanosec], "<u4").tobytes()


def _windows(data: np.ndarray, width: int) -> np.ndarray:
    """The little-endian unsigned integer of every ``width``-byte window of ``data`` (uint8), by offset."""
    view = np.lib.stride_tricks.sliding_window_view(data, width).astype(np.uint64)
    return (view << (np.arange(width, dtype=np.uint64) * np.uint64(8))).sum(axis=1, dtype=np.uint64)


def _offsets_of(windows: np.ndarray, patterns: np.ndarray, what: str) -> np.ndarray:
    """The one offset at which each pattern occurs; ValueError when one occurs never or twice."""
    order = np.argsort(windows, kind="stable")
    ranked = windows[order]
    first = np.searchsorted(ranked, patterns, side="left")
    last = np.searchsorted(ranked, patterns, side="right")
    count = last - first
    if not np.all(count == 1):
        bad = int(np.argmax(count != 1))
        raise ValueError(f"packed message: {what} {bad} occurs {int(count[bad])} times in the serialized template")
    return order[first]


class PackedMessage:
    """One message kind's serialized bytes, with its values and stamps rewritten per ``pack``.

    build(time_s, values) -> message: values is (size,) of ``dtype`` (float64, or float32 for data
    the message stores as float32 such as a PointCloud2's). See the module docstring for the rules.
    """

    def __init__(self, build: Callable[[float, np.ndarray], Any], size: int, dtype: type = np.float64):
        self.size, self.dtype = int(size), np.dtype(dtype)
        if self.size >= _MAX_VALUES[self.dtype]:
            raise ValueError(f"packed message: {self.size} values is more than its sentinels can tell apart")
        sentinels = (_FIRST_SENTINEL[self.dtype] + np.arange(self.size)).astype(self.dtype)
        template = serialize_message(build(SENTINEL_TIME_S, sentinels))
        if template[:2] != _LITTLE_ENDIAN_CDR:
            raise ValueError("packed message: the serialized template is not little-endian CDR")
        data = np.frombuffer(template, dtype=np.uint8)
        width = self.dtype.itemsize
        patterns = np.frombuffer(sentinels.astype(self.dtype.newbyteorder("<")).tobytes(), dtype=f"<u{width}")
        self._value_at = _offsets_of(_windows(data, width), patterns.astype(np.uint64), "value") \
            if self.size else np.zeros(0, dtype=np.intp)
        stamp_pattern = np.frombuffer(_stamp_bytes(SENTINEL_TIME_S), dtype="<u8")[0]
        self._stamp_at = np.flatnonzero(_windows(data, 8) == stamp_pattern)
        if self._stamp_at.size == 0:
            raise ValueError("packed message: no header carries the build's stamp")
        self._template = bytearray(template)
        self._value_bytes = self._value_at[:, None] + np.arange(width)     # (size, width) byte offsets
        self._stamp_bytes = self._stamp_at[:, None] + np.arange(8)

    def pack(self, time_s: float, values: np.ndarray | None = None) -> bytes:
        """The serialized message at ``time_s`` with ``values`` ((size,), converted to ``dtype``)."""
        out = np.frombuffer(bytearray(self._template), dtype=np.uint8)
        if self.size:
            flat = np.ascontiguousarray(values, dtype=self.dtype.newbyteorder("<")).reshape(-1)
            if flat.size != self.size:
                raise ValueError(f"packed message: expected {self.size} values, got {flat.size}")
            out[self._value_bytes] = flat.view(np.uint8).reshape(self.size, -1)
        out[self._stamp_bytes] = np.frombuffer(_stamp_bytes(time_s), dtype=np.uint8)
        return out.tobytes()
