"""The paper's simulated-against-real table from trials, with the replay column it lacked (no ROS).

Per design (one trial folder each): the simulated distance under the ideal profile (``origami
evaluate``'s throw), the simulated distance replaying each recorded throw's horn angles
(``simulate.HornReplay``, mean over the throws), the real mean and standard deviation, and the
differences in percent of the real distance, as the paper's table has them ((real - sim) / real:
its 64.8 % is (30.80 - 10.84) / 30.80). Across designs: the rank agreement of simulation and reality
(Spearman's rho and Kendall's tau, scipy.stats), and pictures: horn angle against time (recorded,
simulated under the profile, replayed) and distance (simulated against real, with error bars).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..optimize.objective import DEFAULT_PRESET
from ..pattern.materials import DEFAULT_FOLD_SET
from .bag import JointSeries, read_joint_states
from .jsonable import finite
from .physics import distance_offset
from .simulate import SimulatedThrow, simulate_throw, throw_pattern
from .trial import TrialRecord, load_trial, motion_start


SPEARMAN_P_MIN_DESIGNS = 10     # below this the t approximation of Spearman's p-value is not reported


@dataclass(frozen=True)
class DesignComparison:
    """One design. label: its trial folder's name. real_mean_m, real_std_m: over ``throws`` (sample
    standard deviation, ddof 1; 0 for one throw). sim_ideal_m: the ideal-profile throw (0 when it
    failed: ``sim_ideal_error`` says why). sim_replay_m: mean of the replays (one per recorded
    throw). *_diff_pct: (real - sim) / real, percent."""

    label: str
    design: Mapping[str, float]
    throws: int
    real_mean_m: float
    real_std_m: float
    sim_ideal_m: float
    sim_ideal_error: str
    sim_replay_m: float
    sim_replay_errors: tuple[str, ...]

    @property
    def ideal_diff_pct(self) -> float:
        return 100.0 * (self.real_mean_m - self.sim_ideal_m) / self.real_mean_m

    @property
    def replay_diff_pct(self) -> float:
        return 100.0 * (self.real_mean_m - self.sim_replay_m) / self.real_mean_m


@dataclass(frozen=True)
class RankAgreement:
    """Spearman's rho and Kendall's tau between a simulated column and the real means, with their
    p-values; NaN when undefined (fewer than 2 designs, or a column of ties)."""

    spearman: float
    spearman_p: float
    kendall: float
    kendall_p: float


def rank_agreement(simulated: Sequence[float], real: Sequence[float]) -> RankAgreement:
    from scipy import stats

    if len(simulated) < 2 or np.ptp(simulated) == 0 or np.ptp(real) == 0:
        return RankAgreement(math.nan, math.nan, math.nan, math.nan)
    rho = stats.spearmanr(simulated, real)
    tau = stats.kendalltau(simulated, real)
    return RankAgreement(float(rho.statistic), float(rho.pvalue), float(tau.statistic), float(tau.pvalue))


@dataclass(frozen=True)
class Comparison:
    designs: tuple[DesignComparison, ...]
    ideal: RankAgreement
    replay: RankAgreement
    preset: str
    fold_set: str
    physics: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class _Traces:
    """For the horn-angle figure: the recorded throws (time from the profile's start, s; angle, rad)
    and the simulated horns under the profile and in the first replay."""

    recorded: tuple[tuple[np.ndarray, np.ndarray], ...]
    ideal: SimulatedThrow
    replay: SimulatedThrow | None


def compare_trials(folders: Sequence[str | Path], preset: str = DEFAULT_PRESET, fold_set: str = DEFAULT_FOLD_SET,
                   physics: Mapping[str, float] | None = None) -> tuple[Comparison, list[_Traces]]:
    """Simulate each trial's design (ideal profile and replays) and compare; OSError/ValueError
    name a folder that is not a trial or a trial without throws. physics: calibrated values
    (``calibrate.load_physics``), a measurement offset included in the simulated columns."""
    rows, traces = [], []
    offset = distance_offset(physics or {})
    for folder in folders:
        folder = Path(folder)
        record: TrialRecord = load_trial(folder)
        if not record.throws:
            raise ValueError(f"{folder}: the trial has no finished throws")
        pattern = throw_pattern(record.design, physics, fold_set)
        ideal = simulate_throw(pattern, record.design, preset, fold_set)
        series: list[JointSeries] = [read_joint_states(folder / t.bag) for t in record.throws]
        replays = [simulate_throw(pattern, record.design, preset, fold_set, replay=s) for s in series]
        real = record.distances_m
        rows.append(DesignComparison(
            folder.name, dict(record.design), len(real), float(real.mean()),
            float(real.std(ddof=1)) if len(real) > 1 else 0.0,
            _measured(ideal.evaluation.distance_m, offset), ideal.evaluation.error,
            float(np.mean([_measured(r.evaluation.distance_m, offset) for r in replays])),
            tuple(r.evaluation.error for r in replays)))
        recorded = []
        for s in series:
            start = motion_start(s)
            recorded.append((s.time - start, s.position - s.position[0]))
        traces.append(_Traces(tuple(recorded), ideal, replays[0] if replays else None))
    real = [r.real_mean_m for r in rows]
    comparison = Comparison(tuple(rows), rank_agreement([r.sim_ideal_m for r in rows], real),
                            rank_agreement([r.sim_replay_m for r in rows], real), preset, fold_set,
                            dict(physics or {}))
    return comparison, traces


def _measured(simulated_m: float, offset_m: float) -> float:
    """What a tape would read for a simulated throw (``physics.distance_offset``); a failed throw stays 0."""
    return simulated_m + offset_m if simulated_m > 0 else 0.0


def _cm(m: float) -> str:
    return f"{100 * m:.2f}"


def _pct(value: float) -> str:
    return f"{value:.1f} %" if math.isfinite(value) else "n/a"


def _rank_line(name: str, agreement: RankAgreement, designs: int) -> str:
    if not math.isfinite(agreement.spearman):
        return f"- {name}: undefined (needs at least 2 designs and no column of ties)"
    # scipy's Spearman p-value is a t approximation, meaningless for a handful of designs (it says 0 for
    # three designs ranked alike); Kendall's is exact for small samples without ties
    spearman_p = f" (p {agreement.spearman_p:.3g})" if designs >= SPEARMAN_P_MIN_DESIGNS else ""
    return (f"- {name}: Spearman rho {agreement.spearman:+.3f}{spearman_p}, "
            f"Kendall tau {agreement.kendall:+.3f} (exact p {agreement.kendall_p:.3g})")


def report_markdown(comparison: Comparison) -> str:
    lines = [f"# Simulation against the motors ({len(comparison.designs)} designs)", "",
             f"Simulated at preset `{comparison.preset}`, fold set `{comparison.fold_set}`"
             + (", with " + ", ".join(f"{k} = {v:.4g}" for k, v in comparison.physics.items())
                if comparison.physics else ", every physical parameter nominal")
             + ". Differences are (real - sim) / real, as in the paper's table.", "",
             "| design | theta (deg) | l (cm) | sim, ideal profile (cm) | sim, replayed horns (cm) | real mean (cm) "
             "| real std (cm) | throws | diff ideal | diff replay |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in comparison.designs:
        lines.append(f"| {r.label} | {r.design['fold_angle_deg']:.1f} | {100 * r.design['arm_length_m']:.1f} | "
                     f"{_cm(r.sim_ideal_m)} | {_cm(r.sim_replay_m)} | {_cm(r.real_mean_m)} | {_cm(r.real_std_m)} | "
                     f"{r.throws} | {_pct(r.ideal_diff_pct)} | {_pct(r.replay_diff_pct)} |")
    failures = [(r.label, e) for r in comparison.designs for e in (r.sim_ideal_error, *r.sim_replay_errors) if e]
    lines += ["", "Rank agreement across designs (simulated against real means):",
              _rank_line("ideal profile", comparison.ideal, len(comparison.designs)),
              _rank_line("replayed horns", comparison.replay, len(comparison.designs))]
    if failures:
        lines += ["", "Simulated throws that scored nothing (distance 0):"]
        lines += [f"- {label}: {error}" for label, error in dict.fromkeys(failures)]
    lines += ["", "![horn angles](horn_angles.png)", "", "![distances](distances.png)", ""]
    return "\n".join(lines)


def _plot_horns(comparison: Comparison, traces: list[_Traces], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(traces)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False, sharey=True)
    for ax, row, trace in zip(axes[0], comparison.designs, traces):
        for k, (t, angle) in enumerate(trace.recorded):
            ax.plot(t, np.degrees(angle.mean(axis=1)), color="black", lw=1.0, alpha=0.7,
                    label="recorded" if k == 0 else None)
        if trace.ideal.horn_time.size:
            ax.plot(trace.ideal.horn_time, np.degrees(trace.ideal.horn_angle.mean(axis=1)), color="tab:blue",
                    lw=1.5, label="sim, ideal profile")
        if trace.replay is not None and trace.replay.horn_time.size:
            ax.plot(trace.replay.horn_time, np.degrees(trace.replay.horn_angle.mean(axis=1)), color="tab:orange",
                    lw=1.5, ls="--", label="sim, replayed")
        ax.set_title(f"{row.label}: theta {row.design['fold_angle_deg']:.1f} deg, l {100 * row.design['arm_length_m']:.1f} cm",
                     fontsize=9)
        ax.set_xlabel("time from the profile's start (s)")
        ax.set_xlim(-0.05, 1.2)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("horn angle, mean of both (deg)")
    axes[0][0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_distances(comparison: Comparison, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    real = np.array([100 * r.real_mean_m for r in comparison.designs])
    std = np.array([100 * r.real_std_m for r in comparison.designs])
    for values, label, marker in (([100 * r.sim_ideal_m for r in comparison.designs], "ideal profile", "o"),
                                  ([100 * r.sim_replay_m for r in comparison.designs], "replayed horns", "s")):
        ax.errorbar(values, real, yerr=std, fmt=marker, capsize=3, label=label)
    for r, x, y in zip(comparison.designs, [100 * r.sim_ideal_m for r in comparison.designs], real):
        ax.annotate(r.label, (x, y), textcoords="offset points", xytext=(5, 4), fontsize=8)
    top = max(1.0, float(np.max(real + std)), *(100 * r.sim_ideal_m for r in comparison.designs)) * 1.1
    ax.plot([0, top], [0, top], color="gray", lw=0.8, ls=":", label="sim = real")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_xlabel("simulated distance (cm)")
    ax.set_ylabel("real distance, mean and std (cm)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_comparison(comparison: Comparison, traces: list[_Traces], out: str | Path) -> Path:
    """comparison.json, report.md, horn_angles.png and distances.png in ``out``; the report's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = {"preset": comparison.preset, "fold_set": comparison.fold_set, "physics": dict(comparison.physics),
            "designs": [{**asdict(r), "ideal_diff_pct": r.ideal_diff_pct, "replay_diff_pct": r.replay_diff_pct}
                        for r in comparison.designs],
            "rank_agreement": {"ideal": asdict(comparison.ideal), "replay": asdict(comparison.replay)}}
    (out / "comparison.json").write_text(json.dumps(finite(data), indent=2, default=_json_number))
    _plot_horns(comparison, traces, out / "horn_angles.png")
    _plot_distances(comparison, out / "distances.png")
    report = out / "report.md"
    report.write_text(report_markdown(comparison))
    return report


def _json_number(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")
