"""The planning action `gbc/plan_grasp` (gbc_interfaces/action/PlanGrasp), beside the service.

For long planning (a large scan, a physics check): the same pipeline as the service, with
feedback as each stage starts (the stage, the time since the goal was accepted, the
ranked grasps found so far) and cancel. The ranked grasps come as feedback once the grasp
stage has found them: with the validation feedback, or (no validation) in a last "grasp"
feedback before the result. A cancel request is always accepted; it cancels
the goal's Deadline, which every stage checks between units of work (the hand search
every wrist pose, the physics check every 50 simulation steps), and the goal ends CANCELED
at once, naming the stage it was in: a unit of work that cannot be interrupted (one
Poisson solve of a cloud, up to about 2 s) finishes in the background and its result is
dropped. Goals run concurrently, on a pool of their own, so a cancel is served
however many goals run. Every goal ends with a result: succeeded (status OK), canceled,
or aborted with the failure's status.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from rclpy._rclpy_pybind11 import RCLError
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future as RclpyFuture
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh as ShapeMesh

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.mesh_headers import SizeLimits
from gbc_common.model import Status
from gbc_interfaces.action import PlanGrasp as PlanGraspAction
from gbc_interfaces.msg import ObjectMesh
from gbc_interfaces.srv import PlanGrasp
from gbc_ros import convert
from gbc_tools.pipeline import PipelineResult

ACTION_NAME = "gbc/plan_grasp"
GOAL_WORKERS = 4  # goals planned at once (the GIL shares the cores among them anyway)
REQUEST_FIELDS = ("object_pose", "hand_name", "fingers", "friction_coefficient", "time_budget",
                  "seed", "validate", "validation_budget")


def request_from_goal(goal: PlanGraspAction.Goal, limits: SizeLimits | None = None) -> PlanGrasp.Request:
    """The service request a goal stands for: its one input (a shape_mesh becomes the
    request's mesh) and the same planning fields. GbcError(INVALID_INPUT) when the goal
    holds more than one input, or a shape_mesh over `limits` (checked on its lengths,
    before its points are converted one by one)."""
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
        if limits is not None:
            limits.check(Path("shape_mesh"), len(goal.shape_mesh.vertices), len(goal.shape_mesh.triangles))
        mesh = convert.mesh_from_shape_msg(goal.shape_mesh, goal.object_id, goal.shape_header.frame_id)
        request.mesh = convert.mesh_to_msg(mesh, goal.shape_header)
    elif given == ["cloud"]:
        request.mesh.object_id = goal.object_id  # a cloud has no id of its own
    return request


def release_inputs(goal: PlanGraspAction.Goal) -> None:
    """Drop the goal's bulk inputs once its request is made: rclpy keeps every goal, with
    its request, until the result expires (15 min), and a shape_mesh at the size limit is
    about 160 MB of Python Points."""
    goal.mesh, goal.cloud, goal.shape_mesh = ObjectMesh(), PointCloud2(), ShapeMesh()


def input_header(request: PlanGrasp.Request):
    return request.mesh.header if len(request.mesh.triangles) else request.cloud.header


class GoalServer:
    """An action server on `node` whose goals run `work(goal_handle, cancel, set_stage)` on a
    pool of their own, which returns (result, ErrorCode); `failure_result(status)` is the
    result of a goal cancelled before its work ends, or whose work crashed.

    `execute` awaits the work, so the node's executor threads stay free for cancel
    requests, new goals and the services however many goals run (at most GOAL_WORKERS run
    at once; the others wait their turn, cancellable). A cancel request is always
    accepted: it cancels the goal's Deadline (`cancel`), and the goal ends CANCELED at
    once with `failure_result`, naming the stage last given to `set_stage`.
    """

    def __init__(self, node: Node, action_type: type, name: str, work: Callable[..., tuple],
                 failure_result: Callable[[Status], Any]) -> None:
        self.node, self.name, self.work, self.failure_result = node, name, work, failure_result
        self._cancels: dict[bytes, Deadline] = {}
        self._results: dict[bytes, tuple[RclpyFuture, list[str]]] = {}  # what execute awaits, the stage
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=GOAL_WORKERS, thread_name_prefix="plan_goal")
        self.server = ActionServer(
            node, action_type, name, self.execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=self.on_cancel,
            callback_group=ReentrantCallbackGroup(),
        )

    def shutdown(self) -> None:
        """Stop every goal's work (they end within a stage check) and the pool."""
        with self._lock:
            for cancel in self._cancels.values():
                cancel.cancel()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self.server.destroy()

    def _cancel_of(self, goal_handle) -> Deadline:
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            return self._cancels.setdefault(key, Deadline.never())

    def on_cancel(self, goal_handle) -> CancelResponse:
        if goal_handle.is_active:  # a finished goal keeps no entry
            self._cancel_of(goal_handle).cancel()
            key = bytes(goal_handle.goal_id.uuid)
            with self._lock:
                done, stage = self._results.get(key, (None, [""]))
            if done is not None:
                failed = Status.failure(GbcError(ErrorCode.CANCELED, f"cancelled during {stage[0]}"), {},
                                        stage=stage[0])
                self._answer(done, (self.failure_result(failed), ErrorCode.CANCELED))
        return CancelResponse.ACCEPT

    async def execute(self, goal_handle) -> Any:
        """Every goal ends with a result; nothing it holds may raise out of here."""
        done, key = RclpyFuture(), bytes(goal_handle.goal_id.uuid)
        with self._lock:
            self._results[key] = (done, ["request"])
        work = self._pool.submit(self._work, goal_handle)
        work.add_done_callback(lambda finished: self._answer(done, finished.result()))
        try:
            result, code = await done
        finally:
            with self._lock:
                self._results.pop(key, None)
        try:
            if code == ErrorCode.CANCELED:
                _await_cancel_state(goal_handle)
                if goal_handle.is_cancel_requested:
                    goal_handle.canceled()
                else:
                    goal_handle.abort()
            elif code == ErrorCode.OK:
                goal_handle.succeed()
            else:
                goal_handle.abort()
        except RCLError as error:  # a state the goal can no longer take: rclpy aborts it
            self.node.get_logger().warning(f"{self.name}: goal state: {error}")
        return result

    def _answer(self, done: RclpyFuture, answer: tuple) -> None:
        """Hand the goal its result (the first of the work's and a cancel's), and wake the
        executor: it would otherwise resume the goal only at its next wake-up (up to 0.1 s
        later)."""
        with self._lock:
            if done.done():
                return
            done.set_result(answer)
        executor = self.node.executor
        if executor is not None:
            executor.wake()

    def _work(self, goal_handle) -> tuple[Any, ErrorCode]:
        """The goal's work and its result message, on the pool; never raises."""
        key = bytes(goal_handle.goal_id.uuid)

        def set_stage(stage: str) -> None:
            with self._lock:
                self._results.get(key, (None, [""]))[1][0] = stage

        try:
            return self.work(goal_handle, self._cancel_of(goal_handle), set_stage)
        except Exception as error:  # a bug: a result, never a raise
            self.node.get_logger().error(f"{self.name} goal crashed:\n{traceback.format_exc()}")
            bug = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            return self.failure_result(Status.failure(bug, {}, stage="action")), ErrorCode.INTERNAL_ERROR
        finally:
            with self._lock:
                self._cancels.pop(key, None)


class PlanGraspActionServer(GoalServer):
    """`gbc/plan_grasp` on `node`; `plan(node, request, cancel, on_stage)` does the work."""

    def __init__(self, node: Node, plan: Callable[..., PipelineResult],
                 limits: Callable[[], SizeLimits] | None = None) -> None:
        self.plan, self.limits = plan, limits
        super().__init__(node, PlanGraspAction, ACTION_NAME, self._plan_goal,
                         lambda status: PlanGraspAction.Result(status=convert.status_to_msg(status)))

    def _plan_goal(self, goal_handle, cancel: Deadline, set_stage: Callable[[str], None],
                   ) -> tuple[PlanGraspAction.Result, ErrorCode]:
        start = time.perf_counter()
        result = PlanGraspAction.Result()
        header, object_id = None, ""
        try:
            try:
                request = request_from_goal(goal_handle.request, self.limits() if self.limits else None)
            finally:
                release_inputs(goal_handle.request)
            header, object_id = input_header(request), request.mesh.object_id

            grasps_sent = False

            def on_stage(stage: str, so_far: PipelineResult) -> None:
                nonlocal grasps_sent
                set_stage(stage)
                if cancel.cancelled:
                    return  # the goal has its result: no more feedback
                feedback = PlanGraspAction.Feedback(stage=stage, elapsed=time.perf_counter() - start)
                feedback.grasps = [convert.grasp_to_msg(g, header, so_far.status, object_id)
                                   for g in so_far.grasps]
                grasps_sent |= bool(feedback.grasps)
                goal_handle.publish_feedback(feedback)

            planned = self.plan(self.node, request, cancel, on_stage)
            if planned.status.success and planned.grasps and not grasps_sent:
                # The grasp stage was the last: its grasps, as the feedback promises.
                on_stage("grasp", planned)
        except GbcError as error:  # a bad goal
            planned = PipelineResult(status=Status.failure(error, {}, stage="request"))
        status = planned.status
        status.timings["action"] = time.perf_counter() - start
        result.status = convert.status_to_msg(status)
        if header is not None:
            result.segmented_object = convert.segmented_to_msg(planned.segmented, header, status, object_id)
            result.grasps = [convert.grasp_to_msg(g, header, status, object_id) for g in planned.grasps]
        return result, ErrorCode(status.code)


def _await_cancel_state(goal_handle, seconds: float = 1.0) -> None:
    """rclpy marks a goal CANCELING only after the cancel callback returns; the work may
    see the cancel first. Wait (briefly) for the state to follow."""
    end = time.monotonic() + seconds
    while not goal_handle.is_cancel_requested and time.monotonic() < end:
        time.sleep(0.002)
