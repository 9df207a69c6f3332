"""Hand grasps through every ROS entry point: the service's hand_name, object_pose and
frame rule, the grasp node's ranked list on `gbc/grasps`, and a bad hand answered while
the node keeps running."""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common import model  # noqa: E402
from gbc_interfaces.msg import Grasp as GraspMsg  # noqa: E402
from gbc_interfaces.msg import GraspList as GraspListMsg  # noqa: E402
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg  # noqa: E402
from gbc_interfaces.msg import Status as StatusMsg  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_ros.stage_node import PIPELINE_QOS  # noqa: E402
from gbc_tools.client import GraspClient, GraspRequest, build_request  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TEST_VERTICES = 900
FRAME = "table"


def stamped(seconds: int, frame: str = FRAME) -> Header:
    header = Header(frame_id=frame)
    header.stamp.sec = seconds
    return header


@pytest.fixture(scope="module")
def client(suite, test_node) -> GraspClient:
    client = GraspClient(test_node)
    assert client.wait(60.0)
    return client


@pytest.fixture(scope="module")
def mug() -> model.ObjectMesh:
    return make_object("mug", seed=8, target_vertices=TEST_VERTICES).mesh


def ask(client: GraspClient, request) -> object:
    response = client.response(request, timeout=120.0)
    assert response is not None, "no answer from the service"
    return response


def test_service_ranks_franka_hand_grasps_in_the_request_frame(client, mug):
    from gbc_hands import load_hand_spec, resolve_hand

    request = build_request(GraspRequest(hand_name="franka_hand"), mug, header=stamped(800))
    response = ask(client, request)
    # If this fails with HAND_* or NO_FORCE_CLOSURE, it is the hand search on this mug, not
    # the plumbing: every check below it is the interface.
    assert response.status.success, f"{response.status.code}: {response.status.message}"
    grasps = response.grasps
    assert len(grasps) >= 1
    qualities = [g.grasp_quality for g in grasps]
    assert qualities == sorted(qualities, reverse=True)
    joints = list(load_hand_spec(resolve_hand("franka_hand")).actuated_joints)
    for rank, grasp in enumerate(grasps):
        assert grasp.hand_name == "franka_hand" and grasp.id == f"{mug.object_id}/{rank}"
        assert grasp.grasp_pose.header.frame_id == FRAME and grasp.header.frame_id == FRAME
        assert grasp.pre_grasp_approach.direction.header.frame_id == FRAME
        for posture in (grasp.pre_grasp_posture, grasp.grasp_posture):
            assert list(posture.joint_names) == joints and len(posture.points) == 1
            assert len(posture.points[0].positions) == len(joints)
        assert grasp.max_contact_force > 0 and grasp.force_closure
    # validate: the same list simulated and re-ranked by held share (grasp_quality in [0, 1]).
    request.validate, request.validation_budget = True, 0.5
    validated = ask(client, request)
    assert validated.status.success, f"{validated.status.code}: {validated.status.message}"
    assert "grasps in the budget" in validated.status.message
    shares = [g.grasp_quality for g in validated.grasps]
    assert shares and all(0.0 <= s <= 1.0 for s in shares) and shares == sorted(shares, reverse=True)
    assert [g.id for g in validated.grasps] == [f"{mug.object_id}/{r}" for r in range(len(shares))]
    assert "validation" in {t.stage for t in validated.status.timings}
    request.hand_name = "none"
    refused = ask(client, request)
    assert refused.status.code == StatusMsg.INVALID_PARAMETER and refused.status.stage == "validation"


def test_bad_hand_name_is_invalid_parameter_and_the_next_request_is_served(client, mug, suite):
    request = build_request(GraspRequest(hand_name="no_such_hand"), mug, header=stamped(801))
    response = ask(client, request)
    assert response.status.code == StatusMsg.INVALID_PARAMETER
    assert "unknown hand 'no_such_hand'" in response.status.message
    assert "franka_hand" in response.status.message and response.grasps == []
    served = ask(client, build_request(GraspRequest(fingers=3), mug, header=stamped(802)))
    assert served.status.success, served.status.message
    assert served.grasps[0].hand_name == "none"
    assert suite.processes["plan_grasp_service"].poll() is None


def test_empty_frame_id_is_refused(client, mug):
    for request in (
        build_request(GraspRequest(), mug, header=Header()),
        build_request(GraspRequest(), None, mug.vertices, None, Header()),
    ):
        response = ask(client, request)
        assert response.status.code == StatusMsg.INVALID_INPUT
        assert "frame_id is empty: every pose of the answer is in the input's frame" in (
            response.status.message
        )


def test_object_pose_places_the_mesh_and_moves_the_answer_with_it(client, mug):
    offset = np.array([0.4, -0.25, 0.1])
    plain = ask(client, build_request(GraspRequest(fingers=3), mug, header=stamped(803)))
    request = build_request(GraspRequest(fingers=3), mug, header=stamped(804))
    p = request.object_pose.position
    p.x, p.y, p.z = offset
    request.object_pose.orientation.w = 2.0  # not unit: normalised
    moved = ask(client, request)
    assert plain.status.success and moved.status.success, (plain.status.message, moved.status.message)
    assert moved.grasp.handle_part == plain.grasp.handle_part
    for a, b in zip(moved.grasp.contacts, plain.grasp.contacts, strict=True):
        assert a.face == b.face
        np.testing.assert_allclose(
            [a.position.x, a.position.y, a.position.z],
            np.array([b.position.x, b.position.y, b.position.z]) + offset, atol=1e-6,
        )
    vertices = np.frombuffer(moved.segmented_object.mesh.vertices, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(vertices, mug.vertices + offset, atol=1e-6)
    bad = build_request(GraspRequest(fingers=3), mug, header=stamped(805))
    bad.object_pose.orientation.x = float("nan")
    assert ask(client, bad).status.code == StatusMsg.INVALID_INPUT


def test_grasp_node_publishes_the_ranked_list_for_every_input(suite, test_node, mug):
    mesh_pub = test_node.create_publisher(ObjectMeshMsg, "gbc/mesh", PIPELINE_QOS)
    lists = Collector(test_node, GraspListMsg, "gbc/grasps")
    best = Collector(test_node, GraspMsg, "gbc/grasp")
    wait_for_link(test_node, mesh_pub, lists, probe_mesh, timeout=60)
    mesh_pub.publish(convert.mesh_to_msg(mug, stamped(810)))
    mesh_pub.publish(ObjectMeshMsg(header=stamped(811), object_id="empty"))

    def ours(collector: Collector) -> dict:
        return {m.object_id: m for m in collector.objects() if m.header.stamp.sec in (810, 811)}

    assert spin_until(test_node, lambda: len(ours(lists)) == 2 and len(ours(best)) == 2, timeout=120)
    ranked, single = ours(lists)[mug.object_id], ours(best)[mug.object_id]
    assert ranked.status.success and len(ranked.grasps) >= 1 and ranked.header.frame_id == FRAME
    assert ranked.grasps[0].id == single.id and ranked.grasps[0].contacts == single.contacts
    assert {t.stage for t in single.status.timings} >= {"segmentation", "grasp"}
    failed = ours(lists)["empty"]
    assert failed.grasps == [] and failed.status.code == StatusMsg.INVALID_INPUT
    assert ours(best)["empty"].status.code == StatusMsg.INVALID_INPUT


def set_parameter(node, target: str, name: str, value: str):
    client = node.create_client(SetParameters, f"/{target}/set_parameters")
    try:
        assert client.wait_for_service(timeout_sec=30.0)
        parameter = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                               string_value=value))
        future = client.call_async(SetParameters.Request(parameters=[parameter]))
        assert spin_until(node, future.done, timeout=30.0)
        return future.result().results[0]
    finally:
        node.destroy_client(client)


def test_setting_an_unknown_hand_is_refused_naming_the_known_hands(suite, test_node, client, mug):
    for target in ("grasp", "plan_grasp_service"):
        result = set_parameter(test_node, target, "grasp.hand", "no_such_hand")
        assert not result.successful and "unknown hand 'no_such_hand'" in result.reason, target
        assert "franka_hand" in result.reason
    # The refused value was not taken: the default hand is still the point-contact one.
    served = ask(client, build_request(GraspRequest(fingers=3), mug, header=stamped(806)))
    assert served.status.success and served.grasp.hand_name == "none", served.status.message


def handled_tetrahedron(seconds: int) -> SegmentedObjectMsg:
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64) * 0.05
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    mesh = model.ObjectMesh(vertices, faces, f"tet_{seconds}")
    segmented = model.SegmentedObject(mesh, np.zeros(4, dtype=np.int64), [model.Part(0, 4, 0.004)], 0)
    return convert.segmented_to_msg(segmented, stamped(seconds), model.Status())


def segmented_probe(attempt: int) -> SegmentedObjectMsg:
    return SegmentedObjectMsg(object_id=f"__probe_{attempt}")  # an empty mesh: answered at once


def answered(answers: Collector, seconds: int) -> bool:
    return any(m.header.stamp.sec == seconds for m in answers.objects())


def lone_grasp_node(prefix: str, hand: str, *parameters: str):
    """A grasp node process of its own, its topics moved under `prefix/`."""
    args = ["grasp", "--ros-args", "-r", f"__node:=grasp_{prefix}", "-p", f"grasp.hand:={hand}"]
    for parameter in parameters:
        args += ["-p", parameter]
    for topic in ("handled", "grasp", "grasps", "grasp/markers"):
        args += ["-r", f"gbc/{topic}:={prefix}/{topic}"]
    return start_process("gbc_tools.nodes", args)


def test_a_grasp_node_started_with_an_unknown_hand_answers_each_input_and_keeps_running(test_node):
    process = lone_grasp_node("bad_hand", "no_such_hand")
    try:
        publisher = test_node.create_publisher(SegmentedObjectMsg, "bad_hand/handled", PIPELINE_QOS)
        answers = Collector(test_node, GraspListMsg, "bad_hand/grasps")
        wait_for_link(test_node, publisher, answers, segmented_probe, timeout=60)
        for seconds in (820, 821):  # the second proves the node is still there
            publisher.publish(handled_tetrahedron(seconds))
            assert spin_until(test_node, lambda s=seconds: answered(answers, s), timeout=60)
            answer = answers.objects()[-1]
            assert answer.object_id == f"tet_{seconds}" and answer.grasps == []
            assert answer.status.code == StatusMsg.INVALID_PARAMETER
            assert "unknown hand 'no_such_hand'" in answer.status.message
        assert process.poll() is None
    finally:
        assert stop_process(process) == 0


def handled_mug(seconds: int) -> SegmentedObjectMsg:
    labelled = make_object("mug", seed=8, target_vertices=TEST_VERTICES)
    labelled.mesh.object_id = f"mug_{seconds}"
    handle = labelled.handle_labels[0]
    parts = [model.Part(int(label), int((labelled.face_part == label).sum()), 0.01)
             for label in np.unique(labelled.face_part)]
    segmented = model.SegmentedObject(labelled.mesh, labelled.face_part, parts, handle)
    return convert.segmented_to_msg(segmented, stamped(seconds), model.Status())


def test_a_franka_grasp_node_draws_the_hand_at_its_grasp_and_pre_grasp(test_node):
    from visualization_msgs.msg import MarkerArray

    # Validating too: the published list is re-ranked by simulated held share.
    process = lone_grasp_node("franka", "franka_hand", "validation.enabled:=true", "validation.budget:=0.5")
    try:
        publisher = test_node.create_publisher(SegmentedObjectMsg, "franka/handled", PIPELINE_QOS)
        answers = Collector(test_node, GraspListMsg, "franka/grasps")
        drawn = Collector(test_node, MarkerArray, "franka/grasp/markers")
        wait_for_link(test_node, publisher, answers, segmented_probe, timeout=60)
        publisher.publish(handled_mug(830))
        assert spin_until(test_node, lambda: answered(answers, 830), timeout=60)
        answer = next(m for m in answers.objects() if m.header.stamp.sec == 830)
        assert answer.status.success, answer.status.message
        assert answer.grasps[0].hand_name == "franka_hand"
        shares = [g.grasp_quality for g in answer.grasps]
        assert all(0.0 <= s <= 1.0 for s in shares) and shares == sorted(shares, reverse=True)
        assert "grasps in the budget" in answer.status.message
        assert spin_until(test_node, lambda: any(
            m.header.stamp.sec == 830 for a in drawn.messages for m in a.markers), timeout=30)
        spaces = {m.ns for a in drawn.messages for m in a.markers if m.header.stamp.sec == 830}
        assert {"hand", "pre_grasp"} <= spaces
    finally:
        assert stop_process(process) == 0
