"""Freed heap handed back to the operating system shortly after a node's work, off the
request path: glibc keeps a request's freed meshes, parts and messages in its arenas, and a
long-running server's resident memory otherwise creeps up by fragments (about 2 ms a trim
at 400 MB)."""

from __future__ import annotations

import threading

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node

from gbc_common.memory import release_freed_memory

TRIM_PERIOD_S = 1.0  # s between a piece of work and the trim after it, at most


class HeapTrimmer:
    """A timer on `node` that trims the heap once after each stretch of work noted."""

    def __init__(self, node: Node, period: float = TRIM_PERIOD_S) -> None:
        self._pending = threading.Event()
        self.trims = 0
        self.timer = node.create_timer(period, self._trim, callback_group=MutuallyExclusiveCallbackGroup())

    def note_work(self) -> None:
        """Work finished (its answer sent or about to be): trim at the next tick."""
        self._pending.set()

    def _trim(self) -> None:
        if self._pending.is_set():
            self._pending.clear()
            release_freed_memory()
            self.trims += 1
