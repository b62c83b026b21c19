"""optimizer_node: CMA-ES over the catapult's design through `evaluate_design` calls to sim nodes.

The optimizer itself is the in-process one (origami_ros.optimize.cmaes, with its checkpoints and
log); only the map over a generation's candidates changes: each candidate goes to a free sim node
(any number, by namespace, on this machine or others of the same ROS domain), which gets the design
with its call (`<ns>/evaluate_design`: rcl_interfaces/SetParametersAtomically, `design.<name>`)
and runs one episode, whose reply is read back as an ``Evaluation`` and scored by the objective's own
rule (``CatapultObjective.outcome``), never rescored here. The map over the nodes
is ``optimize.parallel.RemoteMap``: a node that fails, times out or replies malformed JSON costs a
retry on another node, not the run. Each node holds QUEUE_DEPTH designs at once: since every call
carries its design, the next one waits in the node's queue while the current one runs, and the node
never idles for a round trip; when no sim node is ready for ``timeout_s`` while nothing is
being evaluated, the map stops with a TimeoutError naming the nodes.

Every timeout here is wall time (``time.monotonic``), never the node's ROS clock: the sim nodes an
optimizer drives are evaluation-only and publish no ``/clock``, so under ``use_sim_time:=true`` a
ROS-time timeout would never expire.
"""

from __future__ import annotations

import json
import math
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_msgs.msg import String

from ..optimize.objective import DEFAULT_PRESET, PARAMETER_NAMES, Evaluation
from ..optimize.parallel import RemoteMap

# designs held by one sim node at once: one running, one waiting in its queue (more only lengthens
# the tail of a generation, when another node could have taken the waiting one)
QUEUE_DEPTH = 2


@dataclass(frozen=True)
class OptimizerConfig:
    """Parameters of the node. namespaces: the sim nodes' namespaces ('' = the root); timeout_s:
    for one evaluation; retries: how many times one design may be re-sent before it scores 0."""

    namespaces: tuple[str, ...] = ("",)
    runs: int = 3
    generations: int = 20
    popsize: int = 0
    seed: int = 0
    out_dir: str = "results/optimize_ros"
    timeout_s: float = 30.0
    retries: int = 3
    preset: str = DEFAULT_PRESET


def _ns(namespace: str) -> str:
    return "/" + namespace.strip("/") if namespace.strip("/") else ""


class SimNodeClient:
    """The client of one sim node's ``evaluate_design``; an ``optimize.parallel.RemoteEvaluator``
    holding QUEUE_DEPTH designs at once."""

    queue_depth = QUEUE_DEPTH

    def __init__(self, node: Node, namespace: str, group):
        self.namespace = namespace
        self.name = namespace or "/"
        self.evaluate_service = node.create_client(SetParametersAtomically, f"{_ns(namespace)}/evaluate_design",
                                           callback_group=group)

    def ready(self) -> bool:
        return self.evaluate_service.service_is_ready()

    def evaluate_design(self, x: Sequence[float], timeout_s: float) -> Evaluation:
        return evaluate_on(self, x, timeout_s)


def _wait(future, timeout_s: float):
    """The result of an rclpy future, or TimeoutError (the executor runs in another thread)."""
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout_s):
        future.cancel()
        raise TimeoutError(f"no answer within {timeout_s:g} s")
    if future.exception() is not None:
        raise RuntimeError(str(future.exception()))
    return future.result()


def _double(name: str, value: float) -> Parameter:
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))


def evaluate_on(client: SimNodeClient, x: Sequence[float], timeout_s: float) -> Evaluation:
    """Run one episode of design x = (theta deg, l m) on one sim node (one ``evaluate_design``
    call); its Evaluation.

    Raises (a node failure, retried elsewhere) when the design is refused, the call times out, or the
    reply is not an Evaluation's JSON. A non-finite distance comes back as a failed Evaluation with
    distance 0 and the reason in ``error``: the design scored nothing, the node did not fail.
    """
    where = client.namespace or "/"
    request = SetParametersAtomically.Request(
        parameters=[_double(f"design.{n}", v) for n, v in zip(PARAMETER_NAMES, x)])
    result = _wait(client.evaluate_service.call_async(request), timeout_s).result
    try:
        evaluation = Evaluation.from_dict(json.loads(result.reason))
    except ValueError as error:  # json.JSONDecodeError is a ValueError
        if not result.successful and not result.reason.lstrip().startswith("{"):  # a refusal: a plain line
            raise RuntimeError(f"{where}: design refused: {result.reason}") from None
        raise RuntimeError(f"{where}: evaluate_design replied malformed JSON ({error})") from None
    if not math.isfinite(evaluation.distance_m):
        error = "; ".join(e for e in (evaluation.error, "distance_m was not finite") if e)
        evaluation = Evaluation(evaluation.fold_angle_deg, evaluation.arm_length_m, 0.0, evaluation.stable, False,
                                evaluation.sim_time_s, evaluation.wall_time_s, evaluation.preset, error)
    return evaluation


class OptimizerNode(Node):
    """Holds the sim-node clients, publishes progress on `optimizer/progress` (JSON per generation)."""

    def __init__(self, config: OptimizerConfig | None = None):
        super().__init__("optimizer_node")
        if config is None:
            config = self._declare()
        self.config = config
        group = ReentrantCallbackGroup()
        self.clients_ = [SimNodeClient(self, ns, group) for ns in config.namespaces]
        self.progress = self.create_publisher(String, "optimizer/progress", 10)

    def _declare(self) -> OptimizerConfig:
        d = OptimizerConfig()
        get = lambda name, default: self.declare_parameter(name, default).value  # noqa: E731
        return OptimizerConfig(
            namespaces=tuple(get("namespaces", list(d.namespaces))), runs=int(get("runs", d.runs)),
            generations=int(get("generations", d.generations)), popsize=int(get("popsize", d.popsize)),
            seed=int(get("seed", d.seed)), out_dir=str(get("out_dir", d.out_dir)),
            timeout_s=float(get("timeout_s", d.timeout_s)), retries=int(get("retries", d.retries)),
            preset=str(get("preset", d.preset)))

    def wait_for_sim_nodes(self, timeout_s: float) -> None:
        """Return once every sim node answers; TimeoutError naming those that do not."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(c.ready() for c in self.clients_):
                return
            time.sleep(0.1)
        missing = [c.name for c in self.clients_ if not c.ready()]
        raise TimeoutError(f"sim nodes not answering after {timeout_s:g} s: {', '.join(missing)} (a node on another "
                           f"host needs the same ROS_DOMAIN_ID and a discovery range or static peers that reach it)")

    def remote_map(self) -> RemoteMap:
        """The map over this node's sim nodes (for CMA-ES and for the sweep)."""
        return RemoteMap(self.clients_, self.config.timeout_s, self.config.retries,
                         log=lambda text: self.get_logger().warning(text))

    def optimize(self):
        """Run the configured CMA-ES runs through the sim nodes; returns OptimizeResult."""
        from ..optimize.runs import run_optimize

        def publish(generation: dict) -> None:
            self.progress.publish(String(data=json.dumps(generation)))

        return run_optimize(Path(self.config.out_dir), runs=self.config.runs, generations=self.config.generations,
                            popsize=self.config.popsize or None, seed=self.config.seed, preset=self.config.preset,
                            progress=False, map_fn=self.remote_map(), on_generation=publish)


@contextmanager
def spinning(node: OptimizerNode, sim_wait_s: float = 60.0) -> Iterator[OptimizerNode]:
    """Spin ``node`` in a background thread and wait for its sim nodes; stop spinning on exit.

    One thread is enough: no callback here blocks (the map's threads wait on futures), and a
    single-threaded executor costs the least Python per reply.
    """
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, name="optimizer executor", daemon=True)
    spinner.start()
    try:
        node.wait_for_sim_nodes(sim_wait_s)
        yield node
    finally:
        executor.shutdown()
        spinner.join(timeout=5.0)


def run_with_executor(node: OptimizerNode, sim_wait_s: float = 60.0):
    """Spin ``node``, wait for the sim nodes, optimize, and stop spinning."""
    with spinning(node, sim_wait_s):
        return node.optimize()


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = OptimizerNode()
    try:
        result = run_with_executor(node)
        node.get_logger().info(f"wrote {result.json_path}")
        return 0
    except (KeyboardInterrupt, TimeoutError) as error:
        node.get_logger().error(str(error))
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
