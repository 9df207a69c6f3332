"""Fixtures for the suite-level tests: the node processes on this run's own ROS domain."""

from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip("rclpy")

from gbc_bringup.ros_harness import spin_until  # noqa: E402
from gbc_bringup.suite import Suite, default_params_file  # noqa: E402

PIPELINE_NODES = ["cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp"]
SUITE_NODES = [*PIPELINE_NODES, "plan_grasp_service", "markers"]
# Small meshes keep the suite tests quick on two cores; the benchmarks use the paper's sizes.
TEST_VERTICES = 900


@pytest.fixture(scope="session")
def ros_context():
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture(scope="session")
def suite(ros_context):
    """Every node of the suite as its own process, supervised (respawn) by this process."""
    running = Suite(SUITE_NODES, default_params_file(), respawn=True)
    running.start()
    yield running
    codes = running.stop()
    assert all(code == 0 for code in codes.values()), f"nodes did not stop cleanly: {codes}"


@pytest.fixture(scope="session")
def test_node(ros_context):
    node = rclpy.create_node("gbc_integration_test")
    yield node
    node.destroy_node()


PROBE_PREFIX = "__probe"


def wait_for_pipeline(node, suite: Suite, timeout: float = 180.0) -> None:
    """Until an object travels the whole pipeline: every link between the node processes
    is then discovered and matched (an output published before its subscriber matched
    would be lost). The probe is an empty mesh, answered by a failure at each stage."""
    from gbc_bringup.ros_harness import Collector
    from gbc_common.stage_node import PIPELINE_QOS
    from gbc_interfaces.msg import Grasp, ObjectMesh

    publisher = node.create_publisher(ObjectMesh, "gbc/mesh", PIPELINE_QOS)
    answers = Collector(node, Grasp, "gbc/grasp")
    deadline = time.monotonic() + timeout
    try:
        for attempt in range(10_000):
            suite.poll()
            publisher.publish(ObjectMesh(object_id=f"{PROBE_PREFIX}_{attempt}"))
            if spin_until(node, lambda: bool(answers.messages), timeout=2.0):
                return
            assert time.monotonic() < deadline, "the pipeline did not answer a probe"
    finally:
        node.destroy_subscription(answers.subscription)
        node.destroy_publisher(publisher)


def is_probe(msg) -> bool:
    return msg.object_id.startswith(PROBE_PREFIX)
