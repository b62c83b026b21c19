"""Two hosts on one machine: sim nodes in one network namespace serve a sweep and CMA-ES run from
another, over DDS discovery across a veth pair, with the in-process results for the same seed.

The test makes the two "hosts" itself (root and ``ip netns`` needed, else it is skipped) and
removes them after, failure or not: namespaces A and B, a veth pair between them with TEST-NET-1
addresses (192.0.2.1/24 in A, 192.0.2.2/24 in B), loopback up, and a multicast route on the veth
(Fast DDS sends its multicast on each interface by itself; a DDS that goes by the routing table
needs the route). ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` discovery then reaches the other
namespace and nothing else: each namespace has only its loopback and its end of the pair, and with
the pair down the run finds no sim node. Every wait is bounded.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest

from origami_ros.optimize.runs import run_optimize
from origami_ros.optimize.sweep import Grid, run_sweep
from ros_harness import REPO, domain_for_this_run, ros_env

ADDRESSES = ("192.0.2.1/24", "192.0.2.2/24")   # TEST-NET-1 (RFC 5737): never routed anywhere
MULTICAST = "224.0.0.0/4"
SIM_NAMESPACES = ("host_a_0", "host_a_1")      # the ROS namespaces of the sim nodes in netns A
GRID = "3x2"
SEED, RUNS, GENERATIONS, POPSIZE = 4, 1, 2, 4
COMMAND_TIMEOUT_S = 150.0                      # one CLI call: start, discovery, the evaluations


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10, check=check)


def _why_not() -> str | None:
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    if subprocess.run(["ip", "netns", "list"], capture_output=True, timeout=10).returncode != 0:
        return "'ip netns' does not work here"
    try:
        import rclpy  # noqa: F401
    except ImportError:
        return "rclpy is not installed"
    return None


pytestmark = pytest.mark.skipif(_why_not() is not None, reason=_why_not() or "")


@contextmanager
def two_hosts() -> Iterator[tuple[str, str]]:
    """Network namespaces (A, B) joined by a veth pair; both removed on exit, whatever happened."""
    tag = str(os.getpid())
    a, b = f"origami_a{tag}", f"origami_b{tag}"
    veth = (f"oa{tag}"[:15], f"ob{tag}"[:15])
    made: list[str] = []
    try:
        for ns in (a, b):
            _ip("netns", "add", ns)
            made.append(ns)
        _ip("link", "add", veth[0], "type", "veth", "peer", "name", veth[1])
        for ns, dev, address in zip((a, b), veth, ADDRESSES):
            _ip("link", "set", dev, "netns", ns)
            _ip("-n", ns, "addr", "add", address, "dev", dev)
            _ip("-n", ns, "link", "set", "lo", "up")
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "route", "add", MULTICAST, "dev", dev)
        yield a, b
    finally:
        _ip("link", "del", veth[0], check=False)   # only there when setup stopped before moving it
        for ns in made:                             # removing a namespace removes its end of the pair
            _ip("netns", "del", ns, check=False)


def _env(domain: int) -> dict:
    return dict(ros_env(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")


def _sim_node(netns: str, namespace: str, domain: int, log: Path) -> subprocess.Popen:
    from origami_ros.nodes.bringup import sim_node_command

    command = sim_node_command("catapult", "default", namespace, evaluation_only=True) + ["-p", "publish_tf:=false"]
    return subprocess.Popen(["ip", "netns", "exec", netns, *command], cwd=REPO, env=_env(domain),
                            stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)


def _origami(netns: str, domain: int, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", "netns", "exec", netns, sys.executable, "-m", "origami_ros.cli", *args], cwd=REPO,
                          env=_env(domain), capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S)


def _sweep_rows(out: Path) -> list[tuple]:
    """Every recorded column of the sweep but the wall time, in grid order."""
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return sorted((r["fold_angle_deg"], r["arm_length_m"], r["distance_m"], r["stable"], r["launched"], r["sim_time_s"])
                  for r in rows)


def _candidates(out: Path) -> list:
    data = json.loads((out / "optimize.json").read_text())
    return [(c["fold_angle_deg"], c["arm_length_m"], c["distance_m"], c["stable"], c["launched"])
            for run in data["runs"] for g in run["generations"] for c in g["candidates"]]


def test_sim_nodes_on_another_host_serve_sweep_and_optimize_with_in_process_results(tmp_path):
    local_sweep = tmp_path / "local_sweep"
    run_sweep(local_sweep, Grid.parse(GRID), workers=1, progress=False)
    local_opt = run_optimize(tmp_path / "local_opt", runs=RUNS, generations=GENERATIONS, popsize=POPSIZE, seed=SEED,
                             workers=1, progress=False).json_path.parent
    domain = domain_for_this_run(offset=40)
    with two_hosts() as (host_a, host_b):
        sims = [_sim_node(host_a, ns, domain, tmp_path / f"{ns}.log") for ns in SIM_NAMESPACES]
        try:
            sweep = _origami(host_b, domain, "sweep", "--via-ros", "--namespaces", *SIM_NAMESPACES, "--grid", GRID,
                             "--out", str(tmp_path / "ros_sweep"))
            assert sweep.returncode == 0, sweep.stderr[-2000:]
            optimize = _origami(host_b, domain, "optimize", "--via-ros", "--namespaces", *SIM_NAMESPACES,
                                "--runs", str(RUNS), "--generations", str(GENERATIONS), "--popsize", str(POPSIZE),
                                "--seed", str(SEED), "--out", str(tmp_path / "ros_opt"))
            assert optimize.returncode == 0, optimize.stderr[-2000:]
        finally:
            for proc in sims:
                _stop(proc)
        logs = [(tmp_path / f"{ns}.log").read_text() for ns in SIM_NAMESPACES]
    # the nodes in A did the work (each was sent designs), and B started none of its own
    assert all("evaluate_design: first request" in log for log in logs), logs
    assert _sweep_rows(tmp_path / "ros_sweep") == _sweep_rows(local_sweep)
    assert len(_sweep_rows(local_sweep)) == Grid.parse(GRID).size
    assert _candidates(tmp_path / "ros_opt") == _candidates(local_opt)
    assert len(_candidates(local_opt)) == 1 + GENERATIONS * POPSIZE


def test_the_namespaces_are_gone_after_a_failure():
    with pytest.raises(RuntimeError, match="inside"):
        with two_hosts() as (host_a, host_b):
            names = (host_a, host_b)
            assert {host_a, host_b} <= set(_ip("netns", "list").stdout.split())
            raise RuntimeError("a failure inside")
    listed = _ip("netns", "list").stdout.split()
    assert not set(names) & set(listed)
