"""Random catapult designs thrown with this checkout and with an earlier revision: whether the two
code bases give the same step counts, divergences and landing points.

Checks the earlier revision out into a temporary git worktree and runs each design with both code
bases (the earlier one put first on PYTHONPATH, in this Python environment), then prints the largest
difference in distance and final position and every design whose steps or divergence differ.

    MUJOCO_GL=egl .venv/bin/python bench/same_results.py --before REV [--designs 100] [--seed 2026]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "bench"))
from timing import random_designs, revision_tree  # noqa: E402  (bench/timing.py beside this script)


def throw_all(designs: list[tuple[float, float]]) -> list[dict]:
    """Run in the child: each design's steps, divergence, distance and final object positions."""
    from origami_ros.designs import catapult
    from origami_ros.sim import Simulation, run_episode

    out = []
    for theta, length in designs:
        report = run_episode(Simulation.from_pattern(catapult(theta, length)), until_decided=True)
        out.append({"steps": report.steps, "divergence": str(report.divergence) if report.divergence else None,
                    "distance_m": report.metric_values().get("distance_m", 0.0),
                    "objects": {k: [float(x) for x in v] for k, v in report.objects.items()}})
    return out


def run_with(source: Path, designs: list[tuple[float, float]]) -> list[dict]:
    env = dict(os.environ, PYTHONPATH=str(source), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    done = subprocess.run([sys.executable, __file__, "--child"], input=json.dumps(designs), env=env, cwd=source,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="the earlier git revision")
    parser.add_argument("--designs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(throw_all([tuple(d) for d in json.loads(sys.stdin.read())])))
        return 0
    if not args.before:
        parser.error("--before REV is required")
    sys.path.insert(0, str(REPO))
    designs = random_designs(args.designs, args.seed)
    with revision_tree(args.before) as before_tree:
        before = run_with(before_tree, designs)
    after = run_with(REPO, designs)
    worst, differing = 0.0, 0
    for design, b, a in zip(designs, before, after):
        worst = max(worst, abs(b["distance_m"] - a["distance_m"]),
                    *(abs(p - q) for k in b["objects"] for p, q in zip(b["objects"][k], a["objects"][k])))
        if b["steps"] != a["steps"] or b["divergence"] != a["divergence"]:
            differing += 1
            print(f"differs: theta {design[0]:.3f} deg, l {design[1]:.4f} m: steps {b['steps']} / {a['steps']}, "
                  f"divergence {b['divergence']} / {a['divergence']}")
    thrown = sum(1 for a in after if a["distance_m"] > 0)
    diverged = sum(1 for a in after if a["divergence"])
    print(f"{args.designs} designs ({thrown} thrown, {diverged} diverged): largest difference in distance or "
          f"final position {worst:.3g} m; {differing} with other steps or divergence (before {args.before})")
    return 1 if differing else 0


if __name__ == "__main__":
    raise SystemExit(main())
