"""Fit physical parameters to measured throws with the project's CMA-ES (``optimize.cmaes``), no ROS.

The data: per design, the measured distances of its throws (``Observation``, from trial folders or
made from the simulation for a synthetic-truth check). The model: the simulated distance of the
design under the ideal profile with the parameters set (``physics.apply_physics``), plus the
measurement's offset (``physics.distance_offset``). The misfit is chi-square,

    chi2 = sum over designs of n_i (prediction_i - mean_i)^2 / sigma^2,

sigma the per-throw noise: the pooled sample standard deviation of the throws when every design has
two or more, else ``noise_m``. CMA-ES minimises it (maximises -chi2) within each parameter's bounds.

What the fit says about each parameter, after it:
- effect_m: the largest change of any design's prediction as the parameter moves across its whole
  bounds, the others at their fitted values. Under ``IDENTIFIABLE_EFFECT`` x sigma / sqrt(n) the
  throws cannot tell its bounds apart: the parameter is reported as unidentifiable, its value is
  refused (not written into the calibrated file, which keeps the nominal value) and the report
  says why.
- spread_m: for an identifiable parameter, its standard error from the Fisher information,
  sigma_p = 1 / sqrt(sum_i n_i (d prediction_i / d p)^2 / sigma^2), the slope by central
  differences at FISHER_STEP of its range around the fit, one parameter at a time (so it
  ignores correlations between parameters: a lower bound of the spread).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from ..optimize.cmaes import CmaesLog, cmaes
from ..optimize.objective import DEFAULT_PRESET
from ..pattern.materials import DEFAULT_FOLD_SET
from .jsonable import finite
from .physics import MEASUREMENT_PARAMETERS, distance_offset, parameter
from .simulate import simulate_throw, throw_pattern
from .trial import load_trial

IDENTIFIABLE_EFFECT = 2.0     # an effect under 2 standard errors of a design's mean is within its noise
FISHER_STEP = 0.1             # central differences at 10 % of the range
DEFAULT_NOISE_M = 0.02        # a tape read on a 1 cm sphere's landing mark: 2 cm per throw
# CMA-ES's first step, a fraction of each range: the prior is the whole physical range, not a
# neighbourhood of the nominal value (the design optimizer's 0.025 is the paper's choice for designs)
CALIBRATION_SIGMA0 = 0.2


@dataclass(frozen=True)
class Observation:
    """One design's throws. design: the registry's parameters. distances_m: (n,) measured, m."""

    design: Mapping[str, float]
    distances_m: tuple[float, ...]

    @property
    def mean_m(self) -> float:
        return float(np.mean(self.distances_m))


def observations_from_trials(folders: Sequence[str | Path]) -> list[Observation]:
    out = []
    for folder in folders:
        record = load_trial(folder)
        if not record.throws:
            raise ValueError(f"{folder}: the trial has no finished throws")
        out.append(Observation(dict(record.design), tuple(float(d) for d in record.distances_m)))
    return out


def noise_of(observations: Sequence[Observation], default_m: float = DEFAULT_NOISE_M) -> float:
    """Per-throw noise, m: the pooled sample standard deviation when every design has >= 2 throws."""
    if all(len(o.distances_m) >= 2 for o in observations):
        dof = sum(len(o.distances_m) - 1 for o in observations)
        ss = sum(float(np.sum((np.asarray(o.distances_m) - o.mean_m) ** 2)) for o in observations)
        return max(math.sqrt(ss / dof), 1e-4)
    return default_m


class Predictor:
    """Predicted measured distances (m) of designs for parameter values, cached by the mechanism's
    values (a measurement offset needs no new simulation). Picklable."""

    def __init__(self, preset: str = DEFAULT_PRESET, fold_set: str = DEFAULT_FOLD_SET):
        self.preset, self.fold_set = preset, fold_set
        self._cache: dict[tuple, float] = {}
        self.simulations = 0

    def distance(self, design: Mapping[str, float], values: Mapping[str, float]) -> float:
        mechanism = {k: float(v) for k, v in sorted(values.items()) if k not in MEASUREMENT_PARAMETERS}
        key = (tuple(sorted(design.items())), tuple(mechanism.items()))
        if key not in self._cache:
            self.simulations += 1
            throw = simulate_throw(throw_pattern(design, mechanism, self.fold_set), design, self.preset, self.fold_set)
            self._cache[key] = throw.evaluation.distance_m
        return self._cache[key] + distance_offset(values)

    def predictions(self, observations: Sequence[Observation], values: Mapping[str, float]) -> np.ndarray:
        return np.array([self.distance(o.design, values) for o in observations])


def chi_square(predictions: np.ndarray, observations: Sequence[Observation], noise_m: float) -> float:
    n = np.array([len(o.distances_m) for o in observations])
    means = np.array([o.mean_m for o in observations])
    return float(np.sum(n * (predictions - means) ** 2) / noise_m ** 2)


@dataclass(frozen=True)
class _Misfit:
    """CMA-ES's objective: x (the fitted parameters' values, SI) -> (-chi2, info)."""

    names: tuple[str, ...]
    fixed: Mapping[str, float]
    observations: tuple[Observation, ...]
    noise_m: float
    predictor: Predictor

    def __call__(self, x) -> tuple[float, dict]:
        values = {**self.fixed, **dict(zip(self.names, (float(v) for v in x)))}
        predictions = self.predictor.predictions(self.observations, values)
        chi2 = chi_square(predictions, self.observations, self.noise_m)
        return -chi2, {"chi2": chi2, "predictions_m": [float(p) for p in predictions]}


@dataclass(frozen=True)
class FittedParameter:
    """name, unit, bounds and reason: as ``physics.PARAMETERS``. nominal: before the fit. value: the
    fit's (None when unidentifiable: refused). spread: its standard error (SI; None when refused).
    effect_m: see the module docstring. identifiable: effect_m above the noise. note: why not, or ''."""

    name: str
    unit: str
    bounds: tuple[float, float]
    reason: str
    nominal: float
    value: float | None
    spread: float | None
    effect_m: float
    identifiable: bool
    note: str = ""


@dataclass(frozen=True)
class Calibration:
    """parameters: per fitted name. noise_m: sigma used. chi2_before/after: at the nominal values
    and at the fit. rms_before_m/after_m: RMS of prediction minus mean over designs. designs,
    means_m, before_m, after_m: per design. generations, evaluations, simulations: the cost."""

    parameters: tuple[FittedParameter, ...]
    noise_m: float
    chi2_before: float
    chi2_after: float
    rms_before_m: float
    rms_after_m: float
    designs: tuple[Mapping[str, float], ...]
    means_m: tuple[float, ...]
    before_m: tuple[float, ...]
    after_m: tuple[float, ...]
    generations: int
    evaluations: int
    simulations: int
    preset: str
    fold_set: str
    log: CmaesLog | None = field(default=None, compare=False, repr=False)

    def values(self) -> dict[str, float]:
        """The calibrated values: the identifiable fits, the nominal value of every refused one."""
        return {p.name: (p.value if p.identifiable else p.nominal) for p in self.parameters}


def calibrate(observations: Sequence[Observation], names: Sequence[str], *, preset: str = DEFAULT_PRESET,
              fold_set: str = DEFAULT_FOLD_SET, generations: int = 10, popsize: int | None = None, seed: int = 0,
              noise_m: float | None = None, predictor: Predictor | None = None,
              callback: Callable | None = None) -> Calibration:
    """Fit ``names`` (``physics.PARAMETERS``) to ``observations``; see the module docstring."""
    if not observations:
        raise ValueError("calibrate: no observations")
    if len(set(names)) != len(names) or not names:
        raise ValueError(f"calibrate: name each parameter once, got {list(names)}")
    params = [parameter(n) for n in names]
    if len(params) < 2:
        raise ValueError(f"calibrate: the project's CMA-ES (pycma) searches two or more parameters at once; add a "
                         f"second to {names[0]} (the report refuses one the throws cannot identify)")
    observations = tuple(observations)
    sigma = noise_m if noise_m is not None else noise_of(observations)
    predictor = predictor or Predictor(preset, fold_set)
    nominal = {p.name: p.nominal for p in params}
    before = predictor.predictions(observations, nominal)
    misfit = _Misfit(tuple(names), {}, observations, sigma, predictor)
    log = cmaes(misfit, bounds=[p.bounds for p in params], generations=generations, seed=seed,
                x0=[p.nominal for p in params], sigma0=CALIBRATION_SIGMA0, popsize=popsize, callback=callback)
    best = dict(zip(names, log.best.x))
    after = predictor.predictions(observations, best)
    n = np.array([len(o.distances_m) for o in observations])
    fitted = []
    for p in params:
        lo, hi = p.bounds
        ends = [predictor.predictions(observations, {**best, p.name: v}) for v in (lo, hi)]
        effect = float(np.max(np.abs(ends[1] - ends[0])))
        threshold = IDENTIFIABLE_EFFECT * sigma / math.sqrt(float(n.max()))
        if effect <= threshold:
            fitted.append(FittedParameter(p.name, p.unit, p.bounds, p.reason, p.nominal, None, None, effect, False,
                                          f"unidentifiable: across its bounds no design's prediction moves more than "
                                          f"{100 * effect:.2f} cm, within the noise ({100 * threshold:.2f} cm = "
                                          f"{IDENTIFIABLE_EFFECT:g} standard errors of a design's mean)"))
            continue
        step = FISHER_STEP * (hi - lo)
        a, b = max(lo, best[p.name] - step), min(hi, best[p.name] + step)
        slope = (predictor.predictions(observations, {**best, p.name: b}) -
                 predictor.predictions(observations, {**best, p.name: a})) / (b - a)
        information = float(np.sum(n * slope ** 2) / sigma ** 2)
        spread = 1.0 / math.sqrt(information) if information > 0 else math.inf
        fitted.append(FittedParameter(p.name, p.unit, p.bounds, p.reason, p.nominal, float(best[p.name]), spread,
                                      effect, True))
    means = np.array([o.mean_m for o in observations])
    return Calibration(tuple(fitted), sigma, chi_square(before, observations, sigma),
                       chi_square(after, observations, sigma), float(np.sqrt(np.mean((before - means) ** 2))),
                       float(np.sqrt(np.mean((after - means) ** 2))), tuple(dict(o.design) for o in observations),
                       tuple(float(m) for m in means), tuple(float(v) for v in before), tuple(float(v) for v in after),
                       len(log.generations) - 1, log.evaluations, predictor.simulations, preset, fold_set, log)


def calibrated_file(calibration: Calibration) -> str:
    """A YAML file of the calibrated values: ``physics`` (every fitted name, the refused ones at their
    nominal value), and the ``material`` and ``creases`` sections of a pattern file (the catapult's
    petg_prototype preset with the calibrated mechanism parameters), which a pattern file can take
    as they are."""
    import yaml

    from ..designs.catapult import ARM_LENGTH, FOLD_ANGLE
    from .simulate import throw_pattern as build

    values = calibration.values()
    mechanism = {k: v for k, v in values.items() if k not in MEASUREMENT_PARAMETERS}
    pattern = build({FOLD_ANGLE.name: FOLD_ANGLE.default, ARM_LENGTH.name: ARM_LENGTH.default}, mechanism,
                    calibration.fold_set)
    m, c = pattern.material, pattern.creases
    data = {
        "physics": {k: float(v) for k, v in values.items()},
        "refused": [p.name for p in calibration.parameters if not p.identifiable],
        "material": {"preset": "petg_prototype", "young": m.young, "poisson": m.poisson, "thickness": m.thickness,
                     "areal_density": m.areal_density, "loss_factor": m.loss_factor},
        "creases": {"stiffness": c.stiffness, "damping": c.damping,
                    **({"rest_angle_deg": math.degrees(c.rest_angle)} if c.rest_angle is not None else {}),
                    **({"elastic_limit_deg": math.degrees(c.elastic_limit)} if c.elastic_limit is not None else {})},
    }
    header = ("# Calibrated by origami calibrate: `physics` are the fitted values (refused ones at their nominal\n"
              "# value); `material` and `creases` are a pattern file's sections with them applied.\n")
    return header + yaml.safe_dump(data, sort_keys=False)


def load_physics(path: str | Path) -> dict[str, float]:
    """The ``physics`` mapping of a calibrated file; ValueError naming what is wrong."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not YAML ({error})") from None
    physics = data.get("physics") if isinstance(data, dict) else None
    if not isinstance(physics, dict):
        raise ValueError(f"{path}: no `physics` mapping (write it with origami calibrate)")
    for name, value in physics.items():
        parameter(name)
        if not isinstance(value, (int, float)):
            raise ValueError(f"{path}: physics.{name} must be a number, got {value!r}")
    return {k: float(v) for k, v in physics.items()}


def _value(p: FittedParameter, value: float | None) -> str:
    return "refused" if value is None else f"{value:.4g} {p.unit}"


def report_markdown(calibration: Calibration) -> str:
    c = calibration
    lines = ["# Calibration", "",
             f"{len(c.designs)} designs, noise sigma {100 * c.noise_m:.2f} cm per throw, preset `{c.preset}`, "
             f"fold set `{c.fold_set}`; CMA-ES {c.generations} generations, {c.evaluations} evaluations, "
             f"{c.simulations} simulated throws.", "",
             f"- before: chi-square {c.chi2_before:.2f}, RMS error {100 * c.rms_before_m:.2f} cm",
             f"- after:  chi-square {c.chi2_after:.2f}, RMS error {100 * c.rms_after_m:.2f} cm", "",
             "| parameter | nominal | fitted | spread (1 sigma) | effect across bounds | bounds | why these bounds |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for p in c.parameters:
        spread = "" if p.spread is None else f"{p.spread:.3g} {p.unit}"
        lines.append(f"| {p.name} | {p.nominal:.4g} {p.unit} | {_value(p, p.value)} | {spread} | "
                     f"{100 * p.effect_m:.2f} cm | [{p.bounds[0]:.4g}, {p.bounds[1]:.4g}] {p.unit} | {p.reason} |")
    refused = [p for p in c.parameters if not p.identifiable]
    if refused:
        lines += ["", "Refused (the throws cannot identify them; the calibrated file keeps their nominal value):"]
        lines += [f"- {p.name}: {p.note}" for p in refused]
    lines += ["", "| design | measured mean (cm) | before (cm) | after (cm) |", "| --- | --- | --- | --- |"]
    for d, m, b, a in zip(c.designs, c.means_m, c.before_m, c.after_m):
        lines.append(f"| theta {d['fold_angle_deg']:.1f} deg, l {100 * d['arm_length_m']:.1f} cm | {100 * m:.2f} | "
                     f"{100 * b:.2f} | {100 * a:.2f} |")
    return "\n".join(lines) + "\n"


def write_calibration(calibration: Calibration, out: str | Path) -> Path:
    """calibration.json, report.md and calibrated.yaml in ``out``; the report's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = {f.name: getattr(calibration, f.name) for f in fields(calibration) if f.name != "log"}
    data["parameters"] = [asdict(p) for p in calibration.parameters]
    (out / "calibration.json").write_text(json.dumps(finite(data), indent=2))
    (out / "calibrated.yaml").write_text(calibrated_file(calibration))
    report = out / "report.md"
    report.write_text(report_markdown(calibration))
    return report
