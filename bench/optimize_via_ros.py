"""CMA-ES through ROS against in-process: the same seed gives the same results; the throughput ratio.

    MUJOCO_GL=egl .venv/bin/python bench/optimize_via_ros.py [--repeats 5] [--generations 8] [--popsize 6] [--workers 2]

In-process evaluates each generation on ``--workers`` processes (``origami optimize --workers N``);
via ROS on as many evaluation-only sim nodes (``origami optimize --via-ros --sim-nodes N``), started
once before the first repeat and ready (their start is not timed: a lab's sim nodes run already).
The two alternate, ``--repeats`` times, each a fresh run in a fresh folder; the figures are medians,
the ratio the median of each repeat's own ratio. Goal: via ROS at least 0.95 of in-process.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def candidates(path: Path) -> list:
    data = json.loads(path.read_text())
    return [(c["fold_angle_deg"], c["arm_length_m"], c["distance_m"])
            for r in data["runs"] for g in r["generations"] for c in g["candidates"]]


def _runs(values: list[float]) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--generations", type=int, default=8)
    parser.add_argument("--popsize", type=int, default=6)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    from origami_ros.nodes.optimize_via_ros import SIM_WAIT_S, _sim_nodes_up
    from origami_ros.nodes.optimizer_node import spinning
    from origami_ros.optimize.runs import run_optimize

    settings = dict(runs=1, generations=args.generations, popsize=args.popsize, seed=args.seed, progress=False)
    local_s, ros_s, same = [], [], []
    with tempfile.TemporaryDirectory() as tmp, _sim_nodes_up(args.workers, (), "default") as node, \
            spinning(node, SIM_WAIT_S):
        for i in range(args.repeats):
            local = run_optimize(Path(tmp) / f"local{i}", workers=args.workers, **settings)
            remote = run_optimize(Path(tmp) / f"ros{i}", map_fn=node.remote_map(), **settings)
            local_s.append(local.wall_time_s)
            ros_s.append(remote.wall_time_s)
            same.append(candidates(local.json_path) == candidates(remote.json_path))
            n = len(candidates(local.json_path))
    ratios = [a / b for a, b in zip(local_s, ros_s)]
    print(f"CMA-ES, 1 run of {args.generations} generations of {args.popsize} plus the start = {n} evaluations, "
          f"seed {args.seed}; {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; "
          f"{args.repeats} interleaved repeats")
    print(f"in-process, {args.workers} workers   {statistics.median(local_s):6.2f} s "
          f"({n / statistics.median(local_s):.1f} evaluations/s; runs: {_runs(local_s)})")
    print(f"via ROS, {args.workers} sim nodes    {statistics.median(ros_s):6.2f} s "
          f"({n / statistics.median(ros_s):.1f} evaluations/s; runs: {_runs(ros_s)})")
    print(f"throughput ratio        {statistics.median(ratios):.3f} (via ROS / in-process; runs: {_runs(ratios)}; "
          f"goal >= 0.95)")
    print(f"same results            {'yes' if all(same) else 'NO'} ({sum(same)} of {len(same)} repeats)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
