"""Calling the full-grasp service (or the planning action) from Python: a mesh or cloud
in, a PipelineResult out.

Used by `gbc call`, the demo, the integration tests and the service benchmark.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Header

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Status
from gbc_interfaces.msg import StageProgress
from gbc_interfaces.srv import PlanGrasp
from gbc_ros import convert, heartbeat
from gbc_tools.pipeline import PipelineResult

SERVICE_NAME = "gbc/plan_grasp"


@dataclass
class GraspRequest:
    fingers: int = 0  # 0: the server's default
    friction_coefficient: float = 0.0
    time_budget: float = 0.0
    seed: int = 0
    hand_name: str = ""
    validate: bool = False  # simulate and re-rank (False: the server's validation.enabled)
    validation_budget: float = 0.0  # 0: the server's validation.budget


def build_request(
    request: GraspRequest,
    mesh: ObjectMesh | None = None,
    cloud_points: np.ndarray | None = None,
    cloud_normals: np.ndarray | None = None,
    header: Header | None = None,
    object_id: str = "",
) -> PlanGrasp.Request:
    msg = PlanGrasp.Request(
        fingers=request.fingers,
        friction_coefficient=request.friction_coefficient,
        time_budget=request.time_budget,
        seed=request.seed,
        hand_name=request.hand_name,
        validate=request.validate,
        validation_budget=request.validation_budget,
    )
    # The service refuses an empty frame: every pose of its answer is in the input's frame.
    header = header or Header(frame_id=mesh.frame_id if mesh is not None else "")
    if mesh is not None:
        msg.mesh = convert.mesh_to_msg(mesh, header)
    else:
        from gbc_ros.pointcloud import arrays_to_cloud

        msg.cloud = arrays_to_cloud(cloud_points, cloud_normals, header)
        msg.mesh.header = header
        msg.mesh.object_id = object_id
    return msg


def result_from_response(response: PlanGrasp.Response) -> PipelineResult:
    status = convert.status_from_msg(response.status)
    segmented, grasps = None, []
    if status.success:
        segmented = convert.segmented_from_msg(response.segmented_object)
        grasps = [convert.grasp_from_msg(g) for g in response.grasps]
    return PipelineResult(
        status=status, segmented=segmented, grasp=grasps[0] if grasps else None, grasps=grasps
    )


class GraspClient:
    """A node with a PlanGrasp client; `call()` blocks until the answer or a timeout."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.client = node.create_client(PlanGrasp, SERVICE_NAME)
        self.watch = ServerWatch(node, self.client.service_is_ready)

    def wait(self, timeout: float) -> bool:
        """Until the server is in the graph and its heartbeat is heard (a server killed
        moments ago lingers in the graph, silent), at most `timeout` seconds."""
        return self.watch.wait_ready(self.node, timeout)

    def response(self, request: PlanGrasp.Request, timeout: float) -> PlanGrasp.Response | None:
        """The service's response message as it came, or None after `timeout` seconds."""
        future = self.client.call_async(request)
        gone_check = self.watch.gone_check()
        gone = _with_executor(self.node, lambda executor: _spin_until(executor, future, timeout, gone_check))
        if not future.done():
            self.client.remove_pending_request(future)
            if gone:
                raise ServerGoneError(f"the {SERVICE_NAME} server went away before answering (it died or "
                                 "was stopped); the request may be sent again once it is back")
            return None
        return future.result()

    def call(self, request: PlanGrasp.Request, timeout: float) -> PipelineResult:
        start = time.perf_counter()
        try:
            response = self.response(request, timeout)
        except ServerGoneError as gone:
            return PipelineResult(status=Status.failure(GbcError(ErrorCode.NODE_DIED, str(gone))))
        if response is None:
            error = GbcError(ErrorCode.TIMEOUT, f"no answer from {SERVICE_NAME} within {timeout:g} s")
            return PipelineResult(status=Status.failure(error))
        result = result_from_response(response)
        result.status.timings["round_trip"] = time.perf_counter() - start
        return result


SPIN_SLICE = 0.1  # s: a blocking wait would hold a Ctrl-C back until the next message
HOLDERS_S = 1.0  # s after sending in which the servers heard alive may hold the request


def _with_executor(node: Node, run: Callable[[SingleThreadedExecutor], Any]) -> Any:
    """`run(executor)`'s result, with `node` in an executor of its own (clients in several
    threads must not share the global one)."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        return run(executor)
    finally:
        executor.remove_node(node)


# s the server may be missing from the graph before a pending call counts as lost (without
# heartbeats, a killed server leaves the graph once the middleware's lease runs out).
SERVER_GONE_S = 1.0
# s of spinning after a goal's result: feedback and result travel on different topics, and
# the last feedback (the ranked grasps) may be waiting behind the result.
FEEDBACK_DRAIN_S = 0.2


class ServerGoneError(Exception):
    """The server vanished with a request pending."""


class ServerWatch:
    """Whether the server that has a pending request of ours is still there: the PlanGrasp
    servers' heartbeats on gbc/progress (each process an instance), and the ROS graph."""

    def __init__(self, node: Node, in_graph: Callable[[], bool]) -> None:
        self.in_graph = in_graph
        self.heard: dict[str, float] = {}
        node.create_subscription(StageProgress, heartbeat.PROGRESS_TOPIC, self._on_progress,
                                 heartbeat.PROGRESS_QOS)

    def _on_progress(self, msg: StageProgress) -> None:
        if msg.stage == heartbeat.SERVER_STAGE:
            self.heard[msg.instance] = time.monotonic()

    def alive(self) -> set[str]:
        now = time.monotonic()
        return {i for i, heard in self.heard.items() if now - heard <= heartbeat.LEASE}

    def gone_check(self) -> Callable[[], bool]:
        """For one request sent now: true once every server heard alive in the first
        HOLDERS_S of the wait has been silent for heartbeat.LEASE (one restarted later is
        another process, which never got the request), or the server has been missing from
        the graph for SERVER_GONE_S. Heartbeats that queued while nobody spun count once
        taken in."""
        sent = time.monotonic()
        holders: set[str] = set()
        missing_since, seen = None, False

        def gone() -> bool:
            nonlocal missing_since, seen
            now = time.monotonic()
            if now - sent < HOLDERS_S:
                holders.update(self.alive())
            elif holders and all(now - self.heard[i] > heartbeat.LEASE for i in holders):
                return True
            if self.in_graph():
                missing_since, seen = None, True
            elif seen and missing_since is None:
                missing_since = now
            return missing_since is not None and now - missing_since >= SERVER_GONE_S

        return gone

    def wait_ready(self, node: Node, timeout: float) -> bool:
        end = time.monotonic() + timeout

        def wait(executor) -> None:
            while not (self.in_graph() and self.alive()) and time.monotonic() < end:
                executor.spin_once(timeout_sec=SPIN_SLICE)

        _with_executor(node, wait)
        return bool(self.in_graph() and self.alive())


def _spin_until(executor, future, timeout: float, gone: Callable[[], bool] | None = None) -> bool:
    """Spin until `future` is done or `timeout` s passed, in short slices, so that a
    Ctrl-C (KeyboardInterrupt) is raised within SPIN_SLICE. With `gone`, stop early once it
    says the server went away; returns whether it stopped for that."""
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=min(SPIN_SLICE, max(end - time.monotonic(), 0.0)))
        if gone is not None and not future.done() and gone():
            return True
    return False


def goal_from_request(request: PlanGrasp.Request):
    """The PlanGrasp action goal asking what the service request asks."""
    from gbc_interfaces.action import PlanGrasp as PlanGraspAction
    from gbc_tools.plan_action import REQUEST_FIELDS

    goal = PlanGraspAction.Goal(mesh=request.mesh, cloud=request.cloud, object_id=request.mesh.object_id)
    for name in REQUEST_FIELDS:
        setattr(goal, name, getattr(request, name))
    return goal


class ActionGraspClient:
    """A node with a PlanGrasp action client; `call()` blocks until the result, hands each
    feedback to `on_feedback`, and cancels the goal when interrupted (Ctrl-C) or late."""

    def __init__(self, node: Node) -> None:
        from rclpy.action import ActionClient

        from gbc_interfaces.action import PlanGrasp as PlanGraspAction

        self.node = node
        self.client = ActionClient(node, PlanGraspAction, SERVICE_NAME)
        self.watch = ServerWatch(node, self.client.server_is_ready)

    def wait(self, timeout: float) -> bool:
        """Until the server is in the graph and its heartbeat is heard (a server killed
        moments ago lingers in the graph, silent), at most `timeout` seconds."""
        return self.watch.wait_ready(self.node, timeout)

    def call(self, request: PlanGrasp.Request, timeout: float, on_feedback=None) -> PipelineResult:
        start = time.perf_counter()
        executor = SingleThreadedExecutor(context=self.node.context)
        executor.add_node(self.node)
        handle = None
        try:
            sent = self.client.send_goal_async(
                goal_from_request(request),
                feedback_callback=None if on_feedback is None else lambda m: on_feedback(m.feedback))
            _spin_until(executor, sent, timeout)
            handle = sent.result() if sent.done() else None
            if handle is None or not handle.accepted:
                error = GbcError(ErrorCode.TIMEOUT, f"{SERVICE_NAME}: goal not accepted within {timeout:g} s")
                return PipelineResult(status=Status.failure(error))
            answer = handle.get_result_async()
            gone = _spin_until(executor, answer, max(timeout - (time.perf_counter() - start), 0.0),
                               self.watch.gone_check())
            if gone:
                error = GbcError(ErrorCode.NODE_DIED, f"the {SERVICE_NAME} action server went away "
                                 "before the result (it died or was stopped)")
                return PipelineResult(status=Status.failure(error))
            if not answer.done():
                _spin_until(executor, handle.cancel_goal_async(), 5.0)
                error = GbcError(ErrorCode.TIMEOUT, f"no result from {SERVICE_NAME} within {timeout:g} s")
                return PipelineResult(status=Status.failure(error))
            if on_feedback is not None:
                drained = time.monotonic() + FEEDBACK_DRAIN_S
                while time.monotonic() < drained:
                    executor.spin_once(timeout_sec=max(drained - time.monotonic(), 0.0))
        except KeyboardInterrupt:
            if handle is not None:  # the server stops its work too
                self._cancel(executor, handle)
            raise
        finally:
            executor.remove_node(self.node)
        result = result_from_response(answer.result().result)
        result.status.timings["round_trip"] = time.perf_counter() - start
        return result

    @staticmethod
    def _cancel(executor, handle) -> None:
        """Cancel the goal and wait (briefly) for the server to take it."""
        import sys

        from rclpy.executors import ExternalShutdownException

        try:
            cancelling = handle.cancel_goal_async()
            _spin_until(executor, cancelling, 5.0)
            taken = cancelling.done() and len(cancelling.result().goals_canceling) > 0
        except (ExternalShutdownException, KeyboardInterrupt):
            taken = False
        print(f"[gbc call] goal {'cancelled' if taken else 'cancel not confirmed'}", file=sys.stderr)
