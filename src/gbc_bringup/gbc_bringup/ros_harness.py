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


PROBE_PREFIX = "__probe"


def wait_for_pipeline(node: Node, timeout: float = 180.0, poll: Callable[[], Any] | None = None) -> None:
    """Until an object travels the whole topic pipeline (gbc/mesh -> ... -> gbc/grasp).

    Every link between the node processes is then discovered and matched: an output
    published before its subscriber matched would be lost (volatile QoS). The probe is
    an empty mesh with id `__probe_<n>`, answered with a failure at each stage; callers
    ignore those ids (`is_probe`). `poll` runs between probes (e.g. Suite.poll).
    """
    from gbc_interfaces.msg import Grasp, ObjectMesh

    publisher = node.create_publisher(ObjectMesh, "gbc/mesh", PIPELINE_QOS)
    answers = Collector(node, Grasp, "gbc/grasp")
    deadline = time.monotonic() + timeout
    try:
        for attempt in range(1_000_000):
            if poll is not None:
                poll()
            publisher.publish(ObjectMesh(object_id=f"{PROBE_PREFIX}_{attempt}"))
            if spin_until(node, lambda: bool(answers.messages), timeout=2.0):
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"the pipeline did not answer a probe within {timeout:g} s")
    finally:
        node.destroy_subscription(answers.subscription)
        node.destroy_publisher(publisher)


def is_probe(msg: Any) -> bool:
    return msg.object_id.startswith(PROBE_PREFIX)
