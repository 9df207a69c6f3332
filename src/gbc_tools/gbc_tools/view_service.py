"""The `gbc/plan_view_grasps` service: one view (a depth image or a PointCloud2) in, a ranked
grasp list per object out.

Served by the plan_grasp_service node beside `gbc/plan_grasp`, with the same parameters
(the node's `view_to_meshes.*`, `cloud_to_mesh.*` and stage sections), overridden by the
request's non-zero fields. Every request gets a response; a view that gives no object
answers a failed summary naming why, and no object lists.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from collections.abc import Callable
from typing import Any

from gbc_common.camera import depth_image_points
from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import placement
from gbc_common.model import Status
from gbc_interfaces.msg import GraspList, ViewSummary
from gbc_interfaces.srv import PlanViewGrasps
from gbc_ros import convert
from gbc_ros.depth_image import depth_from_msg, intrinsics_from_msg, view_id
from gbc_ros.pointcloud import cloud_to_arrays
from gbc_tools.pipeline import PipelineConfig
from gbc_tools.view_pipeline import ViewResult, run_view_pipeline

STAGE = "view_to_meshes"


def view_config(base: PipelineConfig, request: PlanViewGrasps.Request) -> PipelineConfig:
    """The node's parameters, the request's hand, budget and seed over them."""
    overrides: dict[str, Any] = {}
    if request.hand_name:
        overrides["hand"] = request.hand_name
    if request.time_budget:
        overrides["time_budget"] = float(request.time_budget)
    try:
        grasp = dataclasses.replace(base.grasp, **overrides).validate()
    except GbcError as error:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"request: {error}") from None
    return dataclasses.replace(base, grasp=grasp, seed=int(request.seed))


def _has_depth(request: PlanViewGrasps.Request) -> bool:
    return len(request.depth.data) > 0


def _has_cloud(request: PlanViewGrasps.Request) -> bool:
    return int(request.cloud.width) * int(request.cloud.height) > 0


def view_input(request: PlanViewGrasps.Request) -> str | None:
    """Which input the request gives, "depth" or "cloud"; None for both or neither."""
    depth, cloud = _has_depth(request), _has_cloud(request)
    if depth == cloud:
        return None
    return "depth" if depth else "cloud"


def answer_view(request: PlanViewGrasps.Request, base: PipelineConfig, check_hand: Callable[[str], Any],
                log_error: Callable[[str], Any], cancel: Deadline | None = None,
                on_object: Callable[[str, ViewResult], None] | None = None) -> PlanViewGrasps.Response:
    """The response to one request (or an action goal: the same fields); never raises
    (`check_hand` raises GbcError for a hand that cannot be used; `log_error` hears a bug's
    traceback). `cancel` and `on_object` go to run_view_pipeline: a cancelled view answers
    CANCELED with the objects answered before."""
    response = PlanViewGrasps.Response()
    given = view_input(request)
    header = view_header(request)
    name = view_id(header)
    started = time.perf_counter()
    try:
        if given is None:
            raise GbcError(ErrorCode.INVALID_INPUT, "give exactly one of depth (an image) and cloud "
                           "(points): this request has " + ("both" if _has_depth(request) else "neither"))
        if not header.frame_id:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{given}.header.frame_id is empty: the camera's frame "
                           "is the frame of every answer")
        config = view_config(base, request)
        if request.hand_name:
            check_hand(request.hand_name)
        camera_pose = placement(*convert.pose_from_msg(request.camera_pose), what="camera_pose")
        if given == "cloud":
            points = cloud_to_arrays(request.cloud)[0]
        else:
            if camera_pose is not None:
                raise GbcError(ErrorCode.INVALID_INPUT, "camera_pose is for a cloud: a depth image is in its "
                               "camera's optical frame (depth.header.frame_id)")
            points = depth_image_points(*depth_from_msg(request.depth),
                                        intrinsics_from_msg(request.camera_info))
        result = run_view_pipeline(points, name, config, cancel=cancel, on_object=on_object,
                                   camera_pose=camera_pose)
    except GbcError as error:
        response.summary = _summary(header, name, Status.failure(error, stage=STAGE))
        return response
    except Exception as error:  # a bug: one failed answer, the service goes on
        log_error(f"plan_view_grasps crashed:\n{traceback.format_exc()}")
        failure = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
        response.summary = _summary(header, name, Status.failure(failure, stage=STAGE))
        return response
    status = result.status
    status.timings = {**status.timings, "service": time.perf_counter() - started}
    response.summary = _summary(header, name, status, [o.object_id for o in result.objects])
    if result.plane is not None:
        response.summary.plane = [float(v) for v in result.plane]
    response.objects = [object_list(item, header) for item in result.objects]
    return response


def _summary(header, name: str, status: Status, object_ids: list[str] | None = None) -> ViewSummary:
    return ViewSummary(header=header, view_id=name, object_ids=object_ids or [],
                       status=convert.status_to_msg(status))


def object_list(item, header) -> GraspList:
    """The GraspList answering one object of a view (its ranked grasps, or its failure)."""
    grasps = item.result.grasps if item.result is not None else []
    return convert.grasp_list_to_msg(grasps, header, item.status, object_id=item.object_id)


def view_header(request: PlanViewGrasps.Request):
    """The header of the request's input: its cloud's when it gives one, else its depth's."""
    return request.cloud.header if view_input(request) == "cloud" else request.depth.header
