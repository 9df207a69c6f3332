"""SIGKILL of a stage process while a burst flows through the topic pipeline: every input
still gets exactly one answer on gbc/grasp (a grasp, or NODE_DIED from the watchdog naming
the dead stage), the suite restarts the stage, and the next burst is served whole. The
reliability benchmark runs the same drill (`gbc_tools.fault_drill`) for every stage with
bursts of 100."""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from gbc_objects import make_object  # noqa: E402
from gbc_tools.fault_drill import FaultDrill, burst_objects, kill_server_mid_request  # noqa: E402
from gbc_tools.suite import Suite, default_params_file  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NAMESPACE = "/fault_test"
NODES = ["segmentation", "superquadric", "handle", "grasp", "watchdog", "plan_grasp_service"]
BURST = 24


def burst(tag: str) -> list:
    return burst_objects(tag, BURST)


@pytest.fixture(scope="module")
def drill(test_node):
    suite = Suite(NODES, default_params_file(), respawn=True, ros_args=["-r", f"__ns:={NAMESPACE}"])
    suite.start()
    drill = FaultDrill(test_node, suite, NAMESPACE)
    try:
        drill.ready()
        yield drill
    finally:
        drill.close()
        suite.stop()


def test_a_client_whose_server_dies_mid_request_gets_node_died_and_the_restarted_one_serves(drill):
    from std_msgs.msg import Header

    from gbc_tools.client import GraspRequest, build_request

    node = rclpy.create_node("fault_client", namespace=NAMESPACE)
    try:
        mug = make_object("mug", 3, 7613).mesh
        slow = build_request(GraspRequest(hand_name="barrett_bh282", validate=True, time_budget=20.0,
                                          validation_budget=10.0), mug, header=Header(frame_id="world"))
        quick = build_request(GraspRequest(fingers=4), make_object("mug", 0, 400).mesh,
                              header=Header(frame_id="world"))
        got = kill_server_mid_request(node, drill.suite, slow, quick)
    finally:
        node.destroy_node()
    assert got.code == "NODE_DIED", got
    assert got.answered_after < 10.0, got  # heartbeats: not the middleware's ~20 s lease
    assert got.restarted and got.next_code == "OK", got


@pytest.mark.parametrize("stage", ["segmentation", "grasp"])
def test_a_killed_stage_loses_no_input_and_is_restarted(drill, stage):
    result = drill.burst(burst(f"{stage}_killed"), kill=stage, kill_after=2)
    assert (result.lost, result.duplicated) == (0, 0), result
    assert result.answered_once == BURST
    assert result.restarted, f"the suite did not restart {stage}"
    assert result.node_died > 0, f"{stage} held nothing when killed: the drill proved nothing ({result})"
    assert result.succeeded + result.node_died == BURST, result.codes
    drill.ready()
    after = drill.burst(burst(f"{stage}_after"))
    assert (after.answered_once, after.succeeded, after.lost, after.duplicated) == (BURST, BURST, 0, 0), after
