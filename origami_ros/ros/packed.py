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
# representable in the value's type (float32 holds integers exactly below 2**24); two sets, since
# CDR's padding bytes are left as the serializer's buffer had them and may hold stale copies of a
# sentinel: a value's place is where the first set's k-th value and the second set's are both found
_SENTINELS = {np.dtype(np.float64): (2.0 ** 40, 2.0 ** 41), np.dtype(np.float32): (2.0 ** 21, 2.0 ** 22)}
_SENTINEL_TIMES_S = (2_000_000_001.123456789, 2_100_000_002.987654321)   # stamps no clock shows
_LITTLE_ENDIAN_CDR = b"\x00\x01"            # the encapsulation header's representation id


def _stamp_bytes(time_s: float) -> bytes:
    t = stamp(time_s)
    return np.array([t.sec], "<i4").tobytes() + np.array([t.nanosec], "<u4").tobytes()


def _windows(data: bytes, width: int) -> np.ndarray:
    """The little-endian unsigned integer of every ``width``-byte window of ``data``, by offset."""
    view = np.lib.stride_tricks.sliding_window_view(np.frombuffer(data, dtype=np.uint8), width).astype(np.uint64)
    return (view << (np.arange(width, dtype=np.uint64) * np.uint64(8))).sum(axis=1, dtype=np.uint64)


def _patterns(values: np.ndarray) -> np.ndarray:
    """The window integer each value's little-endian bytes make."""
    width = values.dtype.itemsize
    return np.frombuffer(values.astype(values.dtype.newbyteorder("<")).tobytes(), dtype=f"<u{width}").astype(np.uint64)


def _places(first: np.ndarray, second: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """For each k, the offsets where window ``first`` holds a[k] and window ``second`` holds b[k]."""
    order = np.argsort(first, kind="stable")
    ranked = first[order]
    lo, hi = np.searchsorted(ranked, a, side="left"), np.searchsorted(ranked, a, side="right")
    return [np.sort(order[i:j][second[order[i:j]] == bk]) for i, j, bk in zip(lo, hi, b)]


class PackedMessage:
    """One message kind's serialized bytes, with its values and stamps rewritten per ``pack``.

    build(time_s, values) -> message: values is (size,) of ``dtype`` (float64, or float32 for data
    the message stores as float32 such as a PointCloud2's). See the module docstring for the rules.
    """

    def __init__(self, build: Callable[[float, np.ndarray], Any], size: int, dtype: type = np.float64):
        self.size, self.dtype = int(size), np.dtype(dtype)
        sentinels = [(start + np.arange(self.size)).astype(self.dtype) for start in _SENTINELS[self.dtype]]
        if self.size and sentinels[0][-1] >= sentinels[1][0]:
            raise ValueError(f"packed message: {self.size} values is more than its sentinels can tell apart")
        templates = [serialize_message(build(t, v)) for t, v in zip(_SENTINEL_TIMES_S, sentinels)]
        if len(templates[0]) != len(templates[1]):
            raise ValueError("packed message: the layout changes with the values")
        if templates[0][:2] != _LITTLE_ENDIAN_CDR:
            raise ValueError("packed message: the serialized template is not little-endian CDR")
        width = self.dtype.itemsize
        places = _places(_windows(templates[0], width), _windows(templates[1], width),
                         _patterns(sentinels[0]), _patterns(sentinels[1]))
        for k, found in enumerate(places):
            if found.size != 1:
                raise ValueError(f"packed message: value {k} occurs {found.size} times in the serialized template")
        self._value_at = np.array([found[0] for found in places], dtype=np.intp)
        stamps = [np.frombuffer(_stamp_bytes(t), dtype="<u8").astype(np.uint64) for t in _SENTINEL_TIMES_S]
        self._stamp_at = _places(_windows(templates[0], 8), _windows(templates[1], 8), *stamps)[0]
        if self._stamp_at.size == 0:
            raise ValueError("packed message: no header carries the build's stamp")
        self._template = bytearray(templates[0])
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


class PlainMessage:
    """The stand-in for a layout that cannot be packed: ``pack`` builds the message itself."""

    def __init__(self, build: Callable[[float, np.ndarray], Any], reason: str):
        self._build, self.reason = build, reason

    def pack(self, time_s: float, values: np.ndarray | None = None) -> Any:
        return self._build(time_s, values)


def packed_or_plain(build: Callable[[float, np.ndarray], Any], size: int,
                    dtype: type = np.float64) -> PackedMessage | PlainMessage:
    """A PackedMessage, or where its layout cannot be packed the plain message (same content, slower)."""
    try:
        return PackedMessage(build, size, dtype)
    except ValueError as error:
        return PlainMessage(build, str(error))
