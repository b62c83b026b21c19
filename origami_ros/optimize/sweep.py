"""The brute-force sweep of the catapult design space: a grid of (theta, l), every design thrown.

``run_sweep(out_dir, grid)`` evaluates a ``Grid`` (default 60 x 48 = 2880 designs over theta and l
across the design registry's bounds, ``objective.BOUNDS``, ends included) on a pool of workers and appends each result
to ``out_dir/sweep.csv`` as it arrives (columns ``fold_angle_deg, arm_length_m, distance_m, stable``,
then ``launched, sim_time_s, wall_time_s``). ``out_dir/sweep.json`` records the grid and preset. A
killed sweep resumes from any point: designs already in the CSV are skipped; a torn last line, a
file killed before its header, and rows that are not finite numbers count as not done. One sweep at
a time may write a folder (``exclusive_folder``); ``restart=True`` starts it afresh.
"""

from __future__ import annotations

import csv
import json
import math
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from ..pattern.materials import DEFAULT_FOLD_SET
from .objective import BOUNDS, DEFAULT_PRESET, Evaluation, evaluate
from .parallel import RemoteMap, worker_map
from .resume import RESTART_HINT, ResumeError, exclusive_folder, read_record, remove_outputs

SWEEP_CSV = "sweep.csv"
SWEEP_META = "sweep.json"
COLUMNS: tuple[str, ...] = ("fold_angle_deg", "arm_length_m", "distance_m", "stable",
                            "launched", "sim_time_s", "wall_time_s")


@dataclass(frozen=True)
class Grid:
    """A regular grid: n_theta fold angles x n_length arm lengths over ``BOUNDS``, ends included."""

    n_theta: int = 60
    n_length: int = 48

    @classmethod
    def parse(cls, text: str) -> "Grid":
        """'60x48' -> Grid(60, 48)."""
        try:
            a, b = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise ValueError(f"a grid is THETAxLENGTH, e.g. 60x48; got '{text}'") from None
        if a < 2 or b < 2:
            raise ValueError(f"a grid needs at least 2 values per parameter, got '{text}'")
        return cls(a, b)

    def __str__(self) -> str:
        return f"{self.n_theta}x{self.n_length}"

    @property
    def size(self) -> int:
        return self.n_theta * self.n_length

    def thetas(self) -> np.ndarray:
        """Fold angles, deg."""
        return np.linspace(*BOUNDS[0], self.n_theta)

    def lengths(self) -> np.ndarray:
        """Arm lengths, m."""
        return np.linspace(*BOUNDS[1], self.n_length)

    def designs(self) -> list[tuple[float, float]]:
        """Every (theta deg, l m), theta-major."""
        return [(float(t), float(l)) for t in self.thetas() for l in self.lengths()]


@dataclass(frozen=True)
class SweepResult:
    """What ``run_sweep`` did: the CSV, how many designs it evaluated now and how many it found
    done, and the wall time of this call, s."""

    csv_path: Path
    grid: Grid
    preset: str
    evaluated: int
    skipped: int
    wall_time_s: float


def _row(result: Evaluation) -> list[str]:
    return [repr(result.fold_angle_deg), repr(result.arm_length_m), repr(result.distance_m), str(result.stable),
            str(result.launched), repr(result.sim_time_s), repr(result.wall_time_s)]


def _parse_bool(text: str) -> bool:
    if text not in ("True", "False"):
        raise ValueError(f"not a bool: {text!r}")
    return text == "True"


def read_sweep(path: str | Path) -> list[dict]:
    """The rows of a sweep CSV as dicts of floats/bools. Malformed, torn or non-finite rows are left
    out (so a resume evaluates those designs again); an empty file (killed before its header) has no
    rows; a file whose header is not a sweep's is a ``ResumeError``."""
    path = Path(path)
    if not path.exists():
        return []
    rows = []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                return []
            if tuple(header) != COLUMNS[: len(header)] or len(header) < 4:
                raise ResumeError(f"{path}: not a sweep CSV (its first line is not the sweep's header); {RESTART_HINT}")
            for fields in reader:
                if len(fields) != len(header):
                    continue
                try:
                    row = {name: (_parse_bool(v) if name in ("stable", "launched") else float(v))
                           for name, v in zip(header, fields)}
                except ValueError:
                    continue
                if all(math.isfinite(v) for v in row.values() if isinstance(v, float)):
                    rows.append(row)
    except (UnicodeDecodeError, csv.Error) as error:
        raise ResumeError(f"{path}: unreadable sweep CSV ({type(error).__name__}); {RESTART_HINT}") from None
    return rows


def _repair_tail(path: Path) -> None:
    """Cut a line torn by a kill mid-write, so appending starts on a fresh line."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])


def _evaluate_design(job: tuple[float, float, str, str]) -> Evaluation:
    return evaluate(*job)


def _check_meta(out_dir: Path, grid: Grid, preset: str, fold_set: str = DEFAULT_FOLD_SET) -> None:
    meta_path = out_dir / SWEEP_META
    meta = {"grid": str(grid), "preset": preset, "fold_set": fold_set, "bounds": [list(b) for b in BOUNDS],
            "columns": list(COLUMNS)}
    old = read_record(meta_path, "sweep record")
    if old is not None:
        held = (old.get("grid"), old.get("preset"), old.get("fold_set", DEFAULT_FOLD_SET))
        if held != (meta["grid"], meta["preset"], fold_set):
            raise ResumeError(f"{out_dir} holds a sweep of grid {held[0]} at preset {held[1]}, fold set {held[2]}; "
                             f"asked for {grid} at {preset}, fold set {fold_set}: use another --out")
    else:
        meta_path.write_text(json.dumps(meta, indent=2) + "\n")


def run_sweep(out_dir: str | Path, grid: Grid = Grid(), preset: str = DEFAULT_PRESET, workers: int | None = None,
              progress: bool = True, limit: int | None = None, restart: bool = False,
              fold_set: str = DEFAULT_FOLD_SET, remote: RemoteMap | None = None) -> SweepResult:
    """Evaluate every design of ``grid`` not yet in ``out_dir/sweep.csv`` and append the results.

    workers: processes (default: every core). progress: a tqdm bar on stderr. limit: evaluate at
    most this many new designs (for tests and benchmarks), then stop as if killed. restart: delete
    the folder's sweep first. fold_set: the folds' plastic set (``pattern.materials.FOLD_SETS``).
    remote: evaluate on these remote evaluators (sim nodes over ROS) instead of worker processes;
    they build the default fold set, so another one is a ValueError. Raises ``ResumeError`` when
    another sweep holds the folder, or what it holds cannot be resumed.
    """
    if remote is not None and fold_set != DEFAULT_FOLD_SET:
        raise ValueError(f"fold set {fold_set}: sim nodes build the catapult with its folds {DEFAULT_FOLD_SET}")
    out_dir = Path(out_dir)
    with exclusive_folder(out_dir):
        if restart:
            remove_outputs(out_dir, (SWEEP_CSV, SWEEP_META))
        return _run_sweep_locked(out_dir, grid, preset, workers, progress, limit, fold_set, remote)


def _run_sweep_locked(out_dir: Path, grid: Grid, preset: str, workers: int | None, progress: bool,
                      limit: int | None, fold_set: str = DEFAULT_FOLD_SET,
                      remote: RemoteMap | None = None) -> SweepResult:
    _check_meta(out_dir, grid, preset, fold_set)
    path = out_dir / SWEEP_CSV
    if path.exists():
        _repair_tail(path)
    done = {(r["fold_angle_deg"], r["arm_length_m"]) for r in read_sweep(path)}
    todo = [d for d in grid.designs() if d not in done]
    skipped = grid.size - len(todo)
    if limit is not None:
        todo = todo[: max(0, int(limit))]
    start = time.perf_counter()
    new_file = not path.exists() or path.stat().st_size == 0
    pool = worker_map(workers, chunksize=2) if remote is None else nullcontext(None)
    with open(path, "a", newline="") as f, pool as pmap:
        writer = csv.writer(f)
        if new_file:
            writer.writerow(COLUMNS)
            f.flush()
        results: Iterable[Evaluation] = remote.evaluations(todo, preset) if remote is not None else \
            pmap(_evaluate_design, [(t, l, preset, fold_set) for t, l in todo])
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=grid.size, initial=skipped, unit="design", desc=f"sweep {grid}", smoothing=0.05)
        try:
            for result in results:
                writer.writerow(_row(result))
                f.flush()
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
    return SweepResult(path, grid, preset, len(todo), skipped, time.perf_counter() - start)


def sweep_arrays(out_dir: str | Path) -> dict[str, np.ndarray]:
    """The sweep of ``out_dir`` as arrays (theta deg, l m, distance m, stable), sorted theta-major."""
    rows = read_sweep(Path(out_dir) / SWEEP_CSV)
    rows.sort(key=lambda r: (r["fold_angle_deg"], r["arm_length_m"]))
    return {
        "fold_angle_deg": np.array([r["fold_angle_deg"] for r in rows]),
        "arm_length_m": np.array([r["arm_length_m"] for r in rows]),
        "distance_m": np.array([r["distance_m"] if math.isfinite(r["distance_m"]) else 0.0 for r in rows]),
        "stable": np.array([r["stable"] for r in rows], dtype=bool),
    }
