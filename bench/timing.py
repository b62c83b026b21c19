"""The one timer the benchmarks share."""

from __future__ import annotations

import time
from typing import Callable, TypeVar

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
        import subprocess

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
