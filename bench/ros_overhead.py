"""What the ROS shell costs: sim_node flat out (real_time_factor 0, every topic at its default rate,
a subscriber on each) against the same catapult model stepped without ROS, and the ``evaluate``
round trip against the same episode in-process.

    MUJOCO_GL=egl .venv/bin/python bench/ros_overhead.py [--repeats 5] [--seconds 3] [--evaluations 3]

Two loops without ROS, in a process of their own with nothing else of this bench running (the node
is stopped with SIGSTOP meanwhile):
- bare: ``mujoco.mj_step`` over and over on the Simulation's model (no controls, no crease forces);
- floor: ``Simulation.step(200)`` over and over, the model's physics (motors, crease forces) in chunks
  inside MuJoCo (``sim.chunks``) with nothing else;
- live: ``LiveSimulation.advance_due()`` flat out, the loop the node's physics thread runs
  (``Simulation.step``: motors, crease forces, mj_step; the guard every 10 steps), minus ROS,
  from the start pose.
Then the node, reset to the start pose and resumed (SIGCONT), for as long. Repeats interleave the three, so a change of load on
a shared machine shows as spread between repeats rather than as a bias; the figures are medians,
and the ratios medians of each repeat's own ratio. Real-time factor: sim s per wall s (the node's
from the stamps of the ``joint_states`` it publishes).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from ros_harness import NodeProcess, domain_for_this_run, wait_for  # noqa: E402
from timing import ChildServer  # noqa: E402  (bench/timing.py beside this script)

WARM_S = 0.5      # wall s each loop runs before it is measured (the node: after its reset and resume)
TOPICS = ("joint_states", "flex_state", "flex_markers", "object_poses", "object_markers", "/clock", "/diagnostics")


def serve_baselines() -> None:
    """The loops without ROS, on the node's model (the catapult's default design), one per line of
    stdin ("bare S" or "live S": run for S wall seconds); each answers a JSON line with its
    real-time factor and CPU s per sim s. Idle between requests, blocked on stdin."""
    import mujoco

    from origami_ros.designs.catapult import catapult
    from origami_ros.sim import Simulation
    from origami_ros.sim.live import LiveSimulation

    sim = Simulation.from_preset(catapult(), "default")
    live = LiveSimulation(sim, 0.0)
    print("ready", flush=True)
    for line in sys.stdin:
        loop, seconds = line.split()
        wall, cpu, sim0 = time.perf_counter(), time.process_time(), live.stepped_s
        if loop == "bare":
            m, d = sim.model, sim.data
            t0 = d.time
            while time.perf_counter() - wall < float(seconds):
                for _ in range(20):
                    mujoco.mj_step(m, d)
            simulated = d.time - t0
            live.reset()
        elif loop == "floor":
            live.reset()
            t0 = sim.time
            while time.perf_counter() - wall < float(seconds):
                sim.step(200)
            simulated = sim.time - t0
            live.reset()
        else:
            live.reset()                  # the node's measurement starts from its reset too
            while time.perf_counter() - wall < WARM_S:
                live.advance_due()
            wall, cpu, sim0 = time.perf_counter(), time.process_time(), live.stepped_s
            while time.perf_counter() - wall < float(seconds):
                live.advance_due()
            simulated = live.stepped_s - sim0
        print(json.dumps({"rtf": simulated / (time.perf_counter() - wall),
                          "cpu": (time.process_time() - cpu) / simulated}), flush=True)


def baselines_server() -> ChildServer:
    """The baseline loops' process (``serve_baselines``), asked one loop ("bare" or "live" and seconds) at a time."""
    return ChildServer([sys.executable, __file__, "--serve-baselines"], env=dict(os.environ, MUJOCO_GL="egl"))


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (all its threads), from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Probe:
    """A bench-side node subscribed to everything the sim node publishes."""

    def __init__(self, domain: int):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseArray
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState, PointCloud2
        from visualization_msgs.msg import MarkerArray

        from origami_ros.ros.probe import open_probe, spin_until_shutdown

        kinds = {"joint_states": JointState, "flex_state": PointCloud2, "flex_markers": MarkerArray,
                 "object_poses": PoseArray, "object_markers": MarkerArray, "/clock": Clock,
                 "/diagnostics": DiagnosticArray}
        self.context, self.node, self.executor = open_probe("ros_overhead_probe", domain)
        self.counts: dict[str, int] = {}
        self.clients: dict = {}
        self.joint_time = None
        for topic in TOPICS:
            self.node.create_subscription(kinds[topic], topic, self._count(topic), 10)
        self.thread = threading.Thread(target=spin_until_shutdown, args=(self.context, self.executor), daemon=True)
        self.thread.start()

    def _count(self, topic: str):
        def callback(msg) -> None:
            self.counts[topic] = self.counts.get(topic, 0) + 1
            if topic == "joint_states":
                self.joint_time = (time.perf_counter(), msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
        return callback

    def call(self, kind, name: str, request, timeout: float = 120.0, tries: int = 4):
        """Call a service on a client kept for the run (no discovery in the timed path), sending the
        request again when no reply comes in ``timeout / tries`` s (every call here is idempotent: a
        request sent right as the node comes back from its SIGSTOP was lost once, in one run)."""
        client = self.clients.get(name)
        if client is None:
            client = self.clients[name] = self.node.create_client(kind, name)
            assert client.wait_for_service(timeout_sec=30.0), f"service {name} never appeared"
        for attempt in range(tries):
            done = threading.Event()
            future = client.call_async(request)
            future.add_done_callback(lambda _: done.set())
            if done.wait(timeout / tries):
                return future.result()
            client.remove_pending_request(future)
            print(f"no reply from {name} in {timeout / tries:g} s; sending it again", file=sys.stderr, flush=True)
        raise TimeoutError(f"no reply from {name} in {tries} tries of {timeout / tries:g} s")

    def close(self) -> None:
        from origami_ros.ros.probe import close_probe

        close_probe(self.context, self.node, self.executor)


def node_rtf(probe: Probe, pid: int, seconds: float) -> tuple[float, float, dict]:
    """Sim s per wall s seen on joint_states over ``seconds``, the node process's CPU s per sim s,
    and the topic rates seen (Hz)."""
    time.sleep(WARM_S)
    before = dict(probe.counts)
    w0, s0 = probe.joint_time
    c0 = process_cpu_s(pid)
    time.sleep(seconds)
    w1, s1 = probe.joint_time
    c1 = process_cpu_s(pid)
    rates = {t: (probe.counts.get(t, 0) - before.get(t, 0)) / (w1 - w0) for t in probe.counts}
    return (s1 - s0) / (w1 - w0), (c1 - c0) / (s1 - s0), rates


def _runs(values: list[float]) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="wall seconds per measurement")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--evaluations", type=int, default=3, help="evaluate round trips (0: none)")
    parser.add_argument("--serve-baselines", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve_baselines:
        serve_baselines()
        return 0
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    from std_srvs.srv import SetBool, Trigger

    domain = domain_for_this_run(150)
    log = Path(tempfile.mkdtemp()) / "sim_node.log"
    node = NodeProcess("origami_ros.nodes.sim_node",
                       ["--ros-args", "-p", "pattern:=catapult", "-p", "real_time_factor:=0"], domain, log)
    probe = Probe(domain)
    baselines = baselines_server()
    rows: list[dict] = []
    try:
        wait_for(lambda: probe.joint_time is not None, 60.0, what="joint_states")
        for _ in range(args.repeats):
            # the node from t = 0 like the live loop (a step's cost follows the scene's contacts)
            probe.call(SetBool, "set_pause", SetBool.Request(data=True))
            probe.call(Trigger, "reset", Trigger.Request())
            os.killpg(node.proc.pid, signal.SIGSTOP)      # nothing of this bench runs beside the baselines
            try:
                bare, live = baselines.ask(f"bare {args.seconds}"), baselines.ask(f"live {args.seconds}")
                floor = baselines.ask(f"floor {args.seconds}")
            finally:
                os.killpg(node.proc.pid, signal.SIGCONT)
            probe.call(SetBool, "set_pause", SetBool.Request(data=False))
            row = {"bare": bare["rtf"], "live": live["rtf"], "live_cpu": live["cpu"], "floor": floor["rtf"]}
            row["node"], row["node_cpu"], row["rates"] = node_rtf(probe, node.proc.pid, args.seconds)
            rows.append(row)
        round_trips = []
        if args.evaluations:
            probe.call(SetBool, "set_pause", SetBool.Request(data=True))
            probe.call(Trigger, "evaluate", Trigger.Request())  # warm: discovery, the first build
            for _ in range(args.evaluations):
                start = time.perf_counter()
                reply = json.loads(probe.call(Trigger, "evaluate", Trigger.Request()).message)
                round_trips.append((time.perf_counter() - start, reply["wall_time_s"]))
    finally:
        baselines.close(30)
        probe.close()
        node.stop()
    column = {k: [r[k] for r in rows] for k in ("bare", "floor", "live", "node")}
    print(f"catapult, preset default (0.5 ms step), {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}; {args.repeats} interleaved repeats of {args.seconds:g} s")
    print(f"bare mj_step loop            real-time factor {statistics.median(column['bare']):7.2f}  "
          f"(runs: {_runs(column['bare'])})")
    print(f"physics floor (in chunks)    real-time factor {statistics.median(column['floor']):7.2f}  "
          f"(runs: {_runs(column['floor'])})")
    print(f"live loop, no ROS            real-time factor {statistics.median(column['live']):7.2f}  "
          f"(runs: {_runs(column['live'])})")
    print(f"sim_node, every topic        real-time factor {statistics.median(column['node']):7.2f}  "
          f"(runs: {_runs(column['node'])})")
    vs_bare = [r["node"] / r["bare"] for r in rows]
    vs_live = [r["node"] / r["live"] for r in rows]
    vs_floor = [r["node"] / r["floor"] for r in rows]
    print(f"sim_node / physics floor     {statistics.median(vs_floor):.3f}  (runs: {_runs(vs_floor)}): the model's "
          f"own physics, stepped in chunks inside MuJoCo")
    print(f"sim_node / bare loop         {statistics.median(vs_bare):.3f}  (runs: {_runs(vs_bare)})")
    print(f"sim_node / live loop         {statistics.median(vs_live):.3f}  (runs: {_runs(vs_live)}): what ROS costs")
    print(f"live loop / bare loop        {statistics.median(column['live']) / statistics.median(column['bare']):.3f}"
          f"  (the model's physics on top of mj_step: motors, crease forces)")
    print(f"live loop / physics floor    {statistics.median(column['live']) / statistics.median(column['floor']):.3f}"
          f"  (the live loop's guard and bookkeeping)")
    cpu = [r["node_cpu"] / r["live_cpu"] for r in rows]
    print(f"CPU per sim s, node / live   {statistics.median(cpu):.3f}  (runs: {_runs(cpu)}; the node's process, "
          f"every thread, against the live loop's: what ROS costs, less sensitive to load)")
    rates = rows[-1]["rates"]
    print("topic rates seen, last repeat (Hz): " + ", ".join(f"{t} {rates.get(t, 0):.0f}" for t in TOPICS))
    if round_trips:
        print(f"evaluate round trip, live sim paused: {1000 * statistics.median(w for w, _ in round_trips):.1f} ms "
              f"(node-side {1000 * statistics.median(e for _, e in round_trips):.1f} ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
