"""One catapult design in, one throw out: the objective the sweep and CMA-ES share.

A design is the pair (fold angle theta in degrees, arm length l in metres) of the registry's
``catapult`` family (``origami_ros.designs``, where their ranges are written). ``evaluate`` builds the
pattern, runs the throw until it is decided (the sphere has landed, or it never rose) and reports a
frozen ``Evaluation``. Anything that goes wrong (an unknown preset, a design outside the range, a model
that does not build, a run that diverges, a sphere that rolls off without being launched) is a
*failure*: distance 0 with ``stable``/``launched`` False and the reason in ``error``; it never raises.
The simulation is deterministic, so the same inputs give the same result (wall time apart).

``score_throw`` turns a finished episode into an Evaluation: the one place a throw is scored, used
here and by the sim node's ``evaluate``, whose JSON reply ``Evaluation.from_dict`` reads back.
"""

from __future__ import annotations

import math
import time
from dataclasses import MISSING, asdict, dataclass, fields
from typing import Any, Mapping, get_type_hints

from ..designs.catapult import CATAPULT
from ..pattern.materials import DEFAULT_FOLD_SET, FOLD_SETS
from ..pattern.tasks import ThrowMetrics

DEFAULT_PRESET = "default"

# the design space of the paper, in (theta deg, l m) order, from the design registry
PARAMETER_NAMES: tuple[str, ...] = CATAPULT.names
BOUNDS: tuple[tuple[float, float], ...] = CATAPULT.bounds


@dataclass(frozen=True)
class Evaluation:
    """The outcome of one simulated throw.

    fold_angle_deg: theta, deg. arm_length_m: l, m. distance_m: horizontal distance from the
    sphere's start to where it first touched the ground, m (0 for any failure). stable: the run
    finished without diverging (False also when the design could not be built). launched: the
    sphere rose clear of the arm. sim_time_s: simulated time, s. wall_time_s: build and run, s.
    preset: the accuracy preset. error: why it failed ("" when it threw). fold_set: how far the
    folds had set in the mounted pose (``pattern.materials.FOLD_SETS``), a physical bound, not a design.
    """

    fold_angle_deg: float
    arm_length_m: float
    distance_m: float
    stable: bool
    launched: bool
    sim_time_s: float
    wall_time_s: float
    preset: str = DEFAULT_PRESET
    error: str = ""
    fold_set: str = DEFAULT_FOLD_SET

    @property
    def failed(self) -> bool:
        """True when the throw scored nothing (diverged, not built, or not launched)."""
        return not (self.stable and self.launched and self.distance_m > 0.0)

    def to_dict(self) -> dict:
        """Every field by name (plain JSON types; a non-finite float stays a float here)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Any) -> "Evaluation":
        """The Evaluation a ``to_dict`` (or its JSON) held; keys beyond the fields are ignored.

        A JSON null in a float field is read as NaN (JSON writers such as the sim node's turn a
        non-finite float into null). ValueError, one line, names the first field that is missing
        or of the wrong type.
        """
        if not isinstance(data, Mapping):
            raise ValueError(f"evaluation: expected a JSON object, got {type(data).__name__}")
        values: dict[str, Any] = {}
        for f in fields(cls):
            if f.name not in data:
                if f.default is not MISSING:  # a field with a default may be left out
                    continue
                raise ValueError(f"evaluation: field '{f.name}' is missing")
            value = data[f.name]
            kind = _FIELD_KINDS[f.name]
            if kind is float and value is None:
                value = math.nan
            elif kind is float and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise ValueError(f"evaluation: field '{f.name}' must be a number, got {value!r}")
            elif kind is not float and not isinstance(value, kind):
                raise ValueError(f"evaluation: field '{f.name}' must be a {kind.__name__}, got {value!r}")
            values[f.name] = float(value) if kind is float else value
        return cls(**values)


# each field's type, read from the dataclass itself (its annotations are strings under
# ``from __future__ import annotations``)
_FIELD_KINDS: dict[str, type] = get_type_hints(Evaluation)


def failed_throw(design: Mapping[str, float], preset: str, error: str, wall_time_s: float = 0.0,
                 sim_time_s: float = 0.0, fold_set: str = DEFAULT_FOLD_SET) -> Evaluation:
    """A throw that scored nothing for ``error`` (not built, not run, given up): distance 0,
    neither stable nor launched. design: the catapult's parameters by name (theta deg, l m)."""
    theta, length = (float(design[name]) for name in PARAMETER_NAMES)
    return Evaluation(theta, length, 0.0, False, False, sim_time_s, wall_time_s, preset, error, fold_set)


def score_throw(design: Mapping[str, float], report, preset: str, wall_time_s: float,
                fold_set: str = DEFAULT_FOLD_SET) -> Evaluation:
    """The Evaluation of a finished throw episode: the one place a throw is scored.

    design: the catapult's parameters by name (theta deg, l m). report: the ``sim.RunReport`` of an
    episode run ``until_decided``. wall_time_s: build and run, s.
    """
    theta, length = (float(design[name]) for name in PARAMETER_NAMES)

    def result(distance: float, stable: bool, launched: bool, error: str = "") -> Evaluation:
        return Evaluation(theta, length, distance, stable, launched, report.seconds, wall_time_s, preset, error,
                          fold_set)

    if not report.stable:
        return result(0.0, False, False, f"diverged: {report.divergence}")
    if report.settling is not None and not report.settling.settled:
        return result(0.0, True, False, f"start: {report.settling.describe()} (before the motors started)")
    throw = report.metrics
    if not isinstance(throw, ThrowMetrics):
        return result(0.0, True, False, f"task: expected a throw, the run measured {type(throw).__name__}")
    if not math.isfinite(throw.distance_m):
        return result(0.0, False, throw.launched, "distance not finite")
    if not throw.launched:
        return result(0.0, True, False, "not launched")
    if not throw.landed:
        return result(0.0, True, True, "did not land in time")
    return result(throw.distance_m, True, True)


def evaluate(fold_angle_deg: float, arm_length_m: float, preset: str = DEFAULT_PRESET,
             fold_set: str = DEFAULT_FOLD_SET, all_effects: bool = False) -> Evaluation:
    """Simulate the catapult design (theta deg, l m) at accuracy ``preset``, its folds at
    ``fold_set``, and score the throw. all_effects: build every effect and simulate the whole
    flight (no closed-form flight), for comparison."""
    # imported here so a worker pays for mujoco only once it evaluates something
    from ..designs import catapult
    from ..pattern.errors import PatternError
    from ..sim import Simulation, run_episode
    from ..model.mjcf import build_model
    from ..model.presets import PRESET_NAMES, resolve

    theta, length = float(fold_angle_deg), float(arm_length_m)
    start = time.perf_counter()

    def failure(error: str, sim_time_s: float = 0.0) -> Evaluation:
        return failed_throw(dict(zip(PARAMETER_NAMES, (theta, length))), preset, error,
                            time.perf_counter() - start, sim_time_s, fold_set)

    if fold_set not in FOLD_SETS:
        return failure(f"fold set: unknown '{fold_set}'; known: {', '.join(FOLD_SETS)}")
    if preset not in PRESET_NAMES:
        return failure(f"preset: unknown accuracy preset '{preset}'; known: {', '.join(PRESET_NAMES)}")
    chosen = resolve(None, preset)
    try:
        pattern = catapult(theta, length, fold_set=fold_set)
        sim = Simulation(build_model(pattern, chosen.settings, chosen.refinement, all_effects=all_effects))
    except PatternError as error:
        return failure(f"pattern: {error}")
    except Exception as error:  # noqa: BLE001 - a design the model builder or MuJoCo rejects scores nothing
        return failure(f"build: {type(error).__name__}: {error}")
    try:
        report = run_episode(sim, until_decided=True)
    except Exception as error:  # noqa: BLE001 - a crash inside the episode is a failed design, not a crashed sweep
        return failure(f"run: {type(error).__name__}: {error}", sim.time)
    return score_throw(dict(zip(PARAMETER_NAMES, (theta, length))), report, preset, time.perf_counter() - start,
                       fold_set)


@dataclass(frozen=True)
class CatapultObjective:
    """The optimizer's view of ``evaluate``: x = (theta deg, l m) -> (score, info).

    The score is the throw distance in m (maximised; 0 for a failure); info is the Evaluation as a
    dict. A frozen dataclass at module level, so a multiprocessing pool can pickle it. An unknown
    preset is refused here, at the edge, before any evaluation (ValueError).
    """

    preset: str = DEFAULT_PRESET
    fold_set: str = DEFAULT_FOLD_SET
    all_effects: bool = False

    def __post_init__(self) -> None:
        from ..model.presets import PRESET_NAMES

        if self.preset not in PRESET_NAMES:
            raise ValueError(f"objective: unknown accuracy preset '{self.preset}'; known: {', '.join(PRESET_NAMES)}")
        if self.fold_set not in FOLD_SETS:
            raise ValueError(f"objective: unknown fold set '{self.fold_set}'; known: {', '.join(FOLD_SETS)}")

    def __call__(self, x) -> tuple[float, dict]:
        return self.outcome(evaluate(float(x[0]), float(x[1]), self.preset, self.fold_set, self.all_effects))

    def outcome(self, result: Evaluation) -> tuple[float, dict]:
        """(score, info) of an Evaluation, however it was obtained (here or on a sim node)."""
        score = result.distance_m if math.isfinite(result.distance_m) else 0.0
        return score, result.to_dict()
