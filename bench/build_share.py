"""Where a catapult evaluation's time goes, with the build's reuse between designs and without it:
the pattern, the model builder (panels, mesh, masses, MJCF text), MuJoCo's compile, the
Simulation's set-up, the settling and the episode, over random designs (CPU time of this process,
so other work on the machine does not count).

Each design is evaluated both ways, back to back, the order alternating from design to design, so
a slow spell of the machine hits both. With reuse: the MJCF text from its structure's cached
template, the compile from a kept ``MjSpec``, the crease set-up's model index and edge map from
their caches (the default). Without: every design built as if it were the first one,
``without_reuse``. Both ways must give the same text, the same compiled model (``mj_saveModel``'s
bytes) and the same episode; any difference is printed and the exit status is 1. Then the default
catapult's compile four ways, fastest of 30: from its MJCF text, the parse alone, and a kept spec's
compile and recompile.

``--profile`` adds where the build's time goes inside: cProfile's cumulative time per design of the
build's steps (``PROFILED``; cProfile's own cost inflates them), both ways, over the same designs.

    MUJOCO_GL=egl .venv/bin/python bench/build_share.py [--designs 40] [--profile]
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Iterator
from unittest import mock

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from origami_ros.designs import catapult  # noqa: E402
from origami_ros.model import mjcf  # noqa: E402
from origami_ros.model.mjcf import build_model  # noqa: E402
from origami_ros.sim import Simulation, creases, run_episode  # noqa: E402
from origami_ros.sim import simulation  # noqa: E402
from timing import random_designs  # noqa: E402  (bench/timing.py beside this script)

PARTS = ("pattern", "builder", "compile", "set-up", "settling", "episode")
BUILD = PARTS[:4]
WAYS = ("with reuse", "without")
# the build's steps --profile reports: (label, file name ending, function name)
PROFILED = (("catapult(): the pattern", "designs/catapult.py", "catapult"),
            ("detect_panels: the panels, checked", "pattern/panels.py", "detect_panels"),
            ("triangulation", "mesh/triangulate.py", "_triangulate_panel"),
            ("lumped masses", "model/mjcf.py", "lumped_masses"),
            ("membrane and bending row sums", "model/mjcf.py", "membrane_row_sums"),
            ("", "model/mjcf.py", "bending_row_sums"),
            ("face damping times", "model/mjcf.py", "face_damping_time"),
            ("MJCF text (template, or tree without)", "model/mjcf.py", "mjcf_text"),
            ("", "model/mjcf.py", "write_mjcf"),
            ("MuJoCo compile (text or kept spec)", "model/compile.py", "compile_built"),
            ("", "bench/build_share.py", "compile_text"),
            ("crease table", "sim/creases.py", "crease_table"),
            ("crease forces' set-up", "sim/creases.py", "__init__"),
            ("Simulation.reset", "sim/simulation.py", "reset"))


def compile_text(built) -> mujoco.MjModel:
    """The compile without a kept spec: MuJoCo parses the text and compiles it."""
    return mujoco.MjModel.from_xml_string(built.xml)


@contextlib.contextmanager
def without_reuse() -> Iterator[None]:
    """Build as if every design were the first: the MJCF text written through ElementTree with every
    value in place, the compile from that text, the crease set-up's index and edge map computed anew."""
    with contextlib.ExitStack() as stack:
        for target, name, fresh in ((mjcf, "mjcf_text", mjcf.write_mjcf),
                                    (simulation, "compile_built", compile_text),
                                    (creases, "vertex_index", creases.vertex_index.__wrapped__),
                                    (creases, "_edges_of", creases._edges_of.__wrapped__)):
            stack.enter_context(mock.patch.object(target, name, fresh))
        yield


def model_bytes(model: mujoco.MjModel) -> bytes:
    """The whole compiled model as MuJoCo saves it (bit-exact equality of every field)."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


def evaluate(theta: float, length: float) -> tuple[list[float], tuple]:
    """CPU s of each of PARTS for one design, and what it built and threw (text, model, episode)."""
    clock = time.process_time
    t0 = clock()
    pattern = catapult(theta, length)
    t1 = clock()
    built = build_model(pattern)
    t2 = clock()
    compiled = simulation.compile_built(built)  # the compile alone, timed apart from the set-up
    t3 = clock()
    sim = Simulation(built, settle=False)
    t4 = clock()
    sim.settle()
    t5 = clock()
    report = run_episode(sim, until_decided=True)
    t6 = clock()
    seconds = [t1 - t0, t2 - t1, t3 - t2, (t4 - t3) - (t3 - t2), t5 - t4, t6 - t5]
    # the report less its wall-clock figures
    timeless = replace(report, wall_time_s=0.0, steps_per_second=0.0, real_time_factor=0.0)
    return seconds, (built.xml, model_bytes(compiled), repr(timeless))


def profile_build(designs: list[tuple[float, float]]) -> dict[str, dict[str, float]]:
    """cProfile's cumulative CPU s per PROFILED label over building ``designs`` (pattern, model,
    Simulation set-up), each way."""
    import cProfile
    import pstats

    out = {}
    for way in WAYS:
        profiler = cProfile.Profile()
        with contextlib.ExitStack() as stack:
            if way == "without":
                stack.enter_context(without_reuse())
            build_model(catapult(*designs[-1]))  # first-call costs (templates, specs) out of the way
            profiler.enable()
            for theta, length in designs:
                Simulation(build_model(catapult(theta, length)), settle=False)
            profiler.disable()
        stats = pstats.Stats(profiler).stats

        def cumulative(ending: str, function: str) -> float:
            return sum(c for (file, _, func), (_, _, _, c, _) in stats.items()
                       if file.endswith(ending) and func == function)

        label = ""
        sums: dict[str, float] = {}
        for name, ending, function in PROFILED:
            label = name or label
            sums[label] = sums.get(label, 0.0) + cumulative(ending, function)
        sums["pattern, build_model and Simulation(...)"] = sum(
            cumulative(ending, function) for ending, function in
            (("sim/simulation.py", "__init__"), ("model/mjcf.py", "build_model"), ("designs/catapult.py", "catapult")))
        out[way] = sums
    return out


def mjspec_costs(repeats: int = 30) -> dict[str, float]:
    """CPU s, fastest of ``repeats``, of compiling the default catapult four ways: from its MJCF text,
    the parse alone, and a kept MjSpec's compile and recompile."""
    xml = build_model(catapult()).xml
    spec = mujoco.MjSpec.from_string(xml)
    model = spec.compile()
    data = mujoco.MjData(model)
    ways = {"MjModel.from_xml_string(xml)": lambda: mujoco.MjModel.from_xml_string(xml),
            "MjSpec.from_string(xml), the parse": lambda: mujoco.MjSpec.from_string(xml),
            "spec.compile() of a kept spec": spec.compile,
            "spec.recompile(model, data)": lambda: spec.recompile(model, data)}
    best = {}
    for name, way in ways.items():
        times = []
        for _ in range(repeats):
            start = time.process_time()
            way()
            times.append(time.process_time() - start)
        best[name] = min(times)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", action="store_true", help="also profile the build's steps")
    args = parser.parse_args()
    designs = random_designs(args.designs, args.seed)
    parts = {way: dict.fromkeys(PARTS, 0.0) for way in WAYS}
    run_episode(Simulation.from_pattern(catapult(*designs[0])), until_decided=True)  # kernels loaded
    differ = []
    for k, (theta, length) in enumerate(designs):
        results = {}
        for way in (WAYS if k % 2 == 0 else WAYS[::-1]):
            with contextlib.ExitStack() as stack:
                if way == "without":
                    stack.enter_context(without_reuse())
                seconds, results[way] = evaluate(theta, length)
            for key, s in zip(PARTS, seconds):
                parts[way][key] += s
        if results[WAYS[0]] != results[WAYS[1]]:
            differ.append((theta, length))
    n = args.designs
    totals = {way: sum(parts[way].values()) for way in WAYS}
    print(f"{n} random catapult designs, CPU ms per design, each evaluated both ways back to back\n")
    print(f"{'part':<10}{WAYS[0]:>12}{WAYS[1]:>10}{'saved':>8}")
    for key in PARTS:
        a, b = (1e3 * parts[way][key] / n for way in WAYS)
        print(f"{key:<10}{a:12.2f}{b:10.2f}{b - a:8.2f}")
    builds = {way: sum(parts[way][key] for key in BUILD) for way in WAYS}
    a, b = (1e3 * builds[way] / n for way in WAYS)
    print(f"{'build':<10}{a:12.2f}{b:10.2f}{b - a:8.2f}")
    a, b = (1e3 * totals[way] / n for way in WAYS)
    print(f"{'all':<10}{a:12.2f}{b:10.2f}{b - a:8.2f}")
    a, b = (100 * builds[way] / totals[way] for way in WAYS)
    print(f"\nbuild and compile, share of an evaluation: {a:.1f} % with reuse, {b:.1f} % without")
    for theta, length in differ:
        print(f"differs: theta {theta!r} deg, l {length!r} m")
    print(f"MJCF text, compiled model and episode of all {n} designs: "
          f"{'identical' if not differ else f'{len(differ)} DIFFERENCES'}")
    if args.profile:
        profiled = profile_build(designs)
        print(f"\ninside the build, cProfile's cumulative ms per design ({n} designs):")
        print(f"{'step':<38}{WAYS[0]:>12}{WAYS[1]:>10}")
        for label in profiled[WAYS[0]]:
            a, b = (1e3 * profiled[way][label] / n for way in WAYS)
            print(f"{label:<38}{a:12.2f}{b:10.2f}")
    print("\nthe default catapult's compile, fastest of 30:")
    for name, seconds in mjspec_costs().items():
        print(f"  {name:<38} {1e3 * seconds:6.2f} ms")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
