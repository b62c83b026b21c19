"""Work the editor runs in the background while the page keeps answering: simulated runs and sweeps.

A ``RunJob`` simulates a pattern (its task, or ``origami fold``'s schedule to a fraction) in a
thread and keeps every recorded frame (``scene.scene_frame``), so the page can fetch the frames as
they appear and play, pause, step and scrub them. A ``SweepJob`` evaluates a coarse grid of a
registry design with the very function ``origami evaluate`` calls. Both can be stopped.
"""

from __future__ import annotations

import dataclasses
import itertools
import threading
import time
import traceback
from typing import Callable

import numpy as np

from ..pattern.errors import PatternError
from ..pattern.types import CreasePattern
from .scene import SheetMesh, scene_frame, scene_topology, sheet_mesh

# Frames are kept this often in simulated time: 60 per simulated second plays smoothly at real time.
FRAME_RATE_HZ = 60.0
# The longest run the page may ask for, s of simulated time (a run keeps every frame in memory).
MAX_RUN_SECONDS = 10.0
# origami fold's default length of run, s (its --seconds default)
FOLD_SECONDS = 3.0
_ids = itertools.count(1)


class _Stopped(Exception):
    """Raised inside a run's step callback to end it early when the page asks to stop."""


class Recorder:
    """Keeps a frame every ``1 / FRAME_RATE_HZ`` s of simulated time; the topology from the first call."""

    def __init__(self, stop: threading.Event, rate_hz: float = FRAME_RATE_HZ):
        self.stop = stop
        self.rate_hz = rate_hz
        self.lock = threading.Lock()
        self.topology: dict | None = None
        self.frames: list[dict] = []
        self._mesh: SheetMesh | None = None
        self._next_t = 0.0

    def __call__(self, sim, force: bool = False) -> None:
        if self.stop.is_set():
            raise _Stopped()
        if self._mesh is None:
            self._mesh = sheet_mesh(sim.model)
            with self.lock:
                self.topology = scene_topology(sim, self._mesh)
        if force or sim.time + 1e-12 >= self._next_t:
            frame = scene_frame(sim, self._mesh)
            with self.lock:
                self.frames.append(frame)
            self._next_t = sim.time + 1.0 / self.rate_hz


class RunJob:
    """One simulated run in a thread. kind: ``simulate`` (the pattern's task) or ``fold`` (to ``fraction``)."""

    def __init__(self, kind: str, work: Callable[[Recorder], dict]):
        self.id = next(_ids)
        self.kind = kind
        self.stop = threading.Event()
        self.recorder = Recorder(self.stop)
        self.done = False
        self.result: dict = {}
        self.error = ""
        self.started = time.perf_counter()
        self.wall_s = 0.0
        self.thread = threading.Thread(target=self._run, args=(work,), name=f"origami-gui-run-{self.id}",
                                       daemon=True)
        self.thread.start()

    def _run(self, work: Callable[[Recorder], dict]) -> None:
        try:
            self.result = work(self.recorder)
        except _Stopped:
            self.result = {"verdict": "stopped", "stable": True, "summary": "stopped from the page"}
        except PatternError as error:
            self.error = str(error)
        except Exception as error:  # noqa: BLE001 (a failed run is reported on the page, never a dead thread)
            traceback.print_exc()
            self.error = f"the run failed: {type(error).__name__}: {error}"
        finally:
            self.wall_s = time.perf_counter() - self.started
            self.done = True

    def cancel(self) -> None:
        self.stop.set()

    def since(self, first: int) -> dict:
        """Frames from index ``first`` on, and the run's state: what the page polls."""
        with self.recorder.lock:
            frames = self.recorder.frames[max(0, first):]
            total = len(self.recorder.frames)
            topology = self.recorder.topology if first == 0 else None
        return {"ok": True, "run": self.id, "kind": self.kind, "first": first, "frames": frames,
                "frame_count": total, "topology": topology, "done": self.done, "error": self.error,
                "wall_s": round(self.wall_s if self.done else time.perf_counter() - self.started, 3),
                **(self.result if self.done else {})}


def _verdict(report) -> dict:
    """The stability guard's verdict on a RunReport, for the page."""
    return {"stable": bool(report.stable),
            "verdict": "stable" if report.stable else f"diverged: {report.divergence}",
            "max_strain_percent": round(100.0 * report.max_edge_strain, 4),
            "summary": report.summary(), "seconds": report.seconds}


def simulate_work(pattern: CreasePattern, seconds: float, preset: str | None) -> Callable[[Recorder], dict]:
    """The pattern's task run for ``seconds`` under the guard, at accuracy ``preset`` (None: the file's)."""
    from ..sim import Simulation, run_episode
    from ..sim.controllers import controller_for

    def work(recorder: Recorder) -> dict:
        sim = Simulation.from_preset(pattern, preset)
        recorder(sim, force=True)
        report = run_episode(sim, seconds, on_step=recorder, controller=controller_for(pattern))
        recorder(sim, force=True)
        out = _verdict(report)
        out["objects"] = {name: [round(float(v), 6) for v in pos] for name, pos in report.objects.items()}
        out["metrics"] = {k: (float(v) if isinstance(v, (int, float, np.floating)) and not isinstance(v, bool)
                              else v) for k, v in report.metric_values().items()}
        return out

    return work


def fold_work(pattern: CreasePattern, fraction: float, seconds: float = FOLD_SECONDS) -> Callable[[Recorder], dict]:
    """``origami fold --to fraction``'s run (sim.folding.fold_pattern), its frames streamed; 0 shows the flat start."""
    from ..sim import Simulation
    from ..sim.folding import fold_pattern

    def work(recorder: Recorder) -> dict:
        if fraction <= 0.0:
            sim = Simulation.from_pattern(pattern)
            recorder(sim, force=True)
            return {"stable": True, "verdict": "stable", "summary": "flat: the fold at 0 %",
                    "fraction": 0.0, "max_strain_percent": 0.0}
        report = fold_pattern(pattern, fraction, seconds, on_step=recorder)
        out = _verdict(report.run)
        out.update({"summary": report.summary() + "\n" + report.run.summary(), "fraction": fraction,
                    "reached": bool(report.reached), "fold_fraction_reached": round(float(report.fraction), 4)})
        return out

    return work


@dataclasses.dataclass
class SweepJob:
    """A coarse grid over a registry family's two parameters, evaluated one design at a time in a thread.

    cells: per evaluated design, its parameter values, distance (m) and whether it failed.
    """

    family: str
    axes: tuple[tuple[str, list[float]], ...]
    evaluate: Callable[[dict], dict]
    cells: list[dict] = dataclasses.field(default_factory=list)
    done: bool = False
    error: str = ""

    def __post_init__(self) -> None:
        self.id = next(_ids)
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._run, name=f"origami-gui-sweep-{self.id}", daemon=True)
        self.thread.start()

    @property
    def total(self) -> int:
        return int(np.prod([len(values) for _, values in self.axes]))

    def _run(self) -> None:
        try:
            (name_a, values_a), (name_b, values_b) = self.axes
            for i, a in enumerate(values_a):
                for j, b in enumerate(values_b):
                    if self.stop.is_set():
                        return
                    result = self.evaluate({name_a: a, name_b: b})
                    with self.lock:
                        self.cells.append({"i": i, "j": j, "design": {name_a: a, name_b: b}, **result})
        except Exception as error:  # noqa: BLE001
            traceback.print_exc()
            self.error = f"the sweep failed: {type(error).__name__}: {error}"
        finally:
            self.done = True

    def cancel(self) -> None:
        self.stop.set()

    def state(self) -> dict:
        with self.lock:
            cells = list(self.cells)
        return {"ok": True, "sweep": self.id, "family": self.family, "done": self.done, "error": self.error,
                "total": self.total, "evaluated": len(cells), "cells": cells,
                "axes": [{"name": n, "values": v} for n, v in self.axes]}


def evaluate_design(family: str, values: dict, preset: str) -> dict:
    """``origami evaluate`` for a registry design: the very function it calls (optimize.objective.evaluate)."""
    from ..designs.registry import DESIGNS
    from ..optimize.objective import CATAPULT, evaluate

    if family != CATAPULT.name:
        known = ", ".join(DESIGNS)
        raise ValueError(f"only the {CATAPULT.name} design has an evaluation (the registry knows {known})")
    design = CATAPULT.design(values)
    result = evaluate(**design, preset=preset)
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in result.to_dict().items()}
