"""What the benchmarks share: the timer, a child process asked line by line, the random catapult
designs, and an earlier revision's tree."""

from __future__ import annotations

import contextlib
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Callable, Iterator, TypeVar

REPO = Path(__file__).resolve().parents[1]

T = TypeVar("T")


def best_of(fn: Callable[[], T], repeats: int) -> tuple[float, T]:
    """(best wall time in s, last result) of calling fn() ``repeats`` times (time.perf_counter)."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result  # type: ignore[return-value]


class ChildServer:
    """A benchmark's helper process, asked one line at a time: it prints ``ready`` once, then one JSON
    object per line it reads (so what it times runs with nothing of the caller beside it)."""

    def __init__(self, command: list[str], env: dict | None = None):
        self.proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
        assert self.proc.stdout.readline().strip() == "ready"

    def ask(self, line: str) -> dict:
        """The JSON object the child answers ``line`` with."""
        import json

        self.proc.stdin.write(f"{line}\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self, timeout_s: float = 60.0) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout_s)


def random_designs(count: int, seed: int) -> list[tuple[float, float]]:
    """``count`` catapult designs (fold angle deg, arm length m) drawn uniformly within the design's
    bounds, angle then length for each, from numpy's generator seeded ``seed``."""
    import numpy as np

    from origami_ros.designs.catapult import CATAPULT

    rng = np.random.default_rng(seed)
    (t_lo, t_hi), (l_lo, l_hi) = CATAPULT.bounds
    return [(float(rng.uniform(t_lo, t_hi)), float(rng.uniform(l_lo, l_hi))) for _ in range(count)]


@contextlib.contextmanager
def revision_tree(revision: str) -> Iterator[Path]:
    """A temporary git worktree of ``revision`` of this repository, removed afterwards."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "-q", str(tree), revision], check=True)
        try:
            yield tree
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False)
