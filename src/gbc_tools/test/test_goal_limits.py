"""An action goal's shape_mesh over the server's size limits is refused on its lengths,
before its points are converted one by one (a million-point shape_mesh took a second)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import Header

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.mesh_headers import SizeLimits
from gbc_common.model import Status
from gbc_interfaces.action import PlanGrasp
from gbc_objects import make_object
from gbc_ros import convert
from gbc_tools import plan_action
from gbc_tools.pipeline import PipelineResult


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


class _GoalHandle:
    """What `PlanGraspActionServer._plan_goal` reads of an rclpy ServerGoalHandle."""

    def __init__(self, goal: PlanGrasp.Goal) -> None:
        self.request, self.goal_id = goal, SimpleNamespace(uuid=bytes(16))

    def publish_feedback(self, _feedback) -> None:
        pass


@pytest.mark.parametrize("vertices", [400, 1_000_003], ids=["planned", "over the limits"])
def test_a_goal_keeps_no_bulk_input_once_its_request_is_made(vertices):
    """rclpy keeps a finished goal, request and all, until its result expires (15 min): a
    goal's bulk arrays are dropped once its request is made, whatever its answer."""
    goal = _goal(400)
    if vertices > 400:
        goal.shape_mesh.vertices = list(goal.shape_mesh.vertices) * (vertices // 400 + 1)
    planned = []

    def plan(_node, request, _cancel, _on_stage) -> PipelineResult:
        planned.append(request)
        return PipelineResult(status=Status.failure(GbcError(ErrorCode.NO_FORCE_CLOSURE, "none"), {}))

    server = SimpleNamespace(limits=lambda: SizeLimits(10_000, 20_000), node=None, plan=plan)
    handle = _GoalHandle(goal)
    _result, code = plan_action.PlanGraspActionServer._plan_goal(server, handle, plan_action.Deadline.never(),
                                                                 lambda _stage: None)
    assert not handle.request.shape_mesh.vertices and not handle.request.shape_mesh.triangles
    assert not handle.request.mesh.vertices and handle.request.cloud.width == 0
    if vertices > 400:
        assert code is ErrorCode.INVALID_INPUT and not planned
    else:
        assert code is ErrorCode.NO_FORCE_CLOSURE and len(planned[0].mesh.triangles) > 0
