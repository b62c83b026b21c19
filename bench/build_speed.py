"""What building a catapult design costs with this checkout against an earlier revision, and whether
the two build exactly the same thing.

Checks the earlier revision out into a temporary git worktree and starts one child process per code
base (its tree first on PYTHONPATH, this Python environment). Both build the same random designs,
interleaved round by round, and report the CPU time (time.process_time) of each part: the pattern
(``designs.catapult``), ``mesh_pattern`` (panels, validation, triangulation), the rest of
``build_model`` (masses, MJCF text), MuJoCo's compile and the crease set-up (``CreaseForces``). The
fastest of the rounds is kept per part. Each child also fingerprints every design's MJCF text and its
Simulation set-up (the crease forces' arrays, the start angles, the control and dof maps); any
difference is printed and the exit status is 1.

    .venv/bin/python bench/build_speed.py --before REV [--designs 200] [--rounds 3] [--seed 2026]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import ChildServer, random_designs, revision_tree  # noqa: E402  (bench/timing.py beside this script)

REPO = Path(__file__).resolve().parent.parent
PARTS = ("pattern", "mesh_pattern", "rest of build_model", "compile", "crease set-up")


def digest(*arrays) -> str:
    """A hash of arrays' dtypes, shapes and bytes (bit-exact equality, NaN included)."""
    import numpy as np

    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def build_all(designs: list[tuple[float, float]]) -> dict:
    """Run in the child: CPU seconds per part summed over the designs, and per design the hash of its
    MJCF text and of its Simulation's set-up."""
    import time

    import mujoco

    from origami_ros.designs import catapult
    from origami_ros.mesh.triangulate import mesh_pattern
    from origami_ros.model.mjcf import build_model
    from origami_ros.sim import Simulation
    from origami_ros.sim.creases import CreaseForces

    clock = time.process_time
    parts = dict.fromkeys(PARTS, 0.0)
    xml_hashes, setup_hashes = [], []
    for theta, length in designs:
        t0 = clock()
        pattern = catapult(theta, length)
        t1 = clock()
        mesh_pattern(pattern)
        t2 = clock()
        built = build_model(pattern)
        t3 = clock()
        mujoco.MjModel.from_xml_string(built.xml)
        t4 = clock()
        sim = Simulation(built, settle=False)  # compiles again; its crease set-up is timed next, alone
        t5 = clock()
        forces = CreaseForces(built, sim.model, sim.data, sim.creases.table)
        t6 = clock()
        for key, seconds in zip(PARTS, (t1 - t0, t2 - t1, (t3 - t2) - (t2 - t1), t4 - t3, t6 - t5)):
            parts[key] += seconds
        xml_hashes.append(hashlib.sha256(built.xml.encode()).hexdigest())
        c = sim.creases
        setup_hashes.append(digest(
            c.body_ids, c._slide_dofs, c._general, c._general_root, c._general_chain, c._dof_parent, c._seedable,
            c._interior, c.start_angles, c.rest, c.weights, c.dampers,
            *(getattr(c.table, f) for f in c.table.__dataclass_fields__),
            forces._slide_dofs, forces.start_angles, built.vertex_masses, built.mesh.flat, built.mesh.position,
            *(p.triangles for p in built.mesh.panels), sim._qpos_adr, sim._dof_adr, sim._home, sim.data.qpos))
    import origami_ros

    return {"parts": parts, "xml": xml_hashes, "setup": setup_hashes, "source": origami_ros.__file__}


def serve() -> int:
    """The child's loop: a JSON list of designs in, build_all's answer out, one line each."""
    from origami_ros.designs import catapult
    from origami_ros.model.mjcf import build_model

    build_model(catapult())  # imports and first-call costs stay out of the timing
    print("ready", flush=True)
    for line in sys.stdin:
        print(json.dumps(build_all([tuple(d) for d in json.loads(line)])), flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="the earlier git revision")
    parser.add_argument("--designs", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        return serve()
    if not args.before:
        parser.error("--before REV is required")
    sys.path.insert(0, str(REPO))
    designs = random_designs(args.designs, args.seed)
    request = json.dumps(designs)
    with revision_tree(args.before) as before_tree:
        children = {name: ChildServer([sys.executable, __file__, "--serve"],
                                      env=dict(os.environ, PYTHONPATH=str(tree)))
                    for name, tree in (("before", before_tree), ("after", REPO))}
        best = {name: dict.fromkeys(PARTS, float("inf")) for name in children}
        answers = {}
        for round_ in range(args.rounds):
            # alternate which code base goes first, so a slow spell of the machine hits both
            for name in (("before", "after") if round_ % 2 == 0 else ("after", "before")):
                answers[name] = children[name].ask(request)
                for key in PARTS:
                    best[name][key] = min(best[name][key], answers[name]["parts"][key])
        for child in children.values():
            child.close()
    for name, tree in (("before", before_tree), ("after", REPO)):
        assert answers[name]["source"].startswith(str(tree)), f"{name} imported {answers[name]['source']}"
    n = args.designs
    print(f"{n} random catapult designs, CPU ms per design, fastest of {args.rounds} interleaved rounds "
          f"(before: {args.before})\n")
    print(f"{'part':<22}{'before':>9}{'after':>9}{'speed-up':>10}")
    for key in PARTS + ("total",):
        b = sum(best["before"].values()) if key == "total" else best["before"][key]
        a = sum(best["after"].values()) if key == "total" else best["after"][key]
        print(f"{key:<22}{1e3 * b / n:9.2f}{1e3 * a / n:9.2f}{b / max(a, 1e-12):9.2f}x")
    bad = 0
    for what in ("xml", "setup"):
        for design, b, a in zip(designs, answers["before"][what], answers["after"][what]):
            if a != b:
                bad += 1
                print(f"differs ({what}): theta {design[0]!r} deg, l {design[1]!r} m")
    verdict = "identical" if not bad else f"{bad} DIFFERENCES"
    print(f"\nMJCF text and Simulation set-up of all {n} designs: {verdict}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
