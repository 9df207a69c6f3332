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
from gbc_tools.ros_harness import GoalInFlight, spin_until  # noqa: E402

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


@pytest.fixture(scope="module")
def view_action(test_node, client):
    from rclpy.action import ActionClient

    from gbc_interfaces.action import PlanViewGrasps as PlanViewGraspsAction

    action = ActionClient(test_node, PlanViewGraspsAction, f"{NAMESPACE}/gbc/plan_view_grasps")
    assert action.wait_for_server(timeout_sec=60.0)
    return action, PlanViewGraspsAction


def _goal(goal_type, request: PlanViewGrasps.Request):
    return goal_type.Goal(**{name: getattr(request, name) for name in
                             ("depth", "camera_info", "cloud", "hand_name", "time_budget", "seed")})


def test_the_view_action_answers_as_the_service_with_feedback_per_object(test_node, client,
                                                                         view_action) -> None:
    action, kind = view_action
    request = _request()
    goal = GoalInFlight(action, test_node, _goal(kind, request))
    goal.result()
    answer = goal.answer
    assert answer.status == 4  # GoalStatus.STATUS_SUCCEEDED
    served = _call(test_node, client, request)
    assert list(answer.result.summary.object_ids) == list(served.summary.object_ids)
    assert [len(o.grasps) for o in answer.result.objects] == [len(o.grasps) for o in served.objects]
    for mine, theirs in zip(answer.result.objects, served.objects, strict=True):
        for a, b in zip(mine.grasps, theirs.grasps, strict=True):
            assert [c.position for c in a.contacts] == [c.position for c in b.contacts]
    stages = [f.stage for f in goal.feedback]
    assert stages[:2] == ["scene", "cloud_to_mesh"] and stages.count("object") == 2
    assert [len(f.objects) for f in goal.feedback if f.stage == "object"] == [1, 2]
    assert goal.feedback[-1].objects_found == 2


def test_a_cancelled_view_goal_ends_cancelled_and_the_server_goes_on(test_node, client, view_action) -> None:
    action, kind = view_action
    goal = GoalInFlight(action, test_node, _goal(kind, _request()))
    assert goal.accepted()
    assert spin_until(test_node, lambda: any(f.stage == "cloud_to_mesh" for f in goal.feedback), timeout=60)
    cancelling = goal.handle.cancel_goal_async()
    assert spin_until(test_node, cancelling.done, timeout=30)
    goal.result()
    answer = goal.answer
    assert answer.status == 5  # GoalStatus.STATUS_CANCELED
    assert answer.result.summary.status.code == Status.CANCELED
    assert "cancelled" in answer.result.summary.status.message
    assert len(answer.result.objects) < 2
    bad = GoalInFlight(action, test_node, _goal(kind, _request(depth=False)))  # neither input
    bad.result()
    answer = bad.answer
    assert answer.status == 6 and answer.result.summary.status.code == Status.INVALID_INPUT  # ABORTED


def test_a_cloud_in_the_robots_frame_with_its_camera_pose_is_answered_in_that_frame(test_node, client):
    """The view's cloud moved into a base frame, camera_pose placing the camera there: the
    same objects and table, every grasp in that frame, its seen contacts on the moved
    cloud. (The grasps themselves may differ: gravity is the frame's -z.)"""
    from geometry_msgs.msg import Point, Pose, Quaternion
    from scipy.spatial import cKDTree
    from scipy.spatial.transform import Rotation

    from gbc_ros.pointcloud import cloud_to_arrays

    in_camera = _call(test_node, client, _request(depth=False, cloud=True))
    rotation = Rotation.from_euler("xyz", [-2.0, 0.1, 0.4])
    translation = np.array([0.4, -0.1, 1.1])
    request = _request(depth=False, cloud=True)
    moved = rotation.apply(cloud_to_arrays(request.cloud)[0]) + translation
    request.cloud = arrays_to_cloud(moved, header=Header(frame_id="base_link", stamp=Time(sec=77)))
    x, y, z, w = rotation.as_quat()
    request.camera_pose = Pose(position=Point(x=translation[0], y=translation[1], z=translation[2]),
                               orientation=Quaternion(x=x, y=y, z=z, w=w))
    in_base = _call(test_node, client, request)
    assert in_base.summary.status.code == Status.OK, in_base.summary.status.message
    assert list(in_base.summary.object_ids) == list(in_camera.summary.object_ids)
    normal = rotation.apply(in_camera.summary.plane[:3])  # towards the camera, where the pose puts it
    offset = in_camera.summary.plane[3] - normal @ translation
    np.testing.assert_allclose(in_base.summary.plane, [*normal, offset], atol=1e-6)
    cloud = cKDTree(moved)
    for listed in in_base.objects:
        assert listed.header.frame_id == "base_link"
        assert listed.grasps, listed.status.message
        for grasp in listed.grasps:
            assert grasp.grasp_pose.header.frame_id == "base_link"
        seen = [[c.position.x, c.position.y, c.position.z] for c in listed.grasps[0].contacts if c.seen]
        assert seen and cloud.query(seen)[0].max() < 0.003


def test_a_camera_pose_with_a_depth_image_or_not_a_rotation_is_refused(test_node, client) -> None:
    request = _request()
    request.camera_pose.position.x = 0.5
    response = _call(test_node, client, request)
    assert response.summary.status.code == Status.INVALID_INPUT
    assert "camera_pose is for a cloud" in response.summary.status.message
    request = _request(depth=False, cloud=True)
    request.camera_pose.orientation.x = float("nan")
    response = _call(test_node, client, request)
    assert response.summary.status.code == Status.INVALID_INPUT
    assert "camera_pose" in response.summary.status.message
