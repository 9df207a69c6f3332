"""An object mesh crosses two process boundaries intact (this process -> echo -> this)."""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from std_msgs.msg import Header  # noqa: E402

from gbc_common.model import ObjectMesh  # noqa: E402
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_ros.stage_node import PIPELINE_QOS  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def ros_node(ros_context):
    node = rclpy.create_node("gbc_test_transport")
    yield node
    node.destroy_node()


def random_mesh(vertex_count: int, seed: int) -> ObjectMesh:
    rng = np.random.default_rng(seed)
    vertices = rng.normal(size=(vertex_count, 3))
    faces = rng.integers(0, vertex_count, size=(2 * vertex_count, 3))
    return ObjectMesh(vertices, faces, object_id=f"random_{seed}", frame_id="scanner")


def test_mesh_crosses_processes_intact(ros_node):
    echo = start_process("gbc_tools.mesh_echo", ["gbc_test/in", "gbc_test/out"])
    try:
        publisher = ros_node.create_publisher(ObjectMeshMsg, "gbc_test/in", PIPELINE_QOS)
        received = Collector(ros_node, ObjectMeshMsg, "gbc_test/out")
        wait_for_link(ros_node, publisher, received, probe_mesh, 60)
        sent = [random_mesh(n, seed) for seed, n in enumerate((10, 5_000, 100_000))]
        for index, mesh in enumerate(sent):
            header = Header(frame_id=mesh.frame_id)
            header.stamp.sec = index + 1
            publisher.publish(convert.mesh_to_msg(mesh, header))
        assert spin_until(ros_node, lambda: len(received.objects()) >= len(sent), timeout=30)
    finally:
        assert stop_process(echo) == 0, "echo node did not shut down cleanly on SIGTERM"
    assert len(received.objects()) == len(sent)
    for index, (mesh, msg) in enumerate(zip(sent, received.objects(), strict=True)):
        back = convert.mesh_from_msg(msg)
        assert msg.header.stamp.sec == index + 1 and back.object_id == mesh.object_id
        assert back.frame_id == "scanner"
        np.testing.assert_array_equal(back.faces, mesh.faces)
        np.testing.assert_array_equal(back.vertices, mesh.vertices.astype(np.float32))
