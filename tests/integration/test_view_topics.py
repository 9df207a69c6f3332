"""A depth camera's view (sensor_msgs/Image + CameraInfo) through the topic pipeline.

The `view_to_meshes` node (its own process, with the pipeline's stages in theirs) splits a
rendered view of two objects on a table (a depth image, or the same as a PointCloud2) into
one mesh per object on gbc/mesh; each object
gets one answer on gbc/grasp under `<view id>/object_<k>`, in the camera's frame, and the
view one summary. A bad image or a missing CameraInfo gets a failed summary naming it, and
the node goes on.
"""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image, PointCloud2  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common.camera import CameraIntrinsics, depth_to_points, look_at  # noqa: E402
from gbc_interfaces.msg import Grasp as GraspMsg  # noqa: E402
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg  # noqa: E402
from gbc_interfaces.msg import Status, ViewSummary  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_objects.views import DepthNoise, render_view, scene_layout  # noqa: E402
from gbc_ros.depth_image import camera_info_to_msg, depth_to_msg  # noqa: E402
from gbc_ros.pointcloud import arrays_to_cloud  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, spin_until  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NAMESPACE = "/view_test"
FRAME = "camera_depth_optical_frame"
CAMERA = CameraIntrinsics.from_fov(240, 180, 58.0)
NODES = ["view_to_meshes", "segmentation", "superquadric", "handle", "grasp"]


def _view(names: list[str], seed: int) -> np.ndarray:
    objects = [make_object(n, seed=101) for n in names]
    placed = scene_layout([o.mesh for o in objects], np.random.default_rng(seed))
    pose = look_at(np.array([0.0, -0.5, 0.45]), np.array([0.0, 0.0, 0.04]))
    view = render_view([(v, o.mesh.faces) for v, o in zip(placed, objects, strict=True)], pose, CAMERA,
                       DepthNoise(), np.random.default_rng(seed))
    return view.depth


@pytest.fixture(scope="module")
def pipeline(test_node):
    process = start_process("gbc_tools.suite", ["--nodes", *NODES, "--ros-args", "-r", f"__ns:={NAMESPACE}"])
    info = test_node.create_publisher(CameraInfo, f"{NAMESPACE}/gbc/view/camera_info", 10)
    depth = test_node.create_publisher(Image, f"{NAMESPACE}/gbc/view/depth", 10)
    cloud = test_node.create_publisher(PointCloud2, f"{NAMESPACE}/gbc/view/cloud", 10)
    summaries = Collector(test_node, ViewSummary, f"{NAMESPACE}/gbc/view/summary")
    grasps = Collector(test_node, GraspMsg, f"{NAMESPACE}/gbc/grasp")
    fitted = Collector(test_node, SegmentedObjectMsg, f"{NAMESPACE}/gbc/fitted")

    def send(image: np.ndarray, stamp: int, encoding: str = "16UC1", frame: str = FRAME) -> str:
        header = Header(frame_id=frame, stamp=Time(sec=stamp))
        if encoding == "points":  # the same view as an unorganized cloud
            points = depth_to_points(image, CAMERA).reshape(-1, 3)
            cloud.publish(arrays_to_cloud(points[np.isfinite(points).all(axis=1)], header=header))
            return f"view_{stamp}_000000000"
        info.publish(camera_info_to_msg(CAMERA, Header(frame_id=FRAME, stamp=Time(sec=stamp))))
        spin_until(test_node, lambda: False, timeout=0.2)  # the CameraInfo first
        depth.publish(depth_to_msg(image, header, encoding) if encoding in ("16UC1", "32FC1")
                      else _raw(image, header, encoding))
        return f"view_{stamp}_000000000"

    try:
        # A view travelling the whole way proves every hop matched (volatile topics).
        probe = _view(["bottle"], 0)
        for stamp in range(1, 60):
            name = send(probe, stamp)
            if spin_until(test_node, lambda n=name: _answered(summaries, grasps, n), timeout=8.0):
                break
        else:
            pytest.fail("no probe view travelled the pipeline")
        yield send, summaries, grasps, fitted
    finally:
        stop_process(process)


def _raw(image: np.ndarray, header: Header, encoding: str) -> Image:
    data = np.zeros((image.shape[0], image.shape[1], 3), dtype=np.uint8)
    return Image(header=header, height=image.shape[0], width=image.shape[1], encoding=encoding,
                 step=image.shape[1] * 3, data=data.tobytes())


def _summary(summaries: Collector, name: str) -> ViewSummary | None:
    return next((s for s in summaries.messages if s.view_id == name), None)


def _answered(summaries: Collector, grasps: Collector, name: str) -> bool:
    summary = _summary(summaries, name)
    if summary is None:
        return False
    answered = {g.object_id for g in grasps.messages}
    return all(i in answered for i in summary.object_ids)


@pytest.mark.parametrize("encoding, stamp", [("16UC1", 1000), ("points", 1500)])
def test_each_object_of_a_view_is_answered_once_in_the_camera_frame(test_node, pipeline, encoding,
                                                                     stamp) -> None:
    send, summaries, grasps, _ = pipeline
    name = send(_view(["mug", "hammer"], 4), stamp, encoding)
    assert spin_until(test_node, lambda: _answered(summaries, grasps, name), timeout=120)
    spin_until(test_node, lambda: False, timeout=2.0)  # any repeat would come now
    summary = _summary(summaries, name)
    assert summary.status.code == Status.OK, summary.status.message
    assert list(summary.object_ids) == [f"{name}/object_0", f"{name}/object_1"]
    assert summary.header.frame_id == FRAME and np.linalg.norm(summary.plane[:3]) == pytest.approx(1.0)
    for object_id in summary.object_ids:
        answers = [g for g in grasps.messages if g.object_id == object_id]
        assert len(answers) == 1, f"{object_id}: {len(answers)} answers"
        assert answers[0].header.frame_id == FRAME and answers[0].header.stamp.sec == stamp


@pytest.mark.parametrize("encoding, frame, words", [
    ("rgb8", FRAME, "encoding 'rgb8'"),
    ("16UC1", "another_camera", "no CameraInfo for frame 'another_camera'"),
])
def test_a_bad_view_gets_one_failed_summary_and_the_node_goes_on(test_node, pipeline, encoding, frame,
                                                                 words) -> None:
    send, summaries, grasps, _ = pipeline
    stamp = 2000 if encoding == "rgb8" else 2001
    name = send(_view(["mug"], 1), stamp, encoding, frame)
    assert spin_until(test_node, lambda: _summary(summaries, name) is not None, timeout=30)
    summary = _summary(summaries, name)
    assert summary.status.code == Status.INVALID_INPUT and words in summary.status.message
    assert list(summary.object_ids) == []
    good = send(_view(["mug"], 1), stamp + 100)
    assert spin_until(test_node, lambda: _answered(summaries, grasps, good), timeout=60)


def test_the_superquadric_node_fits_each_seen_side_out_of_its_free_space(test_node, pipeline) -> None:
    """Each object's mesh says it is one side seen from the camera (the optical frame's
    origin) all the way to the superquadric node, which fits its parts as the library does
    for a seen side (free_space.py): the same fits, refitted here from its own message."""
    from gbc_ros import convert
    from gbc_superquadric import fit_parts
    from gbc_tools.pipeline import load_config
    from gbc_tools.suite import default_params_file

    send, summaries, grasps, fitted = pipeline
    name = send(_view(["mug", "hammer"], 4), 3000)
    assert spin_until(test_node, lambda: _answered(summaries, grasps, name), timeout=120)
    params = load_config(default_params_file()).fit
    assert params.seen_side_free_space
    for object_id in _summary(summaries, name).object_ids:
        msg = next(m for m in fitted.messages if m.object_id == object_id)
        assert msg.mesh.one_view
        received = convert.segmented_from_msg(msg)
        np.testing.assert_array_equal(received.mesh.viewpoint, np.zeros(3))
        again = fit_parts(received, params)
        for mine, theirs in zip(again.parts, received.parts, strict=True):
            np.testing.assert_allclose(mine.superquadric.shape_parameters(),
                                       theirs.superquadric.shape_parameters(), rtol=1e-6, atol=1e-9)


def test_a_cloud_in_the_robot_frame_is_answered_there_given_its_camera_pose(test_node, pipeline) -> None:
    """A cloud in base_link, with the camera's pose there on gbc/view/camera_pose: every
    object is answered in base_link, its mesh seen from the camera's position there, and
    the table's plane is base_link's z = 0, normal up."""
    from geometry_msgs.msg import PoseStamped

    from gbc_common.model import matrix_to_quaternion
    from gbc_ros import convert

    _, summaries, grasps, fitted = pipeline
    objects = [make_object(n, seed=101) for n in ("mug", "hammer")]
    placed = scene_layout([o.mesh for o in objects], np.random.default_rng(4))
    pose = look_at(np.array([0.0, -0.5, 0.45]), np.array([0.0, 0.0, 0.04]))
    view = render_view([(v, o.mesh.faces) for v, o in zip(placed, objects, strict=True)], pose, CAMERA,
                       DepthNoise(), np.random.default_rng(4))
    optical = depth_to_points(view.depth, CAMERA).reshape(-1, 3)
    optical = optical[np.isfinite(optical).all(axis=1)]
    in_base = optical @ pose[:3, :3].T + pose[:3, 3]
    stamp, frame = 3500, "base_link"
    camera_pose = PoseStamped(header=Header(frame_id=frame, stamp=Time(sec=stamp)),
                              pose=convert.pose_to_msg(pose[:3, 3], matrix_to_quaternion(pose[:3, :3])))
    poses = test_node.create_publisher(PoseStamped, f"{NAMESPACE}/gbc/view/camera_pose", 10)
    clouds = test_node.create_publisher(PointCloud2, f"{NAMESPACE}/gbc/view/cloud", 10)
    name = f"view_{stamp}_000000000"
    try:
        assert spin_until(test_node, lambda: min(poses.get_subscription_count(),
                                                 clouds.get_subscription_count()) > 0, timeout=30)
        poses.publish(camera_pose)  # the pose first: a cloud before it would be taken as optical
        spin_until(test_node, lambda: False, timeout=0.5)
        clouds.publish(arrays_to_cloud(in_base, header=Header(frame_id=frame, stamp=Time(sec=stamp))))
        assert spin_until(test_node, lambda: _answered(summaries, grasps, name), timeout=120)
    finally:
        test_node.destroy_publisher(poses)
        test_node.destroy_publisher(clouds)
    summary = _summary(summaries, name)
    assert summary.status.code == Status.OK and summary.header.frame_id == frame
    assert len(summary.object_ids) == 2
    np.testing.assert_allclose(summary.plane[:3], [0.0, 0.0, 1.0], atol=0.02)
    assert abs(summary.plane[3]) < 0.005  # the table is base_link's z = 0
    for object_id in summary.object_ids:
        answer = next(g for g in grasps.messages if g.object_id == object_id)
        assert answer.status.code == Status.OK and answer.header.frame_id == frame
        contacts = np.array([[c.position.x, c.position.y, c.position.z] for c in answer.contacts])
        assert contacts[:, 2].min() > -0.005  # on the objects, above the table
        mesh = convert.segmented_from_msg(next(m for m in fitted.messages if m.object_id == object_id)).mesh
        np.testing.assert_allclose(mesh.viewpoint, pose[:3, 3], atol=1e-9)


def test_a_seen_side_with_no_grasp_is_grasped_on_its_completed_hidden_side_over_topics(test_node) -> None:
    """The spatula's handle seen from one side gives the jaw no opposite side; its mesh,
    published on gbc/mesh as the one side a camera saw, is completed by the superquadric
    node's fits and grasped there by the grasp node (separate processes): one contact on the
    hidden side, marked unseen."""
    from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
    from gbc_objects.views import place_on_table
    from gbc_ros import convert
    from gbc_ros.stage_node import PIPELINE_QOS
    from gbc_tools.pipeline import PipelineConfig
    from gbc_tools.view_pipeline import run_view_pipeline

    camera = CameraIntrinsics.from_fov(320, 240, 58.0)
    pose = look_at(np.array([0.35, -0.2, 0.35]), np.array([0.0, 0.0, 0.05]))
    spatula = make_object("spatula", seed=101)
    placed = place_on_table(spatula.mesh.vertices, 0.3, np.zeros(2))
    view = render_view([(placed, spatula.mesh.faces)], pose, camera, DepthNoise(), np.random.default_rng(3))
    seen = run_view_pipeline(depth_to_points(view.depth, camera), "drawer", PipelineConfig(),
                             until="segment").objects[0].mesh
    assert seen.viewpoint is not None
    namespace = "/hidden_side_test"
    process = start_process("gbc_tools.suite", ["--nodes", "segmentation", "superquadric", "handle", "grasp",
                                                 "--ros-args", "-r", f"__ns:={namespace}",
                                                 "-p", "grasp.hand:=franka_hand"])
    try:
        meshes = test_node.create_publisher(ObjectMeshMsg, f"{namespace}/gbc/mesh", PIPELINE_QOS)
        grasps = Collector(test_node, GraspMsg, f"{namespace}/gbc/grasp")
        header = Header(frame_id=FRAME)
        for attempt in range(60):  # until the pipeline has matched and answered once
            seen.object_id = f"drawer/object_{attempt}"
            meshes.publish(convert.mesh_to_msg(seen, header))
            if spin_until(test_node, lambda: len(grasps.messages) > 0, timeout=10.0):
                break
        answer = grasps.messages[0]
        assert answer.status.code == Status.OK, answer.status.message
        assert "hidden side completed" in answer.status.message
        assert answer.hand_name == "franka_hand" and answer.header.frame_id == FRAME
        flags = [contact.seen for contact in answer.contacts]
        assert False in flags and True in flags
    finally:
        stop_process(process)
