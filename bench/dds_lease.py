"""Whether a sim node's services come back after it was out of reach for a while: its process frozen
(SIGSTOP, then SIGCONT: a suspended machine, a debugger), or its network link down (two network
namespaces joined by a veth pair, as test/test_multihost.py makes them; root only). DDS drops a
participant it has not heard from for its lease (20 s with Fast DDS), so the figures that matter are
those of a cut shorter and one longer than that.

    .venv/bin/python bench/dds_lease.py [--freeze 12 25] [--outage 25] [--trials 4] [--wait 30]

Each trial starts a fresh evaluation-only sim node on a domain of its own, sees its ``set_pause``
service, cuts it off, lets it back, and then waits up to ``--wait`` s for a reply to ``set_pause``
(frozen) or for the service to be seen again (outage). Prints, per kind and length, how many trials
came back and how long after the cut ended.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
sys.path.insert(0, str(REPO))

from ros_harness import NodeProcess, domain_for_this_run  # noqa: E402  (test/ros_harness.py)

SERVICE = "set_pause"
START_S = 90.0           # a node's start and discovery, loaded machine


def _open(domain: int, service: str = SERVICE):
    """A probe node on ``domain``, spun in a thread, and its client of the sim node's ``service``."""
    from std_srvs.srv import SetBool

    from origami_ros.ros.probe import open_probe, spin_until_shutdown

    context, node, executor = open_probe("dds_lease_probe", domain)
    threading.Thread(target=spin_until_shutdown, args=(context, executor), daemon=True).start()
    return (context, node, executor), node.create_client(SetBool, service)


def _answer_within(client, wait_s: float) -> float | None:
    """Seconds until the service answers a call (sent again every 5 s: a request sent before the
    node is matched again is lost), or None when it does not within ``wait_s``."""
    from std_srvs.srv import SetBool

    start = time.monotonic()
    while time.monotonic() - start < wait_s:
        if client.service_is_ready():
            future = client.call_async(SetBool.Request(data=True))
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            if done.wait(min(5.0, max(0.0, wait_s - (time.monotonic() - start)))):
                return time.monotonic() - start
            client.remove_pending_request(future)
        else:
            time.sleep(0.1)
    return None


def freeze_trial(stop_s: float, wait_s: float, offset: int) -> float | None:
    """One frozen-process trial: seconds after SIGCONT until the node answers, or None."""
    from origami_ros.ros.probe import close_probe

    domain = domain_for_this_run(offset)
    log = Path(tempfile.mkdtemp()) / "sim_node.log"
    node = NodeProcess("origami_ros.nodes.sim_node", ["--ros-args", "-p", "pattern:=catapult",
                                                      "-p", "start_paused:=true"], domain, log)
    probe, client = _open(domain)
    try:
        if not client.wait_for_service(timeout_sec=START_S):
            raise RuntimeError(f"the sim node never appeared (log: {log})")
        os.killpg(node.proc.pid, signal.SIGSTOP)
        time.sleep(stop_s)
        os.killpg(node.proc.pid, signal.SIGCONT)
        return _answer_within(client, wait_s)
    finally:
        close_probe(*probe)
        node.stop()


def serve_probe(domain: int, namespace: str) -> None:
    """In the other network namespace: once the node's service is seen, print '<unix time> <0|1>'
    (seen or not) every 0.1 s until stdin closes."""
    from origami_ros.ros.probe import close_probe

    probe, client = _open(domain, f"/{namespace}/{SERVICE}")
    print("seen" if client.wait_for_service(timeout_sec=START_S) else "never", flush=True)
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    while not stop.wait(0.1):
        print(f"{time.time():.2f} {int(client.service_is_ready())}", flush=True)
    close_probe(*probe)


def outage_trial(down_s: float, wait_s: float, offset: int) -> float | None:
    """One network-outage trial: seconds after the link came back until the service is seen, or None."""
    from test_multihost import MULTICAST, _env, _ip, _sim_node, _stop, two_hosts

    domain = domain_for_this_run(offset)
    with two_hosts() as (host_a, host_b):
        (link,) = [line.split(":")[1].strip().split("@")[0] for line in _ip("-n", host_a, "-o", "link").stdout
                   .splitlines() if "@" in line]
        sim = _sim_node(host_a, "lease_a", domain, Path(tempfile.mkdtemp()) / "sim_node.log")
        probe = subprocess.Popen(["ip", "netns", "exec", host_b, sys.executable, __file__, "--serve-probe",
                                  str(domain)], env=_env(domain), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                 text=True)
        try:
            if probe.stdout.readline().strip() != "seen":
                raise RuntimeError("the sim node was never seen from the other namespace")
            _ip("-n", host_a, "link", "set", link, "down")
            time.sleep(down_s)
            _ip("-n", host_a, "link", "set", link, "up")
            _ip("-n", host_a, "route", "add", MULTICAST, "dev", link, check=False)  # a link down drops it
            back = time.time()
            for line in probe.stdout:
                stamp, seen = line.split()
                if float(stamp) > back and seen == "1":
                    return float(stamp) - back
                if float(stamp) > back + wait_s:
                    return None
            return None
        finally:
            probe.stdin.close()
            probe.kill()
            _stop(sim)


def _summary(kind: str, seconds: float, results: list[float | None]) -> str:
    back = [r for r in results if r is not None]
    after = f", {min(back):.1f} to {max(back):.1f} s after" if back else ""
    return f"{kind} {seconds:g} s: back in {len(back)} of {len(results)} trials{after}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--freeze", type=float, nargs="*", default=[12.0, 25.0], help="seconds the process is stopped")
    parser.add_argument("--outage", type=float, nargs="*", default=[25.0], help="seconds the link is down (root)")
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--wait", type=float, default=30.0, help="seconds to wait for it after the cut ends")
    parser.add_argument("--serve-probe", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve_probe is not None:   # in the other namespace, over the subnet its parent set
        serve_probe(args.serve_probe, "lease_a")
        return 0
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # this machine's own trials stay on it
    cuts = [("process frozen", seconds, freeze_trial) for seconds in args.freeze]
    if os.geteuid() == 0:  # network namespaces need root
        cuts += [("link down", seconds, outage_trial) for seconds in args.outage]
    lines, offset = [], 0
    for kind, seconds, trial in cuts:
        results = []
        for k in range(args.trials):
            offset += 1
            results.append(trial(seconds, args.wait, offset))
            print(f"{kind} {seconds:g} s, trial {k + 1}: {results[-1]}", flush=True)
        lines.append(_summary(kind, seconds, results))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
