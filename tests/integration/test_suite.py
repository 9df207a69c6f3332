"""The node suite end to end, every node its own process, on this run's ROS domain:
mesh in -> grasp out, cloud in -> grasp out, the service under concurrent clients and
against the topic pipeline, bad messages answered with failures, a killed stage restarted.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from sensor_msgs.msg import PointCloud2  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common.geometry import sample_surface  # noqa: E402
from gbc_interfaces.msg import Grasp as GraspMsg  # noqa: E402
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_interfaces.msg import Status as StatusMsg  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_ros.pointcloud import arrays_to_cloud  # noqa: E402
from gbc_ros.stage_node import PIPELINE_QOS  # noqa: E402
from gbc_tools.client import GraspClient, GraspRequest, build_request  # noqa: E402
from gbc_tools.processes import stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, is_probe, probe_mesh, spin_until, wait_for_link  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

MESH_OBJECTS = ["mug", "hammer", "bottle", "knife", "saucepan"]
CLOUD_OBJECTS = ["mug", "hammer", "bottle", "spoon", "screwdriver"]
TIMEOUT = 240.0
# Small meshes keep the suite tests quick on two cores; the benchmarks use the paper's sizes.
TEST_VERTICES = 900


def stamped(seconds: int, frame: str = "world") -> Header:
    header = Header(frame_id=frame)
    header.stamp.sec = seconds
    return header


@pytest.fixture(scope="module")
def pipeline(suite, test_node):
    mesh_pub = test_node.create_publisher(ObjectMeshMsg, "gbc/mesh", PIPELINE_QOS)
    cloud_pub = test_node.create_publisher(PointCloud2, "gbc/cloud", PIPELINE_QOS)
    grasps = Collector(test_node, GraspMsg, "gbc/grasp")
    # Publish only once every hop is matched, back to our collector: earlier messages would be lost.
    wait_for_link(test_node, mesh_pub, grasps, probe_mesh, timeout=60)
    assert spin_until(test_node, lambda: cloud_pub.get_subscription_count() > 0, timeout=60)
    return mesh_pub, cloud_pub, grasps


def send_and_collect(node, publisher, messages, grasps, expected: int) -> list:
    before = len(grasps.messages)
    for message in messages:
        publisher.publish(message)

    def answers() -> list:
        return [m for m in grasps.messages[before:] if not is_probe(m)]

    assert spin_until(node, lambda: len(answers()) >= expected, timeout=TIMEOUT), (
        f"only {len(answers())} of {expected} grasps arrived"
    )
    spin_until(node, lambda: False, timeout=0.5)  # nothing more may come
    return answers()


def test_mesh_in_grasp_out_one_output_per_input(pipeline, test_node):
    mesh_pub, _, grasps = pipeline
    sent = {}
    for index, name in enumerate(MESH_OBJECTS):
        labelled = make_object(name, seed=1, target_vertices=TEST_VERTICES)
        sent[labelled.mesh.object_id] = index + 1
        mesh_pub.publish(convert.mesh_to_msg(labelled.mesh, stamped(index + 1)))
    got = send_and_collect(test_node, mesh_pub, [], grasps, len(sent))
    assert sorted(m.object_id for m in got) == sorted(sent), "exactly one grasp per input mesh"
    for msg in got:
        assert msg.header.stamp.sec == sent[msg.object_id] and msg.header.frame_id == "world"
        assert msg.status.success, f"{msg.object_id}: {msg.status.message}"
        assert msg.force_closure and msg.epsilon > 0 and len(msg.contacts) == 4
        stages = {t.stage for t in msg.status.timings}
        assert {"segmentation", "superquadric", "handle", "grasp"} <= stages


def test_cloud_in_grasp_out(pipeline, test_node):
    _, cloud_pub, grasps = pipeline
    clouds = []
    rng = np.random.default_rng(5)
    for index, name in enumerate(CLOUD_OBJECTS):
        labelled = make_object(name, seed=2, target_vertices=TEST_VERTICES)
        samples = sample_surface(labelled.mesh, 6000, seed=index)
        noise = 0.005 * labelled.mesh.bounding_box_diagonal() * rng.normal(size=samples.points.shape)
        clouds.append(arrays_to_cloud(samples.points + noise, None, stamped(100 + index, "scanner")))
    got = send_and_collect(test_node, cloud_pub, clouds, grasps, len(clouds))
    assert sorted(m.header.stamp.sec for m in got) == [100 + i for i in range(len(clouds))]
    for msg in got:
        assert msg.object_id.startswith("cloud_") and msg.header.frame_id == "scanner"
        assert msg.status.success, f"{msg.object_id}: {msg.status.message}"
        assert msg.force_closure


def test_bad_messages_get_failure_statuses_and_nodes_stay_up(pipeline, test_node, suite):
    mesh_pub, cloud_pub, grasps = pipeline
    empty = ObjectMeshMsg(header=stamped(200), object_id="empty")
    nan_mesh = convert.mesh_to_msg(
        make_object("mug", seed=3, target_vertices=TEST_VERTICES).mesh, stamped(201)
    )
    nan_mesh.object_id = "nan_mesh"
    nan_mesh.vertices[4] = math.nan
    bad_index = ObjectMeshMsg(
        header=stamped(202), object_id="bad_index", vertices=[0.0] * 9, triangles=[0, 1, 7]
    )
    got = send_and_collect(test_node, mesh_pub, [empty, nan_mesh, bad_index], grasps, 3)
    by_id = {m.object_id: m for m in got}
    assert set(by_id) == {"empty", "nan_mesh", "bad_index"}
    for msg in got:
        # The first failure arrives unchanged: its own code, the stage that raised it.
        assert not msg.status.success and msg.status.code == StatusMsg.INVALID_INPUT
        assert msg.status.stage == "segmentation" and "upstream" not in msg.status.message
    assert "no vertices" in by_id["empty"].status.message
    assert "NaN" in by_id["nan_mesh"].status.message
    assert "indices" in by_id["bad_index"].status.message
    nan_cloud = arrays_to_cloud(np.full((50, 3), np.nan), None, stamped(203, "scanner"))
    got = send_and_collect(test_node, cloud_pub, [nan_cloud], grasps, 1)
    assert not got[0].status.success and got[0].status.code != StatusMsg.OK
    assert all(p.poll() is None for p in suite.processes.values()), "a node died on bad input"
    assert sum(suite.restarts.values()) == 0
    good = convert.mesh_to_msg(
        make_object("hammer", seed=4, target_vertices=TEST_VERTICES).mesh, stamped(204)
    )
    assert send_and_collect(test_node, mesh_pub, [good], grasps, 1)[0].status.success


def test_service_concurrent_clients_match_topic_pipeline(pipeline, test_node, suite):
    mesh_pub, _, grasps = pipeline
    meshes = [
        make_object(name, seed=7, target_vertices=TEST_VERTICES).mesh for name in ("mug", "knife", "bottle")
    ]
    topic = {
        m.object_id: m
        for m in send_and_collect(
            test_node,
            mesh_pub,
            [convert.mesh_to_msg(mesh, stamped(300)) for mesh in meshes],
            grasps,
            len(meshes),
        )
    }
    results: dict[str, object] = {}

    def call(mesh) -> None:
        node = rclpy.create_node(f"gbc_client_{mesh.object_id}")
        try:
            client = GraspClient(node)
            assert client.wait(60.0)
            results[mesh.object_id] = client.call(
                build_request(GraspRequest(seed=0), mesh, header=stamped(301)), 120
            )
        finally:
            node.destroy_node()

    threads = [threading.Thread(target=call, args=(mesh,)) for mesh in meshes]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=200)
    assert set(results) == {m.object_id for m in meshes}
    for object_id, result in results.items():
        assert result.status.success, f"{object_id}: {result.status.message}"
        via_topic = convert.grasp_from_msg(topic[object_id])
        assert result.grasp.handle_part == via_topic.handle_part
        assert result.grasp.epsilon == pytest.approx(via_topic.epsilon, rel=1e-9)
        for a, b in zip(result.grasp.contacts, via_topic.contacts, strict=True):
            np.testing.assert_allclose(a.position, b.position, atol=1e-12)
            assert a.face == b.face


def test_service_rejects_bad_requests_and_keeps_serving(suite, test_node):
    client = GraspClient(test_node)
    assert client.wait(60.0)
    empty = build_request(GraspRequest(), None, np.zeros((0, 3)), None, stamped(400))
    result = client.call(empty, 60)
    assert not result.status.success and "neither mesh" in result.status.message
    mesh = make_object("mug", seed=8, target_vertices=TEST_VERTICES).mesh
    result = client.call(build_request(GraspRequest(fingers=2), mesh, header=stamped(401)), 60)
    assert not result.status.success and "fingers" in result.status.message
    assert client.call(build_request(GraspRequest(fingers=3), mesh, header=stamped(402)), 120).status.success
    hurried = client.call(build_request(GraspRequest(time_budget=1e-3), mesh, header=stamped(403)), 60)
    assert not hurried.status.success
    assert hurried.status.code in (StatusMsg.TIMEOUT, StatusMsg.NO_FORCE_CLOSURE), hurried.status.message


def test_gbc_call_and_bag_record_play_through_the_running_suite(suite, test_node, tmp_path):
    """`gbc call MESH --json` answers from the service; `gbc bag record` captures what
    `gbc bag play` feeds into the pipeline."""
    import json

    from gbc_common.meshio import save_mesh

    mesh = make_object("hammer", seed=13, target_vertices=TEST_VERTICES).mesh
    path = save_mesh(mesh, tmp_path / "hammer.stl")
    gbc = [sys.executable, "-m", "gbc_tools.cli"]
    call = subprocess.run([*gbc, "call", str(path), "--json"], capture_output=True, text=True, timeout=300)
    assert call.returncode == 0, call.stderr
    answer = json.loads(call.stdout)
    assert answer["success"] and answer["force_closure"] and len(answer["contacts"]) == 4
    # The same through the planning action: the same grasp, and a progress line per stage.
    acted = subprocess.run([*gbc, "call", str(path), "--json", "--action"], capture_output=True, text=True,
                           timeout=300)
    assert acted.returncode == 0, acted.stderr
    assert json.loads(acted.stdout)["contacts"] == answer["contacts"]
    lines = [line for line in acted.stderr.splitlines() if line.startswith("[gbc call] ")]
    stages = [line.split()[2] for line in lines]
    # A line as each stage starts, then the grasp stage's ranked grasps (the last feedback).
    assert stages == ["segmentation", "superquadric", "handle", "grasp", "grasp"], acted.stderr
    assert "1 grasp(s) so far" in lines[-1], acted.stderr

    source = tmp_path / "source_bag"
    from rclpy.serialization import serialize_message

    from gbc_tools.bag import BagWriter, read_bag

    with BagWriter(source) as writer:
        for index in range(2):
            msg = convert.mesh_to_msg(
                make_object("spoon", seed=20 + index, target_vertices=TEST_VERTICES).mesh
            )
            writer.write("gbc/mesh", "gbc_interfaces/msg/ObjectMesh", serialize_message(msg), index * 10**8)
    recorded = tmp_path / "recorded_bag"
    recorder = subprocess.Popen(
        [*gbc, "bag", "record", str(recorded), "--topics", "gbc/mesh", "gbc/grasp", "--duration", "25"],
        stderr=subprocess.PIPE,
        text=True,
    )
    for _ in range(50):  # until the recorder says its subscriptions exist
        if "recording" in recorder.stderr.readline():
            break
    spin_until(test_node, lambda: False, timeout=2.0)  # discovery
    play = subprocess.run(
        [*gbc, "bag", "play", str(source), "--fast", "--wait-for", "3"],  # segmentation, watchdog, recorder
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert play.returncode == 0, play.stderr
    recorder.wait(timeout=120)
    assert recorder.returncode == 0, recorder.stderr.read()
    messages = [m for m in read_bag(recorded) if not m.decode().object_id.startswith("__probe")]
    by_topic = {}
    for message in messages:
        by_topic.setdefault(message.topic, []).append(message.decode().object_id)
    assert sorted(by_topic["gbc/mesh"]) == ["spoon_20", "spoon_21"]
    assert sorted(by_topic["gbc/grasp"]) == ["spoon_20", "spoon_21"]
    # Each channel holds the QoS its publishers offered on the live graph.
    from rosbags.rosbag2 import Reader

    with Reader(recorded) as reader:
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    # As the graph reports them (DDS discovery carries no history or depth, as for ros2 bag).
    for topic in ("/gbc/mesh", "/gbc/grasp"):
        assert any(q.reliability.name == "RELIABLE" and q.durability.name == "VOLATILE"
                   for q in offered[topic]), offered[topic]


def test_killed_stage_restarts_and_pipeline_resumes(pipeline, test_node, suite):
    mesh_pub, _, grasps = pipeline
    victim = suite.processes["superquadric"]
    os.killpg(victim.pid, signal.SIGKILL)
    victim.wait()
    assert spin_until(test_node, lambda: (suite.poll(), suite.restarts["superquadric"] == 1)[1], timeout=10)
    # Objects published before the new process has matched its subscription are lost to
    # it (volatile QoS, like any ROS node restart): the watchdog answers those NODE_DIED.
    # Send until one is planned again; every object sent gets exactly one answer.
    sent: list[str] = []

    def answers(object_id: str) -> list:
        return [m for m in grasps.messages if m.object_id == object_id]

    for attempt in range(12):
        mesh = make_object("bottle", seed=10 + attempt, target_vertices=TEST_VERTICES).mesh
        sent.append(mesh.object_id)
        mesh_pub.publish(convert.mesh_to_msg(mesh, stamped(500 + attempt)))
        if spin_until(test_node, lambda: any(m.status.success for i in sent for m in answers(i)), timeout=6):
            break
    assert any(m.status.success for i in sent for m in answers(i)), \
        "the pipeline did not resume after the superquadric node was restarted"
    spin_until(test_node, lambda: all(answers(i) for i in sent), timeout=15)
    for object_id in sent:
        got = answers(object_id)
        assert len(got) == 1, f"{object_id}: {len(got)} answers"
        assert got[0].status.success or got[0].status.code == got[0].status.NODE_DIED, got[0].status.message
    assert suite.processes["superquadric"].poll() is None


def test_rviz_markers_show_parts_superquadrics_and_contacts(pipeline, test_node):
    from visualization_msgs.msg import Marker, MarkerArray

    mesh_pub, _, grasps = pipeline
    topics = ("gbc/markers", "gbc/superquadric/markers", "gbc/grasp/markers")
    arrays = {topic: Collector(test_node, MarkerArray, topic) for topic in topics}
    assert spin_until(test_node, lambda: all(test_node.count_publishers(t) for t in topics), timeout=30)
    mesh = make_object("mug", seed=12, target_vertices=TEST_VERTICES).mesh
    # Nodes publish markers only to matched subscribers, and a node may not have matched
    # ours yet: resend until every marker topic has answered for one of our stamps (markers
    # of an earlier test's object may still arrive).
    stamps: set[int] = set()

    def ours(topic: str) -> list:
        return [a for a in arrays[topic].messages if any(m.header.stamp.sec in stamps for m in a.markers)]

    for attempt in range(6):
        stamps.add(600 + attempt)
        message = convert.mesh_to_msg(mesh, stamped(600 + attempt))
        got = send_and_collect(test_node, mesh_pub, [message], grasps, 1)
        assert got[0].status.success
        if spin_until(test_node, lambda: all(ours(t) for t in topics), timeout=5):
            break
    assert all(ours(t) for t in topics), [t for t in topics if not ours(t)]
    combined = ours("gbc/markers")[-1].markers
    assert combined[0].action == Marker.DELETEALL
    namespaces = {m.ns for m in combined[1:]}
    assert {"parts", "superquadrics", "contacts", "contacts_cones"} <= namespaces
    parts = next(m for m in combined if m.ns == "parts")
    assert len(parts.points) == 3 * mesh.face_count and len(parts.colors) == len(parts.points)
    contacts = next(m for m in combined if m.ns == "contacts")
    assert len(contacts.points) == 4
    assert {m.ns for m in ours("gbc/superquadric/markers")[-1].markers[1:]} == {"superquadrics"}


def test_suite_command_stops_cleanly_on_sigterm():
    # Its own ROS domain, so this second suite never sees the session's objects.
    env = {**os.environ, "ROS_DOMAIN_ID": str((int(os.environ["ROS_DOMAIN_ID"]) + 50) % 230)}
    process = subprocess.Popen(
        [sys.executable, "-m", "gbc_tools.suite", "--nodes", "segmentation", "handle"],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    assert "started segmentation, handle" in process.stderr.readline()
    time.sleep(3.0)  # the nodes are importing and spinning
    assert stop_process(process, timeout=30) == 0
    assert "stopped (segmentation=0, handle=0)" in process.stderr.read()
