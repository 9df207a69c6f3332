"""The `gbc/plan_view_grasps` service (its own process): one depth view (or the same view as a
PointCloud2) in, a grasp list per object out, every pose in the camera's frame; a bad request
gets one failed summary."""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common.camera import CameraIntrinsics, depth_to_points, look_at  # noqa: E402
from gbc_interfaces.msg import Status  # noqa: E402
from gbc_interfaces.srv import PlanViewGrasps  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_objects.views import DepthNoise, render_view, scene_layout  # noqa: E402
from gbc_ros.depth_image import camera_info_to_msg, depth_to_msg  # noqa: E402
from gbc_ros.pointcloud import arrays_to_cloud  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import spin_until  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NAMESPACE = "/view_service_test"
FRAME = "head_camera_optical"
CAMERA = CameraIntrinsics.from_fov(240, 180, 58.0)


@pytest.fixture(scope="module")
def client(test_node):
    process = start_process("gbc_tools.suite", ["--nodes", "plan_grasp_service", "--ros-args", "-r",
                                                 f"__ns:={NAMESPACE}"])
    client = test_node.create_client(PlanViewGrasps, f"{NAMESPACE}/gbc/plan_view_grasps")
    try:
        assert spin_until(test_node, client.service_is_ready, timeout=120), "no view service"
        yield client
    finally:
        test_node.destroy_client(client)
        stop_process(process)


def _view():
    objects = [make_object("mug", seed=101), make_object("hammer", seed=101)]
    placed = scene_layout([o.mesh for o in objects], np.random.default_rng(4))
    pose = look_at(np.array([0.0, -0.5, 0.45]), np.array([0.0, 0.0, 0.04]))
    return render_view([(v, o.mesh.faces) for v, o in zip(placed, objects, strict=True)], pose, CAMERA,
                       DepthNoise(), np.random.default_rng(4))


def _request(frame: str = FRAME, encoding: str = "16UC1", depth: bool = True, cloud: bool = False
             ) -> PlanViewGrasps.Request:
    view = _view()
    header = Header(frame_id=frame, stamp=Time(sec=77))
    request = PlanViewGrasps.Request(hand_name="franka_hand", seed=3)
    if depth:
        request.depth = depth_to_msg(view.depth, header, encoding)
        request.camera_info = camera_info_to_msg(CAMERA, header)
    if cloud:  # the same view as an unorganized cloud of its readings
        points = depth_to_points(view.depth, CAMERA).reshape(-1, 3)
        request.cloud = arrays_to_cloud(points[np.isfinite(points).all(axis=1)], header=header)
    return request


def _call(node, client, request) -> PlanViewGrasps.Response:
    future = client.call_async(request)
    assert spin_until(node, future.done, timeout=180), "no answer"
    return future.result()


def test_each_object_of_the_view_gets_its_grasp_list_in_the_camera_frame(test_node, client) -> None:
    response = _call(test_node, client, _request())
    summary = response.summary
    assert summary.status.code == Status.OK, summary.status.message
    assert summary.view_id == "view_77_000000000"
    assert list(summary.object_ids) == ["view_77_000000000/object_0", "view_77_000000000/object_1"]
    assert [o.object_id for o in response.objects] == list(summary.object_ids)
    for listed in response.objects:
        assert listed.header.frame_id == FRAME
        assert listed.status.code in (Status.OK, Status.HAND_APERTURE, Status.HAND_COLLISION,
                                      Status.HAND_UNREACHABLE), listed.status.message
        for grasp in listed.grasps:
            assert grasp.hand_name == "franka_hand" and grasp.grasp_pose.header.frame_id == FRAME
    # The same request and seed, the same answer.
    again = _call(test_node, client, _request())
    assert [len(o.grasps) for o in again.objects] == [len(o.grasps) for o in response.objects]


@pytest.mark.parametrize("frame, encoding, words", [
    ("", "16UC1", "frame_id is empty"),
    (FRAME, "32FC1", None),
])
def test_requests_are_answered_once_whatever_they_hold(test_node, client, frame, encoding, words) -> None:
    response = _call(test_node, client, _request(frame, encoding))
    if words is None:  # metres instead of millimetres: the same view
        assert response.summary.status.code == Status.OK
        assert len(response.objects) == 2
        return
    assert response.summary.status.code == Status.INVALID_INPUT and words in response.summary.status.message
    assert list(response.objects) == []


def test_the_view_as_a_point_cloud_gets_its_objects_in_the_clouds_frame(test_node, client) -> None:
    response = _call(test_node, client, _request(depth=False, cloud=True))
    summary = response.summary
    assert summary.status.code == Status.OK, summary.status.message
    assert list(summary.object_ids) == ["view_77_000000000/object_0", "view_77_000000000/object_1"]
    for listed in response.objects:
        assert listed.header.frame_id == FRAME
        for grasp in listed.grasps:
            assert grasp.grasp_pose.header.frame_id == FRAME


@pytest.mark.parametrize("depth, cloud, words", [(True, True, "both"), (False, False, "neither")])
def test_a_request_needs_exactly_one_view_input(test_node, client, depth, cloud, words) -> None:
    response = _call(test_node, client, _request(depth=depth, cloud=cloud))
    assert response.summary.status.code == Status.INVALID_INPUT
    message = response.summary.status.message
    assert "exactly one of depth" in message and words in message
    assert list(response.objects) == []
