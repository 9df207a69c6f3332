"""An action goal's shape_mesh over the server's size limits is refused on its lengths,
before its points are converted one by one (a million-point shape_mesh took a second)."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import Header

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.mesh_headers import SizeLimits
from gbc_interfaces.action import PlanGrasp
from gbc_objects import make_object
from gbc_ros import convert
from gbc_tools import plan_action


def _goal(vertices: int) -> PlanGrasp.Goal:
    mesh = make_object("mug", seed=0, target_vertices=vertices).mesh
    return PlanGrasp.Goal(shape_mesh=convert.mesh_to_shape_msg(mesh), shape_header=Header(frame_id="table"),
                          object_id="shape_mug")


def test_a_shape_mesh_over_the_limits_is_refused_before_conversion(monkeypatch):
    goal = _goal(400)
    vertices, faces = len(goal.shape_mesh.vertices), len(goal.shape_mesh.triangles)
    converted = []
    monkeypatch.setattr(plan_action.convert, "mesh_from_shape_msg",
                        lambda *args: converted.append(args) or pytest.fail("converted"))
    for limits, name in ((SizeLimits(max_vertices=vertices - 1), "max_vertices"),
                         (SizeLimits(max_faces=faces - 1), "max_faces")):
        with pytest.raises(GbcError) as refused:
            plan_action.request_from_goal(goal, limits)
        assert refused.value.code is ErrorCode.INVALID_INPUT
        assert f"segmentation.{name}" in str(refused.value)
    assert not converted


def test_a_shape_mesh_within_the_limits_becomes_the_request_mesh():
    goal = _goal(400)
    vertices, faces = len(goal.shape_mesh.vertices), len(goal.shape_mesh.triangles)
    request = plan_action.request_from_goal(goal, SizeLimits(vertices, faces))
    assert len(request.mesh.triangles) == 3 * faces  # flat i j k triples
    assert request.mesh.object_id == "shape_mug" and request.mesh.header.frame_id == "table"
