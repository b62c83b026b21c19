"""Maps for the sweep and for a CMA-ES generation, order kept: over worker processes here
(``worker_map``), or over remote evaluators such as sim nodes on this machine and others
(``RemoteMap``; the ROS side that makes sim nodes into evaluators is ``nodes.optimizer_node``)."""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterable, Iterator, Protocol, Sequence

from .objective import PARAMETER_NAMES, Evaluation, failed_throw


def default_workers() -> int:
    """Every core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


@contextmanager
def worker_map(workers: int | None, chunksize: int = 1) -> Iterator[Callable[[Callable, Iterable], Iterable]]:
    """Yield ``map``-like f(func, items) -> results in order: the builtin map for one worker, a
    pool's imap for more (func and items must pickle). The pool closes on exit."""
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"--workers must be at least 1, got {workers}")
    if workers == 1:
        yield map
        return
    # fork: workers inherit the imported modules (and MUJOCO_GL), so they start in milliseconds
    context = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context()
    with context.Pool(workers) as pool:
        yield lambda func, items: pool.imap(func, items, chunksize)


# --- a map over remote evaluators (sim nodes over ROS, on this machine or others) ------------------
# a worker that failed sits out this long (wall s) before it gets work again
RETIRE_S = 5.0
# how often an idle worker thread looks for work or for the end of the map, wall s
POLL_S = 0.05


class RemoteEvaluator(Protocol):
    """One remote place that evaluates catapult designs (``nodes.optimizer_node.SimNodeClient``).

    name: how logs and results name it. ready(): whether it can take work now (costs no try when
    not). evaluate_design(x, timeout_s): the Evaluation of design x = (theta deg, l m); raises
    when the evaluator failed (a timeout, a refusal, a malformed reply), so the design is retried
    elsewhere; a design that scored nothing is a failed Evaluation, not an exception.
    queue_depth: how many designs it may hold at once (optional, 1 if absent): more than one where
    the evaluator queues them and each call carries its own design, so it starts the next one
    without waiting for a round trip.
    """

    name: str

    def ready(self) -> bool: ...

    def evaluate_design(self, x: Sequence[float], timeout_s: float) -> Evaluation: ...


def queue_depth_of(evaluator: RemoteEvaluator) -> int:
    """How many designs ``evaluator`` may hold at once (its ``queue_depth``, else 1)."""
    return max(1, int(getattr(evaluator, "queue_depth", 1)))


class RemoteMap:
    """A map over remote evaluators, results in the order of the designs, streamed as they come.

    Each evaluator takes the next design when it has room (``queue_depth`` threads each, a call
    at a time per thread), so a fast machine takes more; a call's timeout is ``timeout_s`` times
    the depth, since it may wait behind the evaluator's other designs. An evaluator that fails costs the design a retry on another one and sits out RETIRE_S;
    a design that fails ``retries + 1`` times is a failed throw with the reason. When no evaluator
    is ready for ``timeout_s`` while nothing is being evaluated, the map raises TimeoutError naming
    them (one that is not ready costs no try, so without this bound dead nodes would hang the run).
    Every Evaluation must be at the preset asked for (one that is not counts as a failure).

    ``evaluations(designs, preset)`` serves the sweep; calling the map as ``f(objective, points)``
    serves CMA-ES (``optimize.cmaes``'s ``map_fn``): each Evaluation scored by the objective's own
    ``outcome``, with the evaluator's name as ``info["node"]``.
    """

    def __init__(self, evaluators: Sequence[RemoteEvaluator], timeout_s: float, retries: int,
                 log: Callable[[str], None] = print):
        if not evaluators:
            raise ValueError("a remote map needs at least one evaluator")
        self.evaluators, self.timeout_s, self.retries, self.log = list(evaluators), timeout_s, retries, log
        self._retired_until = {id(e): 0.0 for e in self.evaluators}

    def __call__(self, objective, points: Iterable[Sequence[float]]) -> Iterator[tuple[float, dict]]:
        for evaluation, name in self._stream(points, objective.preset):
            score, info = objective.outcome(evaluation)
            yield score, dict(info, node=name)

    def evaluations(self, designs: Iterable[Sequence[float]], preset: str) -> Iterator[Evaluation]:
        """The Evaluation of each design (theta deg, l m) at ``preset``, in order."""
        for evaluation, _ in self._stream(designs, preset):
            yield evaluation

    def _stream(self, designs: Iterable[Sequence[float]], preset: str) -> Iterator[tuple[Evaluation, str]]:
        designs = [tuple(float(v) for v in x) for x in designs]
        if not designs:
            return
        results: dict[int, tuple[Evaluation, str]] = {}
        work: queue.Queue = queue.Queue()
        for i, x in enumerate(designs):
            work.put((i, x, 0))
        changed = threading.Condition()
        state = {"done": 0, "in_flight": 0, "since": time.monotonic(), "stopped": None, "closed": False}

        def finished() -> bool:
            return state["done"] == len(designs) or state["stopped"] is not None or state["closed"]

        def give_up(x: tuple[float, ...], tries: int, error: object) -> Evaluation:
            return failed_throw(dict(zip(PARAMETER_NAMES, x)), preset, f"gave up after {tries} tries: {error}")

        def run(evaluator: RemoteEvaluator) -> None:
            key = id(evaluator)
            while True:
                with changed:
                    if finished():
                        return
                item = work.get()
                if item is None:  # the map is over (see the end of _stream)
                    return
                i, x, tries = item
                if time.monotonic() < self._retired_until[key] or not evaluator.ready():
                    work.put((i, x, tries))
                    with changed:
                        idle = time.monotonic() - state["since"]
                        if state["in_flight"] == 0 and idle > self.timeout_s and state["stopped"] is None:
                            names = ", ".join(e.name for e in self.evaluators)
                            state["stopped"] = TimeoutError(
                                f"no sim node ready for {idle:.1f} s (timeout {self.timeout_s:g} s); nodes: {names}")
                            changed.notify_all()
                    time.sleep(POLL_S)
                    continue
                with changed:
                    state["in_flight"] += 1
                value = None
                try:
                    evaluation = evaluator.evaluate_design(x, self.timeout_s * queue_depth_of(evaluator))
                    if evaluation.preset != preset:
                        raise RuntimeError(f"it evaluates at preset '{evaluation.preset}', this run's is '{preset}'")
                    value = (evaluation, evaluator.name)
                except Exception as error:  # noqa: BLE001 - any failure of an evaluator costs a retry elsewhere
                    self._retired_until[key] = time.monotonic() + RETIRE_S
                    self.log(f"sim node '{evaluator.name}' failed on {x}: {error}; retrying elsewhere")
                    if tries + 1 > self.retries:
                        value = (give_up(x, tries + 1, error), evaluator.name)
                    else:
                        work.put((i, x, tries + 1))
                finally:
                    with changed:
                        state["in_flight"] -= 1
                        state["since"] = time.monotonic()
                        if value is not None:
                            results[i] = value
                            state["done"] += 1
                        changed.notify_all()

        threads = [threading.Thread(target=run, args=(e,), name=f"remote map {e.name} {k}", daemon=True)
                   for e in self.evaluators for k in range(queue_depth_of(e))]
        for t in threads:
            t.start()
        try:
            for i in range(len(designs)):
                with changed:
                    while i not in results and state["stopped"] is None:
                        changed.wait(POLL_S)
                    if i not in results:
                        raise state["stopped"]
                    value = results.pop(i)
                yield value
        finally:
            with changed:  # a consumer that stops early (or an error) ends the threads too
                state["closed"] = True
                changed.notify_all()
            # a thread waiting for work wakes at once to end (a timed wait here cost every map call
            # up to that time: a generation's worth of evaluations, at the sweep's speeds)
            for _ in threads:
                work.put(None)
            for t in threads:
                t.join()
