"""Helpers to drive a ROS graph from a script or test: collect messages, spin until a
condition holds. Used by the integration tests, the benchmarks and the command line."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.node import Node

from gbc_interfaces.msg import Grasp, ObjectMesh
from gbc_ros.stage_node import INPUT_QOS, PIPELINE_QOS


class Collector:
    """Subscribes to a topic and keeps every message received."""

    def __init__(self, node: Node, msg_type: type, topic: str) -> None:
        self.messages: list[Any] = []
        self.subscription = node.create_subscription(msg_type, topic, self.messages.append, INPUT_QOS)

    def objects(self) -> list[Any]:
        """The messages received, less link probes (`wait_for_link`)."""
        return [msg for msg in self.messages if not is_probe(msg)]


class GoalInFlight:
    """One action goal sent by `client` on `node`: its feedback as it comes, then its result."""

    def __init__(self, client: Any, node: Node, goal: Any) -> None:
        self.node, self.feedback, self.handle, self.answer = node, [], None, None
        self._sent = client.send_goal_async(
            goal, feedback_callback=lambda message: self.feedback.append(message.feedback))
        self._result = None

    def accepted(self, timeout: float = 30.0) -> bool:
        assert spin_until(self.node, self._sent.done, timeout), "goal not answered"
        self.handle = self._sent.result()
        if self.handle.accepted and self._result is None:
            self._result = self.handle.get_result_async()
        return self.handle.accepted

    def result(self, timeout: float = 180.0) -> Any:
        """The goal's result message (`answer` holds it with its status)."""
        if self.handle is None:
            assert self.accepted()
        assert spin_until(self.node, self._result.done, timeout), "no result"
        self.answer = self._result.result()
        return self.answer.result


def spin_until(node: Node, condition: Callable[[], bool], timeout: float, step: float = 0.05) -> bool:
    """Spin `node` until `condition()` holds or `timeout` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        rclpy.spin_once(node, timeout_sec=step)
    return condition()


PROBE_PREFIX = "__probe"


def wait_for_link(
    node: Node,
    publisher: Any,
    answers: Collector,
    make_probe: Callable[[int], Any],
    timeout: float,
    poll: Callable[[], Any] | None = None,
) -> None:
    """Until a probe published on `publisher` comes back into `answers`.

    Seeing the far side's endpoints in the graph is not enough: each side discovers the
    other on its own, and an output published before the far publisher matched our
    subscription is lost (volatile QoS). A probe answered end to end proves every hop is
    matched (an answer the watchdog gave for a lost probe proves nothing). Probes carry an
    id `__probe_<n>` that callers skip (`is_probe`); `poll` runs between probes (e.g.
    Suite.poll).
    """
    deadline = time.monotonic() + timeout
    for attempt in range(1_000_000):
        if poll is not None:
            poll()
        publisher.publish(make_probe(attempt))
        if spin_until(node, lambda: any(map(_probe_came_through, answers.messages)), timeout=2.0):
            return
        if time.monotonic() > deadline:
            raise TimeoutError(f"no probe came back within {timeout:g} s")


def wait_for_pipeline(node: Node, timeout: float = 180.0, poll: Callable[[], Any] | None = None) -> None:
    """Until an object travels the whole topic pipeline (gbc/mesh -> ... -> gbc/grasp).

    The probe is an empty mesh, answered with a failure at each stage (`wait_for_link`).
    """
    publisher = node.create_publisher(ObjectMesh, "gbc/mesh", PIPELINE_QOS)
    answers = Collector(node, Grasp, "gbc/grasp")
    try:
        wait_for_link(node, publisher, answers, probe_mesh, timeout, poll)
    finally:
        node.destroy_subscription(answers.subscription)
        node.destroy_publisher(publisher)


def probe_mesh(attempt: int) -> ObjectMesh:
    """An empty mesh that stages answer with a failure and callers skip (`is_probe`)."""
    return ObjectMesh(object_id=f"{PROBE_PREFIX}_{attempt}")


def is_probe(msg: Any) -> bool:
    return msg.object_id.startswith(PROBE_PREFIX)


def _probe_came_through(msg: Any) -> bool:
    """A probe answered by the pipeline, not by its watchdog for a lost one."""
    status = getattr(msg, "status", None)
    return is_probe(msg) and (status is None or status.code != status.NODE_DIED)
