"""The optimizer node over real DDS: CMA-ES through sim nodes' `evaluate` gives the same results as
in-process with the same seed, and a sim node that stops answering costs a retry, not the run."""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest

from origami_ros.optimize.runs import run_optimize
from ros_harness import REPO, NodeProcess, domain_for_this_run, ros_env, wait_for

SEED, POPSIZE, GENERATIONS = 5, 4, 3


def _sim_node(ns: str, domain: int, tmp_path) -> NodeProcess:
    return NodeProcess("origami_ros.nodes.sim_node",
                       ["--ros-args", "-r", f"__ns:=/{ns}", "-p", "pattern:=catapult", "-p", "real_time_factor:=0.0"],
                       domain, tmp_path / f"{ns}.log")


def _candidates(data: dict) -> list:
    return [(c["fold_angle_deg"], c["arm_length_m"], c["distance_m"])
            for g in data["runs"][0]["generations"] for c in g["candidates"]]


@pytest.fixture()
def reference(tmp_path):
    result = run_optimize(tmp_path / "inprocess", runs=1, generations=GENERATIONS, popsize=POPSIZE, seed=SEED,
                          workers=1, progress=False)
    return json.loads(result.json_path.read_text())


def test_optimizer_node_matches_in_process_and_survives_a_silent_sim_node(tmp_path, reference):
    domain = domain_for_this_run(offset=150)
    sims = [_sim_node(ns, domain, tmp_path) for ns in ("sim0", "sim1")]
    out = tmp_path / "via_ros"
    optimizer = None
    try:
        optimizer = subprocess.Popen(
            [sys.executable, "-m", "origami_ros.nodes.optimizer_node", "--ros-args", "-p", "namespaces:=[sim0, sim1]",
             "-p", "runs:=1", "-p", f"generations:={GENERATIONS}", "-p", f"popsize:={POPSIZE}", "-p", f"seed:={SEED}",
             "-p", f"out_dir:={out}", "-p", "timeout_s:=8.0"],
            cwd=REPO, env=ros_env(domain), stdout=open(tmp_path / "optimizer.log", "w"), stderr=subprocess.STDOUT)
        # once the first generation is in, one sim node stops answering (frozen, not gone)
        wait_for(lambda: (out / "optimize.json").exists() and
                 len(json.loads((out / "optimize.json").read_text())["runs"][0]["generations"]) >= 2,
                 timeout=120, what="the first generations through ROS")
        sims[1].proc.send_signal(signal.SIGSTOP)
        assert optimizer.wait(timeout=240) == 0, (tmp_path / "optimizer.log").read_text()
    finally:
        if optimizer is not None and optimizer.poll() is None:
            optimizer.kill()
        sims[1].proc.send_signal(signal.SIGCONT)
        for s in sims:
            s.stop()
    data = json.loads((out / "optimize.json").read_text())
    assert _candidates(data) == _candidates(reference)
    assert data["best"]["distance_m"] == reference["best"]["distance_m"]
    assert "retrying elsewhere" in (tmp_path / "optimizer.log").read_text()


def _answered(response):
    from rclpy.task import Future

    future = Future()
    future.set_result(response)
    return future


def _client(reply: str, namespace: str = "sim0", successful: bool = True):
    """A fake sim node client whose evaluate_design answers at once with ``reply``."""
    from types import SimpleNamespace

    from rcl_interfaces.msg import SetParametersResult
    from rcl_interfaces.srv import SetParametersAtomically

    return SimpleNamespace(namespace=namespace, evaluate_service=SimpleNamespace(call_async=lambda request: _answered(
        SetParametersAtomically.Response(result=SetParametersResult(successful=successful, reason=reply)))))


def test_a_non_finite_distance_scores_zero_instead_of_failing_the_node():
    from origami_ros.nodes.optimizer_node import evaluate_on
    from origami_ros.optimize.objective import CatapultObjective, Evaluation

    # the sim node's JSON writes a non-finite float as null
    reply = json.dumps({**Evaluation(130.0, 0.11, 0.0, True, True, 1.0, 0.1).to_dict(), "distance_m": None})
    evaluation = evaluate_on(_client(reply), (130.0, 0.11), timeout_s=1.0)  # no exception: no retry elsewhere
    score, info = CatapultObjective().outcome(evaluation)
    assert score == 0.0 and info["distance_m"] == 0.0
    assert "not finite" in info["error"]


@pytest.mark.parametrize("reply, successful, reason", [
    ("not json", True, "malformed JSON"),
    (json.dumps({"metrics": {"distance_m": 0.4}, "stable": True}), True, "field 'fold_angle_deg' is missing"),
    (json.dumps({"metrics": {}, "stable": False}), False, "field 'fold_angle_deg' is missing"),
    ("evaluate_design: design.arm_length_m: 0.5 is outside [0.08, 0.18] m", False,
     "sim0: design refused: evaluate_design: design.arm_length_m: 0.5 is outside"),
])
def test_a_malformed_or_refused_reply_is_a_node_failure_with_its_reason(reply, successful, reason):
    from origami_ros.nodes.optimizer_node import evaluate_on

    with pytest.raises(RuntimeError, match=reason):
        evaluate_on(_client(reply, successful=successful), (130.0, 0.11), timeout_s=1.0)


class _Evaluator:
    """A stand-in RemoteEvaluator: answers from ``answer(x)`` (an Evaluation, or raises)."""

    def __init__(self, name: str, answer, ready: bool = True):
        self.name, self._answer, self._ready, self.calls = name, answer, ready, []

    def ready(self) -> bool:
        return self._ready

    def evaluate_design(self, x, timeout_s: float):
        self.calls.append(tuple(x))
        return self._answer(tuple(x))


def _throw(x, preset: str = "default"):
    from origami_ros.optimize.objective import Evaluation

    return Evaluation(x[0], x[1], x[0] / 1000.0, True, True, 0.6, 0.1, preset)


@pytest.mark.timeout(30)
def test_remote_map_stops_with_a_clear_error_when_no_sim_node_is_ready():
    from origami_ros.optimize.objective import CatapultObjective
    from origami_ros.optimize.parallel import RemoteMap

    dead = [_Evaluator(ns, _throw, ready=False) for ns in ("sim0", "sim1")]
    remote = RemoteMap(dead, timeout_s=0.5, retries=2, log=lambda text: None)
    with pytest.raises(TimeoutError, match="no sim node ready .*sim0, sim1"):
        list(remote(CatapultObjective(), [(130.0, 0.11), (150.0, 0.12)]))


@pytest.mark.timeout(30)
def test_remote_map_scores_with_the_objective_and_gives_up_after_its_retries():
    from origami_ros.optimize.objective import CatapultObjective
    from origami_ros.optimize.parallel import RemoteMap

    good = _Evaluator("sim0", _throw)
    results = list(RemoteMap([good], timeout_s=1.0, retries=0, log=lambda text: None)(CatapultObjective(), [(130.0, 0.11)]))
    assert results[0][0] == 0.13 and results[0][1]["node"] == "sim0"

    def broken_answer(x):
        raise RuntimeError("evaluate replied malformed JSON (boom)")

    logged: list[str] = []
    broken = _Evaluator("sim1", broken_answer)
    results = list(RemoteMap([broken], timeout_s=1.0, retries=0, log=logged.append)(CatapultObjective(), [(130.0, 0.11)]))
    assert results[0][0] == 0.0 and "gave up after 1 tries" in results[0][1]["error"]
    assert "malformed JSON" in logged[0]
    fast = CatapultObjective("fast")
    results = list(RemoteMap([good], timeout_s=1.0, retries=0, log=logged.append)(fast, [(130.0, 0.11)]))
    assert results[0][0] == 0.0 and "preset 'default'" in results[0][1]["error"]


@pytest.mark.timeout(30)
def test_remote_map_keeps_the_order_retries_elsewhere_and_spreads_the_work():
    import threading
    import time as time_

    from origami_ros.optimize.parallel import RemoteMap

    failed_once = threading.Event()

    def slow(x):
        time_.sleep(0.05)
        return _throw(x)

    def flaky(x):
        if not failed_once.is_set():
            failed_once.set()
            raise TimeoutError("no answer within 1 s")
        return _throw(x)

    designs = [(100.0 + i, 0.1) for i in range(12)]
    a, b = _Evaluator("a", slow), _Evaluator("b", flaky)
    evaluations = list(RemoteMap([a, b], timeout_s=5.0, retries=1, log=lambda text: None).evaluations(designs, "default"))
    assert [(e.fold_angle_deg, e.arm_length_m) for e in evaluations] == designs   # in order, none lost
    assert all(not e.failed for e in evaluations)
    # b failed its one try and sat out the rest; a took that design again and every other one
    assert failed_once.is_set() and len(b.calls) == 1 and sorted(a.calls) == designs


def test_remote_map_streams_the_first_result_before_the_last_is_done():
    import threading

    from origami_ros.optimize.parallel import RemoteMap

    release = threading.Event()

    def held(x):
        if x[0] > 100.0:
            assert release.wait(10.0)
        return _throw(x)

    stream = RemoteMap([_Evaluator("a", held)], timeout_s=5.0, retries=0, log=lambda text: None).evaluations(
        [(100.0, 0.1), (101.0, 0.1)], "default")
    first = next(stream)          # returns while the second design is still held
    release.set()
    assert first.fold_angle_deg == 100.0 and next(stream).fold_angle_deg == 101.0


@pytest.mark.timeout(20)
def test_remote_map_ends_with_its_last_result_not_a_poll_period_later(monkeypatch):
    import time as time_

    from origami_ros.optimize import parallel

    def taking(seconds: float):
        def answer(x):
            time_.sleep(seconds)
            return _throw(x)
        return answer

    # the fast evaluator runs out of work while the slow one holds the last design: were it then to
    # wait for work with a timeout, every map would end that much late (here past the test's timeout)
    monkeypatch.setattr(parallel, "POLL_S", 60.0)
    remote = parallel.RemoteMap([_Evaluator("fast", taking(0.01)), _Evaluator("slow", taking(0.1))], timeout_s=5.0,
                                retries=0, log=lambda text: None)
    for generation in range(3):
        designs = [(100.0 + generation + i, 0.1) for i in range(4)]
        assert [e.fold_angle_deg for e in remote.evaluations(designs, "default")] == [x[0] for x in designs]


@pytest.mark.timeout(30)
@pytest.mark.parametrize("queue_depth", [1, 2])
def test_remote_map_holds_queue_depth_designs_per_evaluator(queue_depth):
    import threading
    import time as time_

    from origami_ros.optimize.parallel import RemoteMap

    lock, running, most = threading.Lock(), [0], [0]

    def counted(x):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
        time_.sleep(0.02)
        with lock:
            running[0] -= 1
        return _throw(x)

    evaluator = _Evaluator("a", counted)
    evaluator.queue_depth = queue_depth
    designs = [(100.0 + i, 0.1) for i in range(8)]
    evaluations = list(RemoteMap([evaluator], timeout_s=5.0, retries=0, log=lambda text: None)
                       .evaluations(designs, "default"))
    assert [(e.fold_angle_deg, e.arm_length_m) for e in evaluations] == designs
    assert most[0] == queue_depth


@pytest.mark.parametrize("argv, reason", [
    (["sweep", "--namespaces", "a0"], "go with --via-ros"),
    (["sweep", "--sim-nodes", "2"], "go with --via-ros"),
    (["sweep", "--via-ros", "--namespaces", "1a"], "'1a' is not a ROS namespace"),
    (["optimize", "--via-ros", "--sim-nodes", "2", "--namespaces", "sim1"], "sim1 is named twice"),
    (["sweep", "--via-ros", "--fold-set", "flat"], "--fold-set flat: with --via-ros"),
])
def test_via_ros_options_are_checked_before_anything_starts(tmp_path, capsys, argv, reason):
    from origami_ros.cli import main

    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and reason in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_sweep_via_ros_writes_the_in_process_rows(tmp_path, monkeypatch):
    from origami_ros.cli import main
    from origami_ros.optimize.sweep import Grid, read_sweep, run_sweep

    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_for_this_run(offset=90)))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert main(["sweep", "--via-ros", "--sim-nodes", "1", "--grid", "2x2", "--out", str(tmp_path / "ros")]) == 0
    run_sweep(tmp_path / "local", Grid(2, 2), workers=1, progress=False)

    def rows(folder):
        return sorted(tuple(v for k, v in r.items() if k != "wall_time_s") for r in read_sweep(folder / "sweep.csv"))

    assert rows(tmp_path / "ros") == rows(tmp_path / "local") and len(rows(tmp_path / "local")) == 4
