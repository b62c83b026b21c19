"""Publishing from a thread of its own, so a loop that publishes (a node's physics thread) does not
wait while DDS writes to each subscriber.

A write to a subscriber in another process costs 0.1 to 0.4 ms here (measured on the 2-core machine
with Fast DDS: 4.5 us with no subscriber), far more than packing the message (``ros.packed``, about
10 us); the catapult's sim node writes about 280 messages a second. ``Sender.send`` only queues;
its thread publishes in the order given, so each topic keeps its order and its stamps (taken when
the message was built). rclpy holds the interpreter lock through a write (a pure-Python thread beside
a publishing one kept 60 % of its pace, not the ~95 % it would if the write let go of the lock), so
the writes overlap with the caller only where it runs without the lock (``mujoco.mj_step``).
A backlog past MAX_BACKLOG (the thread cannot keep up) drops the newest message, so a stalled
subscriber slows the topics rather than growing memory.
"""

from __future__ import annotations

import queue
import threading
from typing import Any, Callable

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

MAX_BACKLOG = 64        # messages; the sim node queues at most a few per publish slot


class Sender:
    """A publishing thread. stopping(): True once the node is going down (a failed publish is then
    expected: the context was shut down under it). log(text): where an unexpected failure goes."""

    def __init__(self, name: str, stopping: Callable[[], bool], log: Callable[[str], None]):
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._stopping, self._log = stopping, log
        self.dropped = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def send(self, publisher, message: Any) -> None:
        """Queue ``message`` (a message or its serialized bytes) for ``publisher``."""
        if self._queue.qsize() >= MAX_BACKLOG:
            self.dropped += 1
            return
        self._queue.put((publisher, message))

    def close(self, timeout_s: float = 5.0) -> None:
        """Publish what is queued, then stop the thread."""
        self._queue.put(None)
        self._thread.join(timeout_s)

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            publisher, message = item
            try:
                publisher.publish(message)
            except _rclpy.RCLError as error:
                if self._stopping():
                    return  # the context went down (SIGINT): nothing left to publish to
                self._log(f"publish on {publisher.topic_name} failed: {error}")
