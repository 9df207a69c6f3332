"""Defects an outside tester found in the running suite, each reproduced over real topics
and the real service, every node its own process: absurd clouds refused while the service
keeps serving, failures arriving with their own code and stage, bursts answered in full,
overload answered rather than dropped, duplicate deliveries answered once."""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from sensor_msgs.msg import PointCloud2  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg  # noqa: E402
from gbc_interfaces.msg import Status as StatusMsg  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_objects.hostile import small_sphere  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_ros.stage_node import PIPELINE_QOS  # noqa: E402
from gbc_tools.client import GraspClient, GraspRequest, build_request  # noqa: E402
from gbc_tools.hostile_clouds import absurd_clouds  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, spin_until  # noqa: E402
from gbc_tools.suite import default_params_file  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TEST_VERTICES = 900


def stamped(seconds: int, frame: str = "world") -> Header:
    header = Header(frame_id=frame)
    header.stamp.sec = seconds
    return header


def test_absurd_clouds_are_refused_and_the_service_keeps_serving(suite, test_node):
    client = GraspClient(test_node)
    assert client.wait(60.0)
    for name, cloud in absurd_clouds().items():
        request = build_request(GraspRequest(), None, np.zeros((0, 3)), None, stamped(710))
        request.cloud = cloud
        result = client.call(request, 60)
        assert result.status.code == StatusMsg.INVALID_INPUT, f"{name}: {result.status.message}"
        # The next request, from the same client, is served (a stored exception would end it).
        mesh = make_object("mug", seed=8, target_vertices=TEST_VERTICES).mesh
        after = client.call(build_request(GraspRequest(fingers=3), mesh, header=stamped(711)), 120)
        assert after.status.success, f"after {name}: {after.status.message}"
    assert suite.processes["plan_grasp_service"].poll() is None
    assert suite.restarts["plan_grasp_service"] == 0


def test_service_accepts_the_whole_uint32_seed_range(suite, test_node):
    client = GraspClient(test_node)
    assert client.wait(60.0)
    mesh = make_object("hammer", seed=3, target_vertices=TEST_VERTICES).mesh
    for seed in (2**31, 2**32 - 1):
        request = build_request(GraspRequest(fingers=3, seed=seed), mesh, header=stamped(720))
        result = client.call(request, 120)
        assert result.status.success, f"seed {seed}: {result.status.message}"


def test_absurd_cloud_on_the_topic_is_answered_and_the_node_survives(suite, test_node):
    cloud_pub = test_node.create_publisher(PointCloud2, "gbc/cloud", PIPELINE_QOS)
    meshes = Collector(test_node, ObjectMeshMsg, "gbc/mesh")
    assert spin_until(test_node, lambda: cloud_pub.get_subscription_count() > 0, timeout=60)
    clouds = absurd_clouds()
    for cloud in clouds.values():
        cloud_pub.publish(cloud)
    stamps = {c.header.stamp.sec for c in clouds.values()}

    def answered() -> list:
        return [m for m in meshes.messages if m.header.stamp.sec in stamps]

    assert spin_until(test_node, lambda: len(answered()) >= len(clouds), timeout=60), answered()
    for msg in answered():
        assert msg.status.code == StatusMsg.INVALID_INPUT and msg.status.stage == "cloud_to_mesh"
    assert suite.processes["cloud_to_mesh"].poll() is None
    assert suite.restarts["cloud_to_mesh"] == 0
    test_node.destroy_publisher(cloud_pub)
    test_node.destroy_subscription(meshes.subscription)


@pytest.fixture
def lone_segmentation(test_node, request):
    """One segmentation node in a namespace of its own, with the node.* overrides given."""
    namespace = f"/{request.node.name[:40]}"
    overrides = getattr(request, "param", {})
    args = ["segmentation", "--ros-args", "-r", f"__ns:={namespace}"]
    args += ["--params-file", str(default_params_file())]
    for key, value in overrides.items():
        args += ["-p", f"{key}:={value}"]
    process = start_process("gbc_tools.nodes", args)
    publisher = test_node.create_publisher(ObjectMeshMsg, f"{namespace}/gbc/mesh", PIPELINE_QOS)
    answers = Collector(test_node, SegmentedObjectMsg, f"{namespace}/gbc/segmented")
    try:
        assert spin_until(
            test_node,
            lambda: (
                publisher.get_subscription_count() > 0
                and test_node.count_publishers(f"{namespace}/gbc/segmented") > 0
            ),
            timeout=60,
        )
        # Our subscription is matched on the node's side once a probe comes back.
        for attempt in range(30):
            publisher.publish(ObjectMeshMsg(object_id=f"__probe_{attempt}"))
            if spin_until(test_node, lambda: bool(answers.messages), timeout=2.0):
                break
        yield publisher, answers, process
    finally:
        assert stop_process(process, timeout=20) == 0
        test_node.destroy_publisher(publisher)
        test_node.destroy_subscription(answers.subscription)


def _answers_for(answers: Collector, prefix: str) -> list:
    return [m for m in answers.messages if m.object_id.startswith(prefix)]


def test_a_burst_beyond_the_dds_depth_is_answered_in_full(lone_segmentation, test_node):
    """150 inputs at once into a busy node (the DDS depth is 100): every one answered."""
    publisher, answers, process = lone_segmentation
    count = 150
    for index in range(count):
        publisher.publish(convert.mesh_to_msg(small_sphere(index), stamped(800)))
    assert spin_until(test_node, lambda: len(_answers_for(answers, "sphere_")) >= count, timeout=180), (
        f"{len(_answers_for(answers, 'sphere_'))} of {count} answered"
    )
    got = _answers_for(answers, "sphere_")
    assert sorted(m.object_id for m in got) == sorted(f"sphere_{i}" for i in range(count))
    assert all(m.status.success for m in got)
    assert process.poll() is None


@pytest.mark.parametrize("lone_segmentation", [{"node.queue_limit": 3}], indirect=True)
def test_overload_is_answered_with_a_status_not_dropped(lone_segmentation, test_node):
    publisher, answers, _ = lone_segmentation
    count = 40
    for index in range(count):
        publisher.publish(convert.mesh_to_msg(small_sphere(index), stamped(900)))
    assert spin_until(test_node, lambda: len(_answers_for(answers, "sphere_")) >= count, timeout=120)
    spin_until(test_node, lambda: False, timeout=0.5)
    got = _answers_for(answers, "sphere_")
    assert len(got) == count, "each input gets exactly one answer"
    codes = [m.status.code for m in got]
    assert set(codes) <= {StatusMsg.OK, StatusMsg.OVERLOADED}
    assert codes.count(StatusMsg.OK) >= 3 and codes.count(StatusMsg.OVERLOADED) >= 1
    overloaded = next(m for m in got if m.status.code == StatusMsg.OVERLOADED)
    assert "queue_limit" in overloaded.status.message and overloaded.status.stage == "segmentation"


def test_a_duplicate_delivery_is_answered_once(lone_segmentation, test_node):
    """The same message twice (as from a second suite) is answered once; the same object
    with a new stamp is a new input and is answered again."""
    publisher, answers, _ = lone_segmentation
    message = convert.mesh_to_msg(small_sphere(0), stamped(1000))
    publisher.publish(message)
    publisher.publish(message)
    restamped = convert.mesh_to_msg(small_sphere(0), stamped(1001))
    publisher.publish(restamped)
    assert spin_until(test_node, lambda: len(_answers_for(answers, "sphere_0")) >= 2, timeout=60)
    spin_until(test_node, lambda: False, timeout=2.0)
    stamps = sorted(m.header.stamp.sec for m in _answers_for(answers, "sphere_0"))
    assert stamps == [1000, 1001]


@pytest.mark.parametrize("lone_segmentation", [{"node.time_limit": 0.01}], indirect=True)
def test_a_stage_past_its_time_limit_answers_timeout_and_takes_the_next(lone_segmentation, test_node):
    publisher, answers, process = lone_segmentation
    mug = make_object("mug", seed=5, target_vertices=10 * TEST_VERTICES).mesh  # ~0.1 s to segment
    for index in range(2):
        publisher.publish(convert.mesh_to_msg(mug, stamped(1100 + index)))
    assert spin_until(test_node, lambda: len(_answers_for(answers, "mug_5")) >= 2, timeout=60)
    for msg in _answers_for(answers, "mug_5"):
        assert msg.status.code == StatusMsg.TIMEOUT and msg.status.stage == "segmentation"
        assert "time budget" in msg.status.message
    assert process.poll() is None


@pytest.mark.parametrize("lone_segmentation", [{"node.duplicate_seconds": 1.0}], indirect=True)
def test_the_same_input_sent_again_later_is_answered_again(lone_segmentation, test_node):
    """A bag replayed a second time is a new request, not a duplicate delivery."""
    publisher, answers, _ = lone_segmentation
    message = convert.mesh_to_msg(small_sphere(1), stamped(1200))
    publisher.publish(message)
    assert spin_until(test_node, lambda: len(_answers_for(answers, "sphere_1")) >= 1, timeout=60)
    spin_until(test_node, lambda: False, timeout=1.5)
    publisher.publish(message)
    assert spin_until(test_node, lambda: len(_answers_for(answers, "sphere_1")) >= 2, timeout=60)
