"""Helpers to drive a ROS graph from a script or test: collect messages, spin until a
condition holds. Used by the integration tests, the benchmarks and the command line."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.node import Node

from gbc_common.stage_node import PIPELINE_QOS


class Collector:
    """Subscribes to a topic and keeps every message received."""

    def __init__(self, node: Node, msg_type: type, topic: str) -> None:
        self.messages: list[Any] = []
        self.subscription = node.create_subscription(msg_type, topic, self.messages.append, PIPELINE_QOS)


def spin_until(node: Node, condition: Callable[[], bool], timeout: float, step: float = 0.05) -> bool:
    """Spin `node` until `condition()` holds or `timeout` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        rclpy.spin_once(node, timeout_sec=step)
    return condition()


def wait_for_subscribers(node: Node, publisher: Any, count: int, timeout: float) -> bool:
    return spin_until(node, lambda: publisher.get_subscription_count() >= count, timeout)
