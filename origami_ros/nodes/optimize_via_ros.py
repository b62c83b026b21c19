"""`origami optimize --via-ros` and `origami sweep --via-ros`: the study evaluated on sim nodes.

The sim nodes are those this call starts here (``sim_nodes`` of them, namespaces sim0, sim1, ...)
and those already running elsewhere in the same ROS 2 domain (``namespaces``: on this machine or
on others; see the README on several machines). The ones started here are evaluation-only (paused,
so their live simulation leaves the CPU to ``evaluate``, and without ``/clock``: there is no live
node here) and are stopped at the end; the others are left running. The optimizer node spreads
the designs across all of them (``optimize.parallel.RemoteMap``): the same designs, scored by the
same rule, give the same results as in-process.
"""

from __future__ import annotations

import subprocess
from contextlib import contextmanager
from typing import Iterator, Sequence

import rclpy

from ..optimize.objective import DEFAULT_PRESET
from ..optimize.parallel import RemoteMap
from .bringup import sim_node_command, start_children, stop_process_groups
from .optimizer_node import OptimizerConfig, OptimizerNode, run_with_executor, spinning

LOCAL_PREFIX = "sim"          # the sim nodes started here live in sim0, sim1, ...
SIM_WAIT_S = 120.0            # start (rclpy and MuJoCo imports, a first build) and discovery, loaded machine


def local_namespaces(count: int) -> list[str]:
    return [f"{LOCAL_PREFIX}{i}" for i in range(count)]


def start_sim_nodes(count: int, preset: str, pattern: str = "catapult") -> tuple[list[str], list[subprocess.Popen]]:
    namespaces = local_namespaces(count)
    procs = start_children([sim_node_command(pattern, preset, ns, evaluation_only=True) for ns in namespaces],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return namespaces, procs


def all_namespaces(sim_nodes: int, namespaces: Sequence[str]) -> list[str]:
    """The local sim nodes' namespaces, then the given ones; ValueError when there is none, or a
    namespace is named twice (two nodes behind one name would answer each other's calls)."""
    remote = [ns.strip("/") for ns in namespaces]
    every = local_namespaces(sim_nodes) + remote
    if not every:
        raise ValueError("--via-ros needs at least one sim node: --sim-nodes N here, or --namespaces of running ones")
    twice = sorted({ns for ns in every if every.count(ns) > 1})
    if twice:
        here = f" (the {sim_nodes} started here use {', '.join(local_namespaces(sim_nodes))})" if sim_nodes else ""
        raise ValueError(f"sim node namespace {', '.join(twice)} is named twice{here}")
    return every


@contextmanager
def _sim_nodes_up(sim_nodes: int, namespaces: Sequence[str], preset: str, **config) -> Iterator[OptimizerNode]:
    """Start the local sim nodes, open an optimizer node on every namespace, and close it all after."""
    every = all_namespaces(sim_nodes, namespaces)
    procs = start_sim_nodes(sim_nodes, preset)[1] if sim_nodes else []
    rclpy.init()
    node = None
    try:
        node = OptimizerNode(OptimizerConfig(namespaces=tuple(every), preset=preset, **config))
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        stop_process_groups(procs)


def optimize_via_ros(out_dir, runs: int, generations: int, popsize: int | None, seed: int, preset: str,
                     sim_nodes: int = 2, namespaces: Sequence[str] = ()):
    """Same arguments and result as optimize.runs.run_optimize, evaluated on ROS sim nodes:
    ``sim_nodes`` started here and the running ones in ``namespaces``."""
    with _sim_nodes_up(sim_nodes, namespaces, preset, runs=runs, generations=generations, popsize=popsize or 0,
                       seed=seed, out_dir=str(out_dir)) as node:
        return run_with_executor(node, sim_wait_s=SIM_WAIT_S)


def sweep_via_ros(out_dir, grid, preset: str = DEFAULT_PRESET, sim_nodes: int = 2, namespaces: Sequence[str] = (),
                  restart: bool = False, progress: bool = True):
    """Same arguments and result as optimize.sweep.run_sweep, evaluated on ROS sim nodes."""
    from ..optimize.sweep import run_sweep

    with _sim_nodes_up(sim_nodes, namespaces, preset) as node, spinning(node, SIM_WAIT_S):
        remote: RemoteMap = node.remote_map()
        return run_sweep(out_dir, grid, preset=preset, progress=progress, restart=restart, remote=remote)
