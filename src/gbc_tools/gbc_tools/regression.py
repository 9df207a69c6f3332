"""Bag regression: replay a bag's inputs through the running pipeline, compare the outputs
with the ones recorded in the bag.

A regression is: a handle that changes, force closure lost, or epsilon dropping by more
than `EPSILON_TOLERANCE` (relative) below the recorded value, or an object whose
outcome (success/failure code) changes. The pipeline is deterministic for a given seed,
so on the same code the outputs match exactly; the tolerance only absorbs float noise
across machines.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rclpy.node import Node

from gbc_ros.stage_node import PIPELINE_QOS
from gbc_tools.bag import INPUT_TOPICS, OUTPUT_TOPICS, BagMessage, BagWriter, play, read_bag
from gbc_tools.ros_harness import is_probe, spin_until, wait_for_pipeline

EPSILON_TOLERANCE = 0.05


@dataclass
class Replay:
    """What the pipeline answered: object id -> topic -> (message, raw bytes)."""

    outputs: dict[str, dict[str, tuple[Any, bytes]]] = field(default_factory=dict)

    def grasp_count(self) -> int:
        return sum("gbc/grasp" in topics for topics in self.outputs.values())


def object_ids(inputs: list[BagMessage]) -> list[str]:
    """The object id each input's answers carry (a cloud's from its stamp)."""
    from gbc_ros.pointcloud import cloud_object_id

    ids = [cloud_object_id(m.decode()) if m.topic == "gbc/cloud" else m.decode().object_id for m in inputs]
    if len(set(ids)) != len(ids):
        raise ValueError("every object in a regression bag needs a unique object_id")
    return ids


def replay(node: Node, inputs: list[BagMessage], timeout: float, rate: float | None = None) -> Replay:
    """Publish the inputs, collect every output topic until each object has its grasp."""
    from gbc_tools.bag import input_publishers, message_class

    result = Replay()
    publishers = input_publishers(node)
    subscriptions = []
    probed_topics: set[str] = set()  # outputs a probe reached: their publishers match us
    for topic, msgtype in OUTPUT_TOPICS.items():
        cls = message_class(msgtype)

        def on_message(data: bytes, topic=topic, cls=cls) -> None:
            from rclpy.serialization import deserialize_message

            msg = deserialize_message(data, cls)
            if is_probe(msg):
                probed_topics.add(topic)
                return
            result.outputs.setdefault(msg.object_id, {})[topic] = (msg, data)

        subscriptions.append(node.create_subscription(cls, topic, on_message, PIPELINE_QOS, raw=True))
    wait_for_pipeline(node)
    spin_until(node, lambda: len(probed_topics) == len(OUTPUT_TOPICS), timeout=30)
    spin_until(node, lambda: all(p.get_subscription_count() > 0 for p in publishers.values()), timeout=30)
    play(inputs, lambda m: publishers[m.topic].publish(m.data), rate=rate, spin=lambda s: _spin(node, s))
    spin_until(node, lambda: result.grasp_count() >= len(inputs), timeout=timeout)
    for subscription in subscriptions:
        node.destroy_subscription(subscription)
    for publisher in publishers.values():
        node.destroy_publisher(publisher)
    return result


def _spin(node: Node, seconds: float) -> None:
    import rclpy

    rclpy.spin_once(node, timeout_sec=seconds)


def compare(expected: dict[str, dict[str, Any]], actual: Replay) -> list[str]:
    """Human-readable regressions; empty when the replay matches the recording."""
    problems = []
    for object_id, topics in expected.items():
        want_grasp, want_handled = topics["gbc/grasp"], topics.get("gbc/handled")
        got = actual.outputs.get(object_id, {})
        if "gbc/grasp" not in got:
            problems.append(f"{object_id}: no output on gbc/grasp")
            continue
        grasp = got["gbc/grasp"][0]
        if grasp.status.code != want_grasp.status.code:
            problems.append(
                f"{object_id}: status {grasp.status.code} ({grasp.status.message!r}), "
                f"recorded {want_grasp.status.code}"
            )
        if grasp.handle_part != want_grasp.handle_part:
            problems.append(
                f"{object_id}: handle part {grasp.handle_part}, recorded {want_grasp.handle_part}"
            )
        if want_handled is not None and "gbc/handled" in got:
            if list(got["gbc/handled"][0].face_labels) != list(want_handled.face_labels):
                problems.append(f"{object_id}: segmentation changed")
        if want_grasp.force_closure and not grasp.force_closure:
            problems.append(f"{object_id}: force closure lost")
        floor = want_grasp.epsilon * (1 - EPSILON_TOLERANCE)
        if want_grasp.force_closure and grasp.epsilon < floor - 1e-12:
            problems.append(
                f"{object_id}: epsilon {grasp.epsilon:.5f} < recorded {want_grasp.epsilon:.5f} - 5 %"
            )
    return problems


def expected_outputs(bag: str | Path) -> dict[str, dict[str, Any]]:
    """object id -> topic -> recorded output message."""
    expected: dict[str, dict[str, Any]] = {}
    for message in read_bag(bag, set(OUTPUT_TOPICS)):
        msg = message.decode()
        expected.setdefault(msg.object_id, {})[message.topic] = msg
    return expected


def inputs_of(bag: str | Path) -> list[BagMessage]:
    return list(read_bag(bag, set(INPUT_TOPICS)))


def write_regression_bag(path: str | Path, inputs: list[BagMessage], outputs: Replay) -> Path:
    """A bag of the inputs and, after them, the outputs the pipeline gave for them."""
    path = Path(path)
    last = inputs[-1].stamp_ns if inputs else 0
    with BagWriter(path) as writer:
        for message in inputs:
            writer.write(message.topic, message.msgtype, message.data, message.stamp_ns)
        for index, object_id in enumerate(object_ids(inputs)):
            for topic, (_, data) in sorted(outputs.outputs.get(object_id, {}).items()):
                writer.write(topic, OUTPUT_TOPICS[topic], data, last + 1_000_000 * (index + 1))
    return path
