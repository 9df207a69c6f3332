"""The action `gbc/plan_view_grasps` (gbc_interfaces/action/PlanViewGrasps), beside the service.

The same view pipeline and answer as the service `gbc/plan_view_grasps`
(view_service.answer_view), with feedback as the split and the meshing start and after
each object (the objects answered so far), and cancel: the goal's Deadline is checked
between the split, the meshing and the objects and inside each object's stages, and the
goal ends CANCELED with the objects answered before. Goals run on the pool of their own
that plan_action.GoalServer keeps, so a cancel is served however many goals run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, PointCloud2

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode
from gbc_interfaces.action import PlanViewGrasps as PlanViewGraspsAction
from gbc_interfaces.msg import ViewSummary
from gbc_ros import convert
from gbc_tools.pipeline import PipelineConfig
from gbc_tools.plan_action import GoalServer
from gbc_tools.view_pipeline import ViewResult
from gbc_tools.view_service import answer_view, object_list, view_header

ACTION_NAME = "gbc/plan_view_grasps"


class PlanViewGraspsActionServer(GoalServer):
    """`gbc/plan_view_grasps` on `node`: `base_config(seed)` gives the node's parameters,
    `check_hand(name)` raises GbcError for a hand that cannot be used."""

    def __init__(self, node: Node, base_config: Callable[[int], PipelineConfig],
                 check_hand: Callable[[str], Any]) -> None:
        self.base_config, self.check_hand = base_config, check_hand
        super().__init__(node, PlanViewGraspsAction, ACTION_NAME, self._plan_view,
                         lambda status: PlanViewGraspsAction.Result(
                             summary=ViewSummary(status=convert.status_to_msg(status))))

    def _plan_view(self, goal_handle, cancel: Deadline, set_stage: Callable[[str], None],
                   ) -> tuple[PlanViewGraspsAction.Result, ErrorCode]:
        start = time.perf_counter()
        goal = goal_handle.request
        header = view_header(goal)

        def on_object(stage: str, view: ViewResult) -> None:
            set_stage(stage)
            if cancel.cancelled:
                return  # the goal has its result: no more feedback
            goal_handle.publish_feedback(PlanViewGraspsAction.Feedback(
                stage=stage, elapsed=time.perf_counter() - start, objects_found=view.found,
                objects=[object_list(item, header) for item in view.objects]))

        try:
            response = answer_view(goal, self.base_config(int(goal.seed)), self.check_hand,
                                   self.node.get_logger().error, cancel, on_object)
        finally:
            # rclpy keeps every goal, with its request, until the result expires.
            goal.depth, goal.camera_info, goal.cloud = Image(), CameraInfo(), PointCloud2()
        result = PlanViewGraspsAction.Result(summary=response.summary, objects=response.objects)
        return result, ErrorCode.CANCELED if cancel.cancelled else ErrorCode(response.summary.status.code)
