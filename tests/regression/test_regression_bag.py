"""Replays the committed bag of 12 meshes and 2 clouds through the running pipeline (every
stage its own process) and fails on a regression: a changed handle or segmentation, lost force
closure, epsilon more than 5 % below the recording, a changed outcome.
After an intended change: `./gbc bag rebase tests/regression/data/objects_bag`."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from gbc_tools.regression import compare, expected_outputs, inputs_of, replay

pytestmark = [pytest.mark.ros, pytest.mark.slow]
BAG = Path(__file__).parent / "data" / "objects_bag"


def test_committed_bag_replays_without_regression(suite, test_node):
    expected = expected_outputs(BAG)
    inputs = inputs_of(BAG)
    assert len(inputs) >= 10 and len(expected) == len(inputs)
    actual = replay(test_node, inputs, timeout=300)
    assert compare(expected, actual) == []


def test_committed_bag_carries_rosidl_type_hashes_and_the_offered_qos():
    """Every channel's type hash is the one rosidl generated for the installed type (a
    `ros2 bag play` on a real install matches it), and its QoS is what GBC publishers offer."""
    import json

    from ament_index_python.packages import get_package_share_directory
    from rosbags.interfaces import QosHistory, QosReliability
    from rosbags.rosbag2 import Reader

    with Reader(BAG) as reader:
        connections = list(reader.connections)
    assert {c.topic for c in connections} >= {"/gbc/mesh", "/gbc/cloud", "/gbc/grasp", "/gbc/grasps"}
    for connection in connections:
        package, kind, name = connection.msgtype.split("/")
        description = Path(get_package_share_directory(package)) / kind / f"{name}.json"
        generated = json.loads(description.read_text())["type_hashes"][0]
        assert generated["type_name"] == connection.msgtype
        assert connection.digest == generated["hash_string"], connection.topic
        profiles = connection.ext.offered_qos_profiles
        assert profiles, f"{connection.topic}: no offered QoS recorded"
        for qos in profiles:
            assert qos.reliability == QosReliability.RELIABLE and qos.history == QosHistory.KEEP_LAST
            assert qos.depth == 100
