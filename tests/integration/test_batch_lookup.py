"""The service answers from a batch's results table for an object planned there: the
same mesh and hand, set with `ros2 param set plan_grasp_service batch.results DIR`; any
other object is planned as usual."""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from std_msgs.msg import Header  # noqa: E402

from gbc_common.meshio import load_mesh, save_mesh  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_tools.batch.manifest import read_items  # noqa: E402
from gbc_tools.batch.results import ResultsTable  # noqa: E402
from gbc_tools.batch.runner import run_sequential  # noqa: E402
from gbc_tools.batch.task import BatchSettings  # noqa: E402
from gbc_tools.client import GraspClient, GraspRequest, build_request  # noqa: E402

from .test_hands import set_parameter  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_a_planned_object_is_answered_from_the_table(suite, test_node, tmp_path):
    folder = tmp_path / "objects"
    folder.mkdir()
    save_mesh(make_object("hammer", seed=21, target_vertices=700).mesh, folder / "hammer.ply")
    out = tmp_path / "batch"
    run_sequential(read_items(folder), BatchSettings(hands=("franka_hand",), time_budget=1.0), out)
    stored = ResultsTable(out).read().to_pylist()[0]
    assert stored["success"], stored["message"]
    client = GraspClient(test_node)
    assert client.wait(60.0)
    assert set_parameter(test_node, "plan_grasp_service", "batch.results", str(out)).successful
    try:
        mesh = load_mesh(folder / "hammer.ply", "hammer")
        request = build_request(GraspRequest(hand_name="franka_hand"), mesh, header=Header(frame_id="table"))
        answer = client.response(request, timeout=120.0)
        assert answer.status.success and "answered from batch results" in answer.status.message
        assert [g.id for g in answer.grasps] == [g["id"] for g in stored["grasps"]]
        assert [g.grasp_quality for g in answer.grasps] == [g["grasp_quality"] for g in stored["grasps"]]
        assert answer.grasps[0].grasp_pose.header.frame_id == "table"
        assert answer.grasp.hand_name == "franka_hand"
        # Another hand, or another mesh: planned afresh.
        request.hand_name = "none"
        planned = client.response(request, timeout=120.0)
        assert planned.status.success and "batch" not in planned.status.message
        other = make_object("hammer", seed=22, target_vertices=700).mesh
        planned = client.response(build_request(GraspRequest(hand_name="franka_hand"), other,
                                                header=Header(frame_id="table")), timeout=120.0)
        assert planned.status.success and "batch" not in planned.status.message
    finally:
        assert set_parameter(test_node, "plan_grasp_service", "batch.results", "").successful
