"""Fixtures for the suite-level tests: the node processes on this run's own ROS domain."""

from __future__ import annotations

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


def wait_for_pipeline(node, suite: Suite, timeout: float = 120.0) -> None:
    """Until every pipeline topic has its publisher (the nodes are up and discovered)."""
    topics = ["gbc/mesh", "gbc/segmented", "gbc/fitted", "gbc/handled", "gbc/grasp"]

    def ready() -> bool:
        suite.poll()
        return all(node.count_publishers(t) > 0 for t in topics[1:]) and node.count_subscribers(topics[0]) > 0

    assert spin_until(node, ready, timeout=timeout), "pipeline nodes did not come up"
