"""Recognising the same input delivered twice (two suites or two publishers on one
domain), so that a stage answers it once. No rclpy: message classes only by duck typing."""

from __future__ import annotations

import hashlib
import math
import time
from collections import OrderedDict
from typing import Any

# Bulk fields whose bytes tell two objects with the same id and stamp apart.
_BULK_FIELDS = ("vertices", "triangles", "face_labels", "data")


def _bulk_bytes(msg: Any) -> list[bytes]:
    chunks = []
    for holder in (msg, getattr(msg, "mesh", None)):
        if holder is None:
            continue
        for name in _BULK_FIELDS:
            value = getattr(holder, name, None)
            if value is not None and len(value):
                chunks.append(memoryview(value).cast("B").tobytes())
    return chunks


def input_key(msg: Any) -> tuple:
    """(object id, stamp, frame, digest of the geometry) of a pipeline message."""
    header = msg.header
    digest = hashlib.blake2b(digest_size=16)
    for chunk in _bulk_bytes(msg):
        digest.update(len(chunk).to_bytes(8, "little"))
        digest.update(chunk)
    return (
        getattr(msg, "object_id", ""),
        int(header.stamp.sec),
        int(header.stamp.nanosec),
        header.frame_id,
        digest.digest(),
    )


class RecentKeys:
    """The last `capacity` keys seen, each with when it was first seen.

    `seen(key)` records the key and says whether it repeats one first seen less than
    `seconds` ago: copies from a second suite arrive within the time the stages take,
    while a bag replayed again later is a new request.
    """

    def __init__(self, capacity: int, seconds: float = math.inf) -> None:
        self.capacity = capacity
        self.seconds = seconds
        self._first_seen: OrderedDict[tuple, float] = OrderedDict()

    def seen(self, key: tuple, now: float | None = None) -> bool:
        if self.capacity <= 0:
            return False
        now = time.monotonic() if now is None else now
        first = self._first_seen.get(key)
        if first is not None and now - first < self.seconds:
            self._first_seen.move_to_end(key)
            return True
        self._first_seen[key] = now
        self._first_seen.move_to_end(key)
        while len(self._first_seen) > self.capacity:
            self._first_seen.popitem(last=False)
        return False
