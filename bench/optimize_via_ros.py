"""CMA-ES through ROS against in-process: the same seed gives the same results; the throughput ratio.

    MUJOCO_GL=egl .venv/bin/python bench/optimize_via_ros.py [--repeats 5] [--generations 8] [--popsize 6] [--workers 2]

In-process evaluates each generation on ``--workers`` processes (``origami optimize --workers N``);
via ROS on as many evaluation-only sim nodes (``origami optimize --via-ros --sim-nodes N``), started
once before the first repeat and ready (their start is not timed: a lab's sim nodes run already).
The in-process side runs in a process of its own without ROS (forking workers from a process with
DDS threads can deadlock them). Both sides are warm: that process has evaluated a design before the
pool's workers fork from it (imports, compiled kernels), and each sim node has run an episode.
The two alternate, ``--repeats`` times, each a fresh run in a fresh folder; the figures are medians,
the ratio the median of each repeat's own ratio. Goal: via ROS at least 0.95 of in-process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))

WARM_DESIGN = (130.0, 0.11)     # theta deg, l m: evaluated before the timed runs
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from timing import ChildServer  # noqa: E402  (bench/timing.py beside this script)


def candidates(path: Path) -> list:
    data = json.loads(path.read_text())
    return [(c["fold_angle_deg"], c["arm_length_m"], c["distance_m"])
            for r in data["runs"] for g in r["generations"] for c in g["candidates"]]


def own_cpu_s() -> float:
    """CPU s of this process, every thread."""
    return time.process_time()


def children_cpu_s() -> float:
    """CPU s of this process's children that have ended (the in-process run's pool workers)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def process_cpu_s(pid: int) -> float:
    """CPU s of a running process (a sim node), every thread, from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def round_trips(node, count: int = 20) -> tuple[float, float]:
    """Median wall s of an ``evaluate_design`` round trip carrying a design out of range (refused at
    once: the call without the episode), and of a bare service (``set_pause``), to the first sim
    node, one at a time (the node idle otherwise)."""
    from rcl_interfaces.srv import SetParametersAtomically
    from std_srvs.srv import SetBool

    from origami_ros.nodes.optimizer_node import _double, _ns, _wait

    client = node.clients_[0]
    pause = node.create_client(SetBool, f"{_ns(client.namespace)}/set_pause")
    while not pause.service_is_ready():
        time.sleep(0.05)
    design, bare = [], []
    for i in range(count):
        request = SetParametersAtomically.Request(parameters=[_double("design.fold_angle_deg", -1.0 - i),
                                                              _double("design.arm_length_m", WARM_DESIGN[1])])
        start = time.perf_counter()
        assert not _wait(client.evaluate_service.call_async(request), 10.0).result.successful
        design.append(time.perf_counter() - start)
        start = time.perf_counter()
        _wait(pause.call_async(SetBool.Request(data=True)), 10.0)
        bare.append(time.perf_counter() - start)
    node.destroy_client(pause)
    return statistics.median(design), statistics.median(bare)


def _runs(values: list[float]) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def serve_in_process(workers: int, settings: dict) -> None:
    """The in-process side, in a process with no ROS in it (forking workers from a process that
    runs DDS threads can deadlock them): warm, then one run per line of stdin (a folder), each
    answered with a JSON line of its wall time, CPU s (this process and its ended workers) and
    candidates."""
    from origami_ros.optimize.objective import CatapultObjective
    from origami_ros.optimize.runs import run_optimize

    CatapultObjective()(WARM_DESIGN)   # imports and compiled kernels, inherited by the forked workers
    print("ready", flush=True)
    for line in sys.stdin:
        cpu = own_cpu_s() + children_cpu_s()
        result = run_optimize(Path(line.strip()), workers=workers, **settings)
        print(json.dumps({"wall": result.wall_time_s, "cpu": own_cpu_s() + children_cpu_s() - cpu,
                          "candidates": candidates(result.json_path)}), flush=True)


def in_process_server(args: argparse.Namespace) -> ChildServer:
    """The in-process side's process (``serve_in_process``), asked one run (a result folder) at a time."""
    return ChildServer([sys.executable, __file__, "--serve-in-process", "--workers", str(args.workers),
                        "--generations", str(args.generations), "--popsize", str(args.popsize), "--seed",
                        str(args.seed)])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--generations", type=int, default=8)
    parser.add_argument("--popsize", type=int, default=6)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--queue-depth", type=int, default=None,
                        help="designs each sim node holds at once (default: the optimizer node's QUEUE_DEPTH)")
    parser.add_argument("--serve-in-process", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    settings = dict(runs=1, generations=args.generations, popsize=args.popsize, seed=args.seed, progress=False)
    if args.serve_in_process:
        serve_in_process(args.workers, settings)
        return 0
    import rclpy

    from origami_ros.nodes.bringup import stop_process_groups
    from origami_ros.nodes.optimize_via_ros import SIM_WAIT_S, start_sim_nodes
    from origami_ros.nodes.optimizer_node import OptimizerConfig, OptimizerNode, spinning
    from origami_ros.optimize.runs import run_optimize

    local_s, ros_s, local_cpu, ros_cpu, own_cpu, same = [], [], [], [], [], []
    in_process = in_process_server(args)
    namespaces, procs = start_sim_nodes(args.workers, "default")
    rclpy.init()
    node = OptimizerNode(OptimizerConfig(namespaces=tuple(namespaces)))
    for client in node.clients_:
        client.queue_depth = args.queue_depth or client.queue_depth
    try:
        with tempfile.TemporaryDirectory() as tmp, spinning(node, SIM_WAIT_S):
            # steady state on both sides: each sim node has run an episode (the in-process side is warm)
            list(node.remote_map().evaluations([WARM_DESIGN] * args.workers, "default"))
            for i in range(args.repeats):
                local = in_process.ask(str(Path(tmp) / f"local{i}"))
                own, cpu = own_cpu_s(), own_cpu_s() + sum(process_cpu_s(p.pid) for p in procs)
                remote = run_optimize(Path(tmp) / f"ros{i}", map_fn=node.remote_map(), **settings)
                ros_cpu.append(own_cpu_s() + sum(process_cpu_s(p.pid) for p in procs) - cpu)
                own_cpu.append(own_cpu_s() - own)
                local_s.append(local["wall"])
                local_cpu.append(local["cpu"])
                ros_s.append(remote.wall_time_s)
                theirs = [tuple(c) for c in local["candidates"]]
                same.append(theirs == candidates(remote.json_path))
                n = len(theirs)
            design_trip, bare_trip = round_trips(node)
    finally:
        in_process.close()
        node.destroy_node()
        rclpy.try_shutdown()
        stop_process_groups(procs)
    ratios = [a / b for a, b in zip(local_s, ros_s)]
    cpu_ratios = [b / a for a, b in zip(local_cpu, ros_cpu)]
    print(f"CMA-ES, 1 run of {args.generations} generations of {args.popsize} plus the start = {n} evaluations, "
          f"seed {args.seed}; {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; "
          f"{args.repeats} interleaved repeats")
    print(f"in-process, {args.workers} workers   {statistics.median(local_s):6.2f} s "
          f"({n / statistics.median(local_s):.1f} evaluations/s; runs: {_runs(local_s)})")
    print(f"via ROS, {args.workers} sim nodes    {statistics.median(ros_s):6.2f} s "
          f"(each holding {node.clients_[0].queue_depth} designs at once; "
          f"{n / statistics.median(ros_s):.1f} evaluations/s; runs: {_runs(ros_s)})")
    print(f"throughput ratio        {statistics.median(ratios):.3f} (via ROS / in-process; runs: {_runs(ratios)}; "
          f"goal >= 0.95)")
    print(f"CPU s, via ROS / in-process {statistics.median(cpu_ratios):.3f} (runs: {_runs(cpu_ratios)}; every "
          f"process of each, this one included: what ROS costs, less sensitive to load)")
    print(f"same results            {'yes' if all(same) else 'NO'} ({sum(same)} of {len(same)} repeats)")
    print(f"this process's CPU per evaluation via ROS {1e3 * statistics.median(own_cpu) / n:.1f} ms (the optimizer: "
          f"CMA-ES, checkpoints, the service clients and their executor)")
    print(f"round trip to an idle sim node: a refused evaluate_design {1e3 * design_trip:.2f} ms, a bare "
          f"service (set_pause) {1e3 * bare_trip:.2f} ms (median of 20)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
