"""Actuation scripts: keyframes of targets, linear in between, held after the last one."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..pattern.types import CreasePattern, Keyframe
from .kernels import interp_into


@dataclass(frozen=True)
class ProfileTrack:
    """Per control name, (times (K,) s, values (K,) m or rad); a control absent from every
    keyframe holds 0 (its start pose)."""

    tracks: dict
    # per tuple of control names, the padded (times (N, K), values (N, K), counts (N,)) that
    # targets_at evaluates in one compiled call
    _tables: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_keyframes(cls, frames: tuple[Keyframe, ...] | list[Keyframe]) -> "ProfileTrack":
        tracks: dict[str, tuple[list[float], list[float]]] = {}
        for frame in frames:
            for name, value in frame.targets.items():
                ts, vs = tracks.setdefault(name, ([], []))
                ts.append(frame.time)
                vs.append(value)
        return cls({n: (np.array(t), np.array(v)) for n, (t, v) in tracks.items()})

    @classmethod
    def from_pattern(cls, pattern: CreasePattern) -> "ProfileTrack":
        return cls.from_keyframes(pattern.profile)

    def __bool__(self) -> bool:
        return bool(self.tracks)

    @property
    def duration(self) -> float:
        """Time of the last keyframe, s."""
        return max((float(t[-1]) for t, _ in self.tracks.values()), default=0.0)

    def targets_at(self, time: float, control_names: tuple[str, ...]) -> np.ndarray:
        """(N,) targets at ``time`` for the named controls (``np.interp`` of each track)."""
        out = np.empty(len(control_names))
        interp_into(out, float(time), *self._table(control_names))
        return out

    def _table(self, control_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        table = self._tables.get(control_names)
        if table is None:
            rows = [self.tracks.get(name, (np.zeros(0), np.zeros(0))) for name in control_names]
            width = max((len(t) for t, _ in rows), default=0)
            times, values = np.zeros((len(rows), width)), np.zeros((len(rows), width))
            for n, (t, v) in enumerate(rows):
                times[n, :len(t)], values[n, :len(v)] = t, v
            table = self._tables[control_names] = (times, values, np.array([len(t) for t, _ in rows], dtype=np.int64))
        return table


def ramp_keyframes(targets: dict[str, float], speed: float, start: float = 0.0,
                   hold: float = 0.0) -> tuple[Keyframe, ...]:
    """Keyframes that move every control from 0 to its target at ``speed`` (units/s), together.

    The catapult's throw is ``ramp_keyframes({'left': 1.309, 'right': 1.309}, 2.09)``: both motors
    turn 75 degrees outward at 2.09 rad/s, finishing together after 0.626 s.
    """
    if speed <= 0 or not math.isfinite(speed):
        raise ValueError(f"speed must be positive and finite, got {speed}")
    duration = max(abs(v) for v in targets.values()) / speed
    frames = [Keyframe(start, {n: 0.0 for n in targets}),
              Keyframe(start + duration, dict(targets))]
    if hold > 0:
        frames.append(Keyframe(start + duration + hold, dict(targets)))
    return tuple(frames)
