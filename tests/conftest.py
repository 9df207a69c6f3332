"""Fixtures for the suite-level tests: the node processes on this run's own ROS domain
(the domain is chosen in the repository's root conftest.py)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def ros_context():
    rclpy = pytest.importorskip("rclpy")
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture(scope="session")
def test_node(ros_context):
    import rclpy

    node = rclpy.create_node("gbc_integration_test")
    yield node
    node.destroy_node()


@pytest.fixture(scope="session")
def suite(ros_context, test_node):
    """Every node of the suite as its own process, supervised (respawn) by this process,
    and ready: a probe has travelled the whole pipeline."""
    from gbc_tools.node_table import NODES
    from gbc_tools.ros_harness import wait_for_pipeline
    from gbc_tools.suite import Suite, default_params_file

    running = Suite(list(NODES), default_params_file(), respawn=True)
    running.start()
    try:
        wait_for_pipeline(test_node, timeout=180.0, poll=running.poll)
        yield running
    finally:
        codes = running.stop()
    assert all(code == 0 for code in codes.values()), f"nodes did not stop cleanly: {codes}"
