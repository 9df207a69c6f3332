"""The planning action `gbc/plan_grasp` (gbc_interfaces/action/PlanGrasp), beside the service.

For long planning (a large scan, a physics check): the same pipeline as the service, with
feedback as each stage starts (the stage, the time since the goal was accepted, the
ranked grasps found so far) and cancel. A cancel request is always accepted; it cancels
the goal's Deadline, which every stage checks between units of work (the hand search
every wrist pose, validation before each simulated trial), and the goal ends CANCELED
with what it had. Goals run concurrently (a reentrant callback group). Every goal ends
with a result: succeeded (status OK), canceled, or aborted with the failure's status.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Status
from gbc_interfaces.action import PlanGrasp as PlanGraspAction
from gbc_interfaces.srv import PlanGrasp
from gbc_ros import convert
from gbc_tools.pipeline import PipelineResult

ACTION_NAME = "gbc/plan_grasp"
REQUEST_FIELDS = ("object_pose", "hand_name", "fingers", "friction_coefficient", "time_budget",
                  "seed", "validate", "validation_budget")


def request_from_goal(goal: PlanGraspAction.Goal) -> PlanGrasp.Request:
    """The service request a goal stands for: its one input (a shape_mesh becomes the
    request's mesh) and the same planning fields. GbcError(INVALID_INPUT) when the goal
    holds more than one input."""
    given = [name for name, present in (
        ("mesh", len(goal.mesh.triangles) > 0),
        ("cloud", goal.cloud.width * goal.cloud.height > 0),
        ("shape_mesh", len(goal.shape_mesh.triangles) > 0),
    ) if present]
    if len(given) > 1:
        raise GbcError(ErrorCode.INVALID_INPUT, f"goal holds {' and '.join(given)}: give exactly one input")
    request = PlanGrasp.Request(mesh=goal.mesh, cloud=goal.cloud)
    for name in REQUEST_FIELDS:
        setattr(request, name, getattr(goal, name))
    if given == ["shape_mesh"]:
        mesh = convert.mesh_from_shape_msg(goal.shape_mesh, goal.object_id, goal.shape_header.frame_id)
        request.mesh = convert.mesh_to_msg(mesh, goal.shape_header)
    elif given == ["cloud"]:
        request.mesh.object_id = goal.object_id  # a cloud has no id of its own
    return request


def input_header(request: PlanGrasp.Request):
    return request.mesh.header if len(request.mesh.triangles) else request.cloud.header


class PlanGraspActionServer:
    """The action server on `node`; `plan(node, request, cancel, on_stage)` does the work."""

    def __init__(self, node: Node, plan: Callable[..., PipelineResult]) -> None:
        self.node, self.plan = node, plan
        self._cancels: dict[bytes, Deadline] = {}
        self._lock = threading.Lock()
        self.server = ActionServer(
            node, PlanGraspAction, ACTION_NAME, self.execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=self.on_cancel,
            callback_group=ReentrantCallbackGroup(),
        )

    def _cancel_of(self, goal_handle) -> Deadline:
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            return self._cancels.setdefault(key, Deadline.never())

    def on_cancel(self, goal_handle) -> CancelResponse:
        self._cancel_of(goal_handle).cancel()
        return CancelResponse.ACCEPT

    def execute(self, goal_handle) -> PlanGraspAction.Result:
        """Every goal ends with a result; nothing it holds may raise out of here."""
        start = time.perf_counter()
        cancel = self._cancel_of(goal_handle)
        result = PlanGraspAction.Result()
        header, object_id = None, ""
        try:
            request = request_from_goal(goal_handle.request)
            header, object_id = input_header(request), request.mesh.object_id

            def on_stage(stage: str, so_far: PipelineResult) -> None:
                feedback = PlanGraspAction.Feedback(stage=stage, elapsed=time.perf_counter() - start)
                feedback.grasps = [convert.grasp_to_msg(g, header, so_far.status, object_id)
                                   for g in so_far.grasps]
                goal_handle.publish_feedback(feedback)

            planned = self.plan(self.node, request, cancel, on_stage)
        except Exception as error:  # a bad goal (GbcError) or a bug: a result, never a raise
            if not isinstance(error, GbcError):
                self.node.get_logger().error(f"{ACTION_NAME} goal crashed:\n{traceback.format_exc()}")
                error = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            planned = PipelineResult(status=Status.failure(error, {}, stage="request"))
        finally:
            with self._lock:
                self._cancels.pop(bytes(goal_handle.goal_id.uuid), None)
        status = planned.status
        status.timings["action"] = time.perf_counter() - start
        result.status = convert.status_to_msg(status)
        if header is not None:
            result.segmented_object = convert.segmented_to_msg(planned.segmented, header, status, object_id)
            result.grasps = [convert.grasp_to_msg(g, header, status, object_id) for g in planned.grasps]
        if status.code == ErrorCode.CANCELED:
            goal_handle.canceled()
        elif status.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result
