"""The full-grasp service: `gbc/plan_grasp` (gbc_interfaces/srv/PlanGrasp).

A mesh or a scanner cloud in; status, segmented object (parts, superquadrics, handle) and
the ranked grasps out (`grasp` = `grasps[0]`). Runs the same `pipeline.run_pipeline` as the
command line, so for the same input, parameters and seed it returns the same grasps as the
topic pipeline. The request's `hand_name` picks the hand ("" the node's `grasp.hand`).
With `validate` (or the node's `validation.enabled`) the hand grasps are then simulated
(gbc_physics) for `validation_budget` s of trials (0: `validation.budget`), on top of the
request's time budget, and re-ranked by held share, which becomes grasp_quality.
Every pose of the answer is in the input's `header.frame_id`, which must be set; a mesh or
cloud given in its own frame is first moved by `object_pose` into that frame.
Requests run concurrently (a reentrant callback group on a multi-threaded executor);
each honours its own time budget. Results are also drawn on `gbc/markers`. The same
planning is offered as the action `gbc/plan_grasp` (gbc_interfaces/action/PlanGrasp,
`gbc_tools.plan_action`), with progress feedback and cancel.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import placed, placement
from gbc_common.model import Status
from gbc_grasp.node import HAND_PARAMETER, refuse_unloadable_hand
from gbc_grasp.params import check_hand
from gbc_hands import hand_names
from gbc_interfaces.srv import PlanGrasp, PlanViewGrasps
from gbc_ros import convert, heartbeat, markers
from gbc_ros.heap_trim import HeapTrimmer
from gbc_ros.pointcloud import cloud_to_arrays
from gbc_ros.stage_node import PIPELINE_QOS, DeclaredParams, spin_node
from gbc_tools.batch.lookup import BatchLookup, BatchLookupParams
from gbc_tools.markers_node import object_markers
from gbc_tools.params_file import UNDECLARED
from gbc_tools.pipeline import (
    NAMESPACES,
    PipelineConfig,
    PipelineResult,
    mesh_from_cloud,
    run_pipeline,
    stage_params_types,
)
from gbc_tools.plan_action import PlanGraspActionServer
from gbc_tools.view_action import PlanViewGraspsActionServer
from gbc_tools.view_service import answer_view

EMPTY_FRAME = "frame_id is empty: every pose of the answer is in the input's frame"
# s of the time budget kept back for each part of the segmented object, to build and send
# the answer: the part messages' conversion here and in the client, 45-60 us a part in one
# process, 50-125 us end to end measured on a busy 2-core machine (3,922 parts: 0.2-0.5 s).
ANSWER_S_PER_PART = 100e-6
# s kept back from the stages' deadline for the unit of work a stage is in when the deadline
# passes (a stage checks it between units): the longest stretch between two checks on the
# 7,613-vertex objects, 10-15 ms here (a fit's candidate screen, a grasp's contact candidates).
WORK_UNIT_S = 0.015


def answer_seconds(parts: int) -> float:
    """The time an answer carrying `parts` parts is allowed for building and delivery."""
    return ANSWER_S_PER_PART * parts


class PlanGraspService(Node):
    def __init__(self) -> None:
        super().__init__("plan_grasp_service")
        # Every stage's seed comes from the request's `seed`: not declared here.
        undeclared = UNDECLARED["plan_grasp_service"]
        self._stage_params = {
            name: DeclaredParams(self, params_type, prefix=f"{name}.", exclude=undeclared)
            for name, params_type in stage_params_types().items()
        }
        self._batch = DeclaredParams(self, BatchLookupParams, prefix="batch.")
        self._lookup: tuple[tuple[str, bool], BatchLookup | None] = (("", False), None)
        self.marker_publisher = self.create_publisher(MarkerArray, "gbc/markers", PIPELINE_QOS)
        # rclpy calls the newest callback first: a bad hand is refused before DeclaredParams takes it.
        self.add_on_set_parameters_callback(self._on_set_hand)
        try:
            check_hand(self._stage_params["grasp"].value.hand)  # built before the first request
        except GbcError as error:
            # Kept: requests without a hand_name are answered INVALID_PARAMETER with this reason.
            self.get_logger().error(f"{HAND_PARAMETER}: {error}")
        # Every shipped hand is built now (about 1.4 s in all): a request naming one must not
        # spend its time budget building it (0.2-0.6 s each). One that cannot be built is
        # logged here and refused by name when a request asks for it.
        for name in hand_names():
            try:
                check_hand(name)
            except GbcError as error:
                self.get_logger().error(f"hand {name!r}: {error}")
        self.service = self.create_service(
            PlanGrasp, "gbc/plan_grasp", self.handle_request, callback_group=ReentrantCallbackGroup()
        )
        self.heap_trimmer = HeapTrimmer(self)
        self.action = PlanGraspActionServer(self, self._plan_goal,
                                            lambda: self.base_config(0).size_limits())
        self.view_service = self.create_service(
            PlanViewGrasps, "gbc/plan_view_grasps", self.handle_view_request,
            callback_group=ReentrantCallbackGroup(),
        )
        self.view_action = PlanViewGraspsActionServer(self, self.base_config, check_hand)
        # Clients take the server for dead (NODE_DIED) once these stop, rather than wait out
        # the middleware's liveliness lease (~20 s) before a killed server leaves the graph.
        self.heartbeat = heartbeat.Heartbeat(self, heartbeat.SERVER_STAGE, lambda: heartbeat.PERIOD)
        self.get_logger().info("gbc/plan_grasp and gbc/plan_view_grasps ready (services and actions)")

    def destroy_node(self) -> None:
        self.heartbeat.stop()
        self.action.shutdown()  # running goals stop, so the process can exit
        self.view_action.shutdown()
        super().destroy_node()

    def _plan_goal(self, node: PlanGraspService, request: PlanGrasp.Request, *args: Any,
                   **kwargs: Any) -> PipelineResult:
        """An action goal's planning (plan_from_request), the heap trimmed after it."""
        try:
            return plan_from_request(node, request, *args, **kwargs)
        finally:
            self.heap_trimmer.note_work()

    def _on_set_hand(self, parameters: list) -> SetParametersResult:
        return refuse_unloadable_hand(parameters)

    def base_config(self, seed: int) -> PipelineConfig:
        """The node's pipeline parameters, every stage seeded from `seed`."""
        return PipelineConfig(
            seed=seed, **{NAMESPACES[name]: declared.value for name, declared in self._stage_params.items()})

    def config(self, request: PlanGrasp.Request) -> PipelineConfig:
        """Pipeline parameters: the node's, overridden by the request's non-zero fields."""
        config = self.base_config(int(request.seed))
        overrides = {}
        if request.fingers:
            overrides["fingers"] = int(request.fingers)
        if request.friction_coefficient:
            overrides["friction_coefficient"] = float(request.friction_coefficient)
        if request.time_budget:
            overrides["time_budget"] = float(request.time_budget)
        if request.hand_name:
            overrides["hand"] = request.hand_name
        validation = {}
        if request.validate:
            validation["enabled"] = True
        if request.validation_budget:
            validation["budget"] = float(request.validation_budget)
        try:
            config.grasp = dataclasses.replace(config.grasp, **overrides).validate()
            config.validation = dataclasses.replace(config.validation, **validation).validate()
            if request.hand_name:
                check_hand(request.hand_name)
        except GbcError as error:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"request: {error}") from None
        return config

    def handle_request(self, request: PlanGrasp.Request, response: PlanGrasp.Response) -> PlanGrasp.Response:
        """Every request gets a response: nothing a request holds may raise out of here (a
        callback's exception would end the executor's next dispatch, and the node)."""
        start, started = time.perf_counter(), time.monotonic()
        try:
            header = request.mesh.header if len(request.mesh.triangles) else request.cloud.header
            object_id = request.mesh.object_id
            stored = self.stored_grasps(request)
            if stored is not None:
                return self._fill_stored(response, stored, header, object_id, start)
            result = plan_from_request(self, request, started=started)
            result.status.timings["service"] = time.perf_counter() - start
            self._fill(response, result, header, object_id)
        except Exception as error:
            self.get_logger().error(f"plan_grasp crashed:\n{traceback.format_exc()}")
            failure = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            status = Status.failure(failure, {"service": time.perf_counter() - start}, stage="service")
            response = PlanGrasp.Response()
            response.status = convert.status_to_msg(status)
            response.grasp.status = response.status
            response.segmented_object.status = response.status
        finally:
            self.heap_trimmer.note_work()  # the markers' millions of points freed too
        return response

    def handle_view_request(self, request: PlanViewGrasps.Request,
                            response: PlanViewGrasps.Response) -> PlanViewGrasps.Response:
        response = answer_view(request, self.base_config(int(request.seed)), check_hand,
                               self.get_logger().error)
        summary = response.summary
        self.get_logger().info(f"{summary.view_id}: {len(summary.object_ids)} object(s), "
                               f"{sum(1 for o in response.objects if o.grasps)} grasped"
                               + ("" if summary.status.code == 0 else f" ({summary.status.message})"))
        self.heap_trimmer.note_work()
        return response

    def stored_grasps(self, request: PlanGrasp.Request):
        """The GraspList a batch stored for this request's mesh and hand, or None."""
        params = self._batch.value
        if not params.results or not len(request.mesh.triangles) or not request.mesh.header.frame_id:
            return None
        if (request.fingers or request.friction_coefficient or request.time_budget or request.validate
                or request.validation_budget):
            return None  # the request asks for settings of its own: planned afresh
        if placement(*convert.pose_from_msg(request.object_pose)) is not None:
            return None  # the stored grasps are in the mesh's own frame
        wanted = (params.results, params.match_ids)
        if self._lookup[0] != wanted:
            try:
                self._lookup = (wanted, BatchLookup(*wanted))
                self.get_logger().info(f"batch results {params.results}: {len(self._lookup[1])} meshes")
            except Exception as error:  # a bad folder: logged, and every request planned
                self.get_logger().error(f"batch.results {params.results}: {error}")
                self._lookup = (wanted, None)
        lookup = self._lookup[1]
        if lookup is None:
            return None
        hand = request.hand_name or self._stage_params["grasp"].value.hand
        return lookup.find(convert.mesh_digest(request.mesh), request.mesh.object_id, hand)

    def _fill_stored(self, response: PlanGrasp.Response, stored, header, object_id: str,
                     start: float) -> PlanGrasp.Response:
        """The stored ranked grasps, in the request's frame (the mesh's own), stamped now."""
        status = Status(message=f"answered from batch results {self._batch.value.results}",
                        timings={"service": time.perf_counter() - start})
        response.status = convert.status_to_msg(status)
        for grasp in stored.grasps:
            grasp.header = header
            grasp.object_id = object_id or grasp.object_id
            grasp.status = response.status
            for stamped in (grasp.grasp_pose, grasp.pre_grasp_approach.direction,
                            grasp.post_grasp_retreat.direction):
                stamped.header = header
            for posture in (grasp.pre_grasp_posture, grasp.grasp_posture):
                posture.header = header
        response.grasps = list(stored.grasps)
        response.grasp = response.grasps[0]
        response.segmented_object.header = header
        response.segmented_object.object_id = object_id
        response.segmented_object.status = response.status
        response.segmented_object.handle_part = response.grasp.handle_part
        self.get_logger().info(f"{object_id or 'object'}: {len(stored.grasps)} grasp(s) from batch results")
        return response

    def _fill(self, response: PlanGrasp.Response, result: PipelineResult, header, object_id: str) -> None:
        status = result.status
        response.status = convert.status_to_msg(status)
        response.segmented_object = convert.segmented_to_msg(result.segmented, header, status, object_id)
        response.grasps = [convert.grasp_to_msg(g, header, status, object_id) for g in result.grasps]
        response.grasp = (
            response.grasps[0] if response.grasps else convert.grasp_to_msg(None, header, status, object_id)
        )
        if not status.success:
            where = f"{status.code.name} in {status.stage or 'request'}"
            self.get_logger().warning(f"{object_id or 'object'}: {where}: {status.message}")
            return
        self.get_logger().info(
            f"{object_id or 'object'}: handle {result.segmented.handle_part}, "
            f"{len(result.grasps)} {result.grasp.hand_name} grasp(s), best epsilon "
            f"{result.grasp.epsilon:.4f}, {status.timings['total']:.3f} s"
            + (f" ({status.message})" if status.message else "")
        )
        if self.marker_publisher.get_subscription_count():
            drawn = object_markers(result.segmented, result.grasp, header)
            self.marker_publisher.publish(markers.marker_array(drawn, header))


def plan_from_request(
    node: PlanGraspService, request: PlanGrasp.Request, cancel: Deadline | None = None,
    on_stage: Callable[[str, PipelineResult], None] | None = None, started: float | None = None,
) -> PipelineResult:
    """The request's mesh (or cloud) through the pipeline; never raises. Cancelling
    `cancel` stops it (CANCELED); `on_stage` hears each stage start (run_pipeline).

    The time budget runs from `started` (time.monotonic() when the request came in; None:
    now) to the answer sent: once the segmentation's parts are known, answer_seconds of
    them are kept back from the stages' deadline, and a failure whose parts could no longer
    be sent within the budget (validation's included) is answered without them."""
    started = time.monotonic() if started is None else started
    timings: dict[str, float] = {}
    stage = "request"
    try:
        config = node.config(request)
        budget = config.grasp.time_budget
        deadline = Deadline(budget) if cancel is None else cancel.within(budget)
        # The request's checks and conversions count, and the unit of work under way at the end.
        deadline.keep_back(time.monotonic() - started + WORK_UNIT_S)
        end = started + budget + (config.validation.budget if config.validation.enabled else 0.0)
        is_mesh = len(request.mesh.triangles) > 0
        if not is_mesh and not request.cloud.width * request.cloud.height:
            raise GbcError(ErrorCode.INVALID_INPUT, "request has neither mesh triangles nor cloud points")
        if not (request.mesh.header if is_mesh else request.cloud.header).frame_id:
            raise GbcError(ErrorCode.INVALID_INPUT, EMPTY_FRAME)
        pose = placement(*convert.pose_from_msg(request.object_pose))
        if is_mesh:
            mesh = convert.mesh_from_msg(request.mesh)
            if pose is not None:
                mesh = placed(mesh, *pose)
        else:
            stage = "cloud_to_mesh"
            if on_stage is not None:
                on_stage(stage, PipelineResult(status=Status(timings=timings)))
            points, normals = cloud_to_arrays(request.cloud)
            if pose is not None:  # the points, not the surface: the reconstruction sees the placed cloud
                rotation, translation = pose
                points = points @ rotation.T + translation
                normals = None if normals is None else normals @ rotation.T
            mesh = mesh_from_cloud(points, normals, config, timings, deadline)
            mesh.object_id, mesh.frame_id = request.mesh.object_id, request.cloud.header.frame_id
    except GbcError as error:
        return PipelineResult(status=Status.failure(error, timings, stage=stage))
    except Exception as error:  # a bug in a native library (open3d) or ours
        node.get_logger().error(f"{stage} crashed:\n{traceback.format_exc()}")
        failure = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
        return PipelineResult(status=Status.failure(failure, timings, stage=stage))

    def staged(name: str, so_far: PipelineResult) -> None:
        if name == "superquadric" and so_far.segmented is not None:
            deadline.keep_back(answer_seconds(len(so_far.segmented.parts)))
        if on_stage is not None:
            on_stage(name, so_far)

    result = run_pipeline(mesh, config, "grasp", deadline=deadline, on_stage=staged)
    result.status.timings = {**timings, **result.status.timings}
    if "cloud_to_mesh" in timings:
        result.status.timings["total"] += timings["cloud_to_mesh"]
    parts = len(result.segmented.parts) if result.segmented is not None else 0
    if not result.status.success and parts and answer_seconds(parts) > end - time.monotonic():
        result.segmented = None
        result.status.message += f" (its {parts} parts left out of the answer: no time left in the budget)"
    return result


def main(args: list[str] | None = None) -> None:
    spin_node(PlanGraspService, args, threads=4)
