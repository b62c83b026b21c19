"""A trial: one printed design thrown N times, each throw's bag, measured distance and motor summary.

The record is ``trial.json`` in the trial's folder, rewritten atomically after every throw, so a trial
killed mid-way keeps each throw it finished (the throw in progress has no entry; its bag folder, never
closed, is set aside as ``<bag>.incomplete`` by the next run). A later run with the same folder,
mode and design goes on numbering throws after the kept ones. No ROS here: ``experiments.session``
drives the nodes and calls ``Trial.add_throw``.

Units: distances in metres inside and in the file (``distance_m``); typed distances are centimetres,
as a tape measure reads, converted once in ``parse_distance_cm``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..designs.registry import design_family
from ..motors.throw import CATAPULT_THROW, ThrowProfile
from ..optimize.cmaes import write_atomically
from .bag import JointSeries

TRIAL_FILE = "trial.json"
FORMAT_VERSION = 1
# a throw of the 1 g sphere from a desk-top catapult: the paper's longest was 57 cm; 5 m is past any
# throw of this mechanism, so a larger number is a typo (metres or millimetres typed as centimetres)
MAX_DISTANCE_CM = 500.0
# the horn has started to move once it is this far from home (0.5 deg; encoder resolution is 0.09 deg)
MOTION_START_RAD = math.radians(0.5)
# a horn has reached the profile angle within this (REACHED_TOLERANCE_RAD of the Dynamixel node: 0.57 deg)
REACHED_RAD = 0.01
MODES = ("sim", "hardware")


def parse_distance_cm(text: str) -> float:
    """A typed distance in cm -> m; ValueError, one line, for anything that is not a throw's distance."""
    raw = str(text).strip().lower().removesuffix("cm").strip()
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"distance {text!r}: not a number of centimetres (e.g. 52.9)") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"distance {text!r}: must be a positive number of centimetres")
    if value > MAX_DISTANCE_CM:
        raise ValueError(f"distance {text!r}: {value:g} cm is more than {MAX_DISTANCE_CM:g} cm, past any throw of "
                         f"this catapult (typed in mm?)")
    return value / 100.0


def distance_from_source(text: str) -> tuple[float, str]:
    """(distance m, source) from a ``--distances`` entry: centimetres, or the ``track.json`` of
    ``origami track`` (its landing distance)."""
    path = Path(text)
    if text.endswith(".json") or path.is_dir():
        path = path / "track.json" if path.is_dir() else path
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise ValueError(f"distance {text!r}: cannot read a tracking result: {error}") from None
        landing = data.get("landing_distance_m") if isinstance(data, dict) else None
        if not isinstance(landing, (int, float)) or not math.isfinite(landing) or landing <= 0:
            raise ValueError(f"distance {text!r}: the tracking result has no landing distance "
                             f"({data.get('refusal', 'none measured') if isinstance(data, dict) else 'not an object'})")
        return float(landing), f"track:{path}"
    return parse_distance_cm(text), "typed"


@dataclass(frozen=True)
class MotionSummary:
    """What the motors did during one throw, from its joint_states.

    peak_velocity_rad_s: largest |velocity| of any joint. time_to_angle_s: from the motion's start
    (the command's start, back-extrapolated from the first sample MOTION_START_RAD from home at the
    profile's speed) until every joint is within REACHED_RAD of the profile angle; None if it never
    got there. tracking_rms_rad, tracking_max_rad: position minus the ideal command (a ramp at the
    profile speed from that start to the profile angle), over the samples from the start to 0.5 s
    after the ramp's end. peak_current_a: largest |effort| where the hardware reports current in A
    (None otherwise: the XL430-W250 has no current sensor; the sim's effort is N m and not reported
    here). final_angle_rad: mean joint angle over the last sample. samples: joint_states messages used.
    """

    peak_velocity_rad_s: float
    time_to_angle_s: float | None
    tracking_rms_rad: float
    tracking_max_rad: float
    peak_current_a: float | None
    final_angle_rad: float
    samples: int


def motion_start(series: JointSeries, profile: ThrowProfile = CATAPULT_THROW) -> float:
    """Time (s, the series' clock) the profile's command started; ValueError when the horns never moved.

    Movement is counted from the first sample, not from 0: a loaded horn rests a little off its
    goal (the simulated one under the sheet's weight, by about 0.8 deg)."""
    rest = series.position[0]
    moved = np.flatnonzero(np.max(np.abs(series.position - rest), axis=1) > MOTION_START_RAD)
    if moved.size == 0:
        raise ValueError("the horns never moved: no profile in these joint_states")
    k = int(moved[0])
    return float(series.time[k] - np.max(np.abs(series.position[k] - rest)) / profile.speed_rad_s)


def ideal_command(t: np.ndarray, start_s: float, profile: ThrowProfile = CATAPULT_THROW) -> np.ndarray:
    """(K,) rad: the profile's ramp, 0 before ``start_s``, at ``speed_rad_s`` up to ``angle_rad``."""
    return np.clip((np.asarray(t) - start_s) * profile.speed_rad_s, 0.0, profile.angle_rad)


def summarize_motion(series: JointSeries, profile: ThrowProfile = CATAPULT_THROW,
                     currents_in_amperes: bool = False) -> MotionSummary:
    """The MotionSummary of one throw's joint_states (positions relative to home, rad)."""
    start = motion_start(series, profile)
    t = series.time
    window = (t >= start) & (t <= start + profile.duration_s + 0.5)
    error = series.position[window] - ideal_command(t[window], start, profile)[:, None]
    reached = np.flatnonzero(np.all(np.abs(series.position - profile.angle_rad) <= REACHED_RAD, axis=1) & (t >= start))
    speeds = np.abs(series.velocity[np.isfinite(series.velocity).all(axis=1)])
    current = None
    if currents_in_amperes and series.effort.size:
        current = float(np.max(np.abs(series.effort)))
    return MotionSummary(
        peak_velocity_rad_s=float(speeds.max()) if speeds.size else math.nan,
        time_to_angle_s=float(t[reached[0]] - start) if reached.size else None,
        tracking_rms_rad=float(np.sqrt(np.mean(error ** 2))) if error.size else math.nan,
        tracking_max_rad=float(np.max(np.abs(error))) if error.size else math.nan,
        peak_current_a=current, final_angle_rad=float(np.mean(series.position[-1])), samples=int(len(t)))


@dataclass(frozen=True)
class Throw:
    """One finished throw: index (1-based), distance_m, where it came from (``typed`` or
    ``track:<path>``), the bag folder (relative to the trial's folder), the motion summary."""

    index: int
    distance_m: float
    distance_source: str
    bag: str
    motion: MotionSummary

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Throw":
        return cls(int(data["index"]), float(data["distance_m"]), str(data["distance_source"]), str(data["bag"]),
                   MotionSummary(**data["motion"]))


@dataclass(frozen=True)
class TrialRecord:
    """The contents of trial.json: mode (sim or hardware), emulated, the design family and its
    parameters (the registry's units), the profile thrown (angle rad, speed rad/s) and the throws."""

    mode: str
    emulated: bool
    family: str
    design: Mapping[str, float]
    profile: Mapping[str, float]
    throws: tuple[Throw, ...] = field(default_factory=tuple)

    @property
    def distances_m(self) -> np.ndarray:
        return np.array([t.distance_m for t in self.throws])

    def to_dict(self) -> dict:
        return {"format": FORMAT_VERSION, "mode": self.mode, "emulated": self.emulated, "family": self.family,
                "design": dict(self.design), "profile": dict(self.profile),
                "throws": [asdict(t) for t in self.throws]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = TRIAL_FILE) -> "TrialRecord":
        try:
            if data.get("format") != FORMAT_VERSION:
                raise ValueError(f"format {data.get('format')!r}, expected {FORMAT_VERSION}")
            return cls(str(data["mode"]), bool(data["emulated"]), str(data["family"]),
                       {k: float(v) for k, v in data["design"].items()},
                       {k: float(v) for k, v in data["profile"].items()},
                       tuple(Throw.from_dict(t) for t in data["throws"]))
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"{where}: not a trial record ({type(error).__name__}: {error})") from None


def load_trial(folder: str | Path) -> TrialRecord:
    """The trial in ``folder`` (its trial.json); OSError when missing, ValueError when malformed."""
    path = Path(folder) / TRIAL_FILE
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not JSON ({error})") from None
    return TrialRecord.from_dict(data, str(path))


class Trial:
    """A trial folder being filled: ``next_bag`` names the next throw's bag, ``add_throw`` records
    a finished one and rewrites trial.json at once (atomically, flushed to disk)."""

    def __init__(self, folder: str | Path, mode: str, emulated: bool, design: Mapping[str, float],
                 family: str = "catapult", profile: ThrowProfile = CATAPULT_THROW):
        if mode not in MODES:
            raise ValueError(f"trial: mode must be one of {', '.join(MODES)}, got {mode!r}")
        self.folder = Path(folder)
        self.profile = profile
        full = design_family(family).design(design)
        record = TrialRecord(mode, bool(emulated), family, full,
                             {"angle_rad": profile.angle_rad, "speed_rad_s": profile.speed_rad_s})
        if (self.folder / TRIAL_FILE).exists():
            kept = load_trial(self.folder)
            if (kept.mode, kept.emulated, kept.family, dict(kept.design)) != (mode, bool(emulated), family, full):
                raise ValueError(f"{self.folder}: holds a trial of another setup ({kept.mode}, emulated "
                                 f"{kept.emulated}, {kept.family} {dict(kept.design)}); use a new --out")
            record = kept
        self.record = record
        self.folder.mkdir(parents=True, exist_ok=True)
        self._set_aside_unfinished_bags()
        self._write()

    def _set_aside_unfinished_bags(self) -> None:
        kept = {t.bag for t in self.record.throws}
        for path in sorted(self.folder.glob("throw_*")):
            if path.is_dir() and path.name not in kept and not path.name.endswith(".incomplete"):
                path.rename(path.with_name(path.name + ".incomplete"))

    def next_bag(self) -> Path:
        return self.folder / f"throw_{len(self.record.throws) + 1:02d}"

    def add_throw(self, distance_m: float, source: str, bag: Path, motion: MotionSummary) -> Throw:
        throw = Throw(len(self.record.throws) + 1, float(distance_m), source, bag.name, motion)
        self.record = TrialRecord(self.record.mode, self.record.emulated, self.record.family, self.record.design,
                                  self.record.profile, self.record.throws + (throw,))
        self._write()
        return throw

    def _write(self) -> None:
        write_atomically(self.folder / TRIAL_FILE, json.dumps(self.record.to_dict(), indent=2).encode(),
                         durable=True)
