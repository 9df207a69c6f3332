"""A `view_to_meshes` process killed while it holds a depth view (after publishing its first
object), and a view sent while no such node runs: the watchdog (its own process) answers
each view with one NODE_DIED summary on gbc/view/summary, naming the stage and why, and the
objects the dead node had published."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common.camera import CameraIntrinsics, depth_to_points, look_at  # noqa: E402
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_interfaces.msg import Status, ViewSummary  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_objects.views import DepthNoise, render_view, scene_layout  # noqa: E402
from gbc_ros.pointcloud import arrays_to_cloud  # noqa: E402
from gbc_tools.ros_harness import Collector, spin_until  # noqa: E402
from gbc_tools.suite import Suite, default_params_file  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NAMESPACE = "/view_watchdog_test"
FRAME = "camera_depth_optical_frame"
CAMERA = CameraIntrinsics.from_fov(320, 240, 58.0)


def _cloud_view(stamp: int) -> tuple[PointCloud2, str]:
    """Three objects on a table seen as an unorganized cloud, and its view id."""
    objects = [make_object(name, seed=101) for name in ("mug", "hammer", "bottle")]
    placed = scene_layout([o.mesh for o in objects], np.random.default_rng(stamp))
    pose = look_at(np.array([0.0, -0.5, 0.45]), np.array([0.0, 0.0, 0.04]))
    view = render_view([(v, o.mesh.faces) for v, o in zip(placed, objects, strict=True)], pose, CAMERA,
                       DepthNoise(), np.random.default_rng(stamp))
    points = depth_to_points(view.depth, CAMERA).reshape(-1, 3)
    header = Header(frame_id=FRAME, stamp=Time(sec=stamp))
    return arrays_to_cloud(points[np.isfinite(points).all(axis=1)], header=header), f"view_{stamp}_000000000"


def _summaries(collector: Collector, name: str) -> list[ViewSummary]:
    return [s for s in collector.messages if s.view_id == name]


def test_views_a_dead_view_node_swallowed_get_one_node_died_summary_each(test_node) -> None:
    suite = Suite(["view_to_meshes", "watchdog"], default_params_file(), respawn=False,
                  ros_args=["-r", f"__ns:={NAMESPACE}"])
    suite.start()
    clouds = test_node.create_publisher(PointCloud2, f"{NAMESPACE}/gbc/view/cloud", 10)
    summaries = Collector(test_node, ViewSummary, f"{NAMESPACE}/gbc/view/summary")
    meshes = Collector(test_node, ObjectMeshMsg, f"{NAMESPACE}/gbc/mesh")

    def published(name: str) -> list[str]:
        return [m.object_id for m in meshes.messages if m.object_id.startswith(name + "/")]

    try:
        # A view answered by the node itself: every hop matched, the watchdog saw it alive.
        for stamp in range(1, 40):
            cloud, probe = _cloud_view(stamp)
            clouds.publish(cloud)
            if spin_until(test_node, lambda n=probe: _summaries(summaries, n), timeout=6.0):
                break
        else:
            pytest.fail("no probe view was answered")
        spin_until(test_node, lambda: False, timeout=1.0)
        assert [s.status.code for s in _summaries(summaries, probe)] == [Status.OK]

        # Killed while it holds a view: after its first object, before the others.
        cloud, held = _cloud_view(100)
        clouds.publish(cloud)
        assert spin_until(test_node, lambda: published(held), timeout=30.0)
        # The watchdog, a reader of its own, may get the object moments after this process
        # does; the next object comes ~0.6 s after the first.
        spin_until(test_node, lambda: False, timeout=0.2)
        os.kill(suite.processes["view_to_meshes"].pid, signal.SIGKILL)
        assert spin_until(test_node, lambda: _summaries(summaries, held), timeout=20.0)
        assert 1 <= len(published(held)) < 3, "the kill landed after the view's last object"

        # Sent while no view_to_meshes node runs.
        cloud, unheard = _cloud_view(200)
        clouds.publish(cloud)
        assert spin_until(test_node, lambda: _summaries(summaries, unheard), timeout=20.0)
        spin_until(test_node, lambda: False, timeout=1.5)  # a repeat would come now

        for name, words in ((held, "that took it died"), (unheard, "no view_to_meshes node took it")):
            answers = _summaries(summaries, name)
            assert len(answers) == 1, f"{name}: {len(answers)} summaries"
            status = answers[0].status
            assert status.code == Status.NODE_DIED and status.stage == "view_to_meshes", status
            assert words in status.message, status.message
            assert list(answers[0].object_ids) == published(name)
            header = answers[0].header
            assert header.frame_id == FRAME and header.stamp.sec == int(name.split("_")[1])
    finally:
        test_node.destroy_subscription(meshes.subscription)
        test_node.destroy_subscription(summaries.subscription)
        test_node.destroy_publisher(clouds)
        suite.stop()
