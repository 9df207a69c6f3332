"""Round trips of every message through rclpy.serialization and the conversion layer."""

from __future__ import annotations

import math

import numpy as np
import pytest

rclpy_serialization = pytest.importorskip("rclpy.serialization")
msgs = pytest.importorskip("gbc_interfaces.msg")

from std_msgs.msg import Header  # noqa: E402

from gbc_common import model  # noqa: E402
from gbc_common.errors import ErrorCode, GbcError  # noqa: E402
from gbc_interfaces.srv import PlanGrasp  # noqa: E402
from gbc_ros import convert  # noqa: E402

serialize = rclpy_serialization.serialize_message
deserialize = rclpy_serialization.deserialize_message


def tetrahedron(object_id: str = "tet") -> model.ObjectMesh:
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64) * 0.05
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return model.ObjectMesh(vertices, faces, object_id=object_id, frame_id="world")


def sample_segmented() -> model.SegmentedObject:
    sq = model.Superquadric(
        a1=0.02,
        a2=0.01,
        a3=0.05,
        e1=0.3,
        e2=1.0,
        kx=0.1,
        ky=-0.2,
        bend=0.4,
        position=[0.1, 0.2, 0.3],
        orientation=[0, 0, math.sin(0.3), math.cos(0.3)],
        model_class=model.ModelClass.BENT_CYLINDER,
        residual=0.001,
        degenerate=False,
    )
    parts = [model.Part(0, 2, 0.002, sq, 0.9), model.Part(1, 2, 0.001, None, 0.1)]
    return model.SegmentedObject(tetrahedron(), np.array([0, 0, 1, 1]), parts, handle_part=0)


def sample_grasp() -> model.Grasp:
    # The last contact on a completed hidden side (not seen): the flag must survive the wire.
    contacts = [model.Contact([0.01 * i, 0, 0], [0, 0, 1], finger=i, face=i, seen=i < 3) for i in range(4)]
    return model.Grasp(
        contacts=contacts,
        friction_coefficient=0.5,
        cone_edges=8,
        force_closure=True,
        basis_quality=0.02,
        epsilon=0.1,
        grasp_quality=0.1,
        handle_part=0,
        object_id="tet",
        hand_name="franka_hand",
        id="tet/0",
        grasp_pose=model.Pose([0, 0, 0.1], [0, 0, math.sin(0.2), math.cos(0.2)]),
        pre_grasp_posture=model.Posture(["j1", "j2"], [0.04, 0.04]),
        grasp_posture=model.Posture(["j1", "j2"], [0.01, 0.02]),
        pre_grasp_approach=model.GripperTranslation([0, 0, -1], 0.1, 0.05),
        post_grasp_retreat=model.GripperTranslation([0, 0, 1], 0.12, 0.06),
        max_contact_force=35.5,
        contact_model="soft",
    )


def roundtrip(msg):
    return deserialize(serialize(msg), type(msg))


def test_mesh_roundtrip_is_exact_in_float32():
    mesh = tetrahedron()
    back = convert.mesh_from_msg(roundtrip(convert.mesh_to_msg(mesh)))
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.vertices, mesh.vertices.astype(np.float32).astype(np.float64))
    assert back.object_id == "tet" and back.frame_id == "world"


def test_a_seen_sides_viewpoint_travels_with_its_mesh():
    seen = tetrahedron()
    seen.viewpoint = np.array([0.1, -0.2, 0.3])
    msg = roundtrip(convert.mesh_to_msg(seen))
    assert msg.one_view and (msg.viewpoint.x, msg.viewpoint.y, msg.viewpoint.z) == (0.1, -0.2, 0.3)
    np.testing.assert_array_equal(convert.mesh_from_msg(msg).viewpoint, seen.viewpoint)
    whole = roundtrip(convert.mesh_to_msg(tetrahedron()))
    assert not whole.one_view and convert.mesh_from_msg(whole).viewpoint is None


def test_a_hidden_side_travels_with_its_segmented_object():
    from gbc_common.model import HiddenSide

    seen = tetrahedron()
    segmented = model.SegmentedObject(seen, np.zeros(seen.face_count, dtype=np.int64),
                                      [model.Part(0, seen.face_count, 1.0)])
    segmented.hidden_side = HiddenSide(seen.vertices + 1.0, seen.faces[:2], [0, 0], refuted_parts=[3])
    header = Header(frame_id="camera")
    back = convert.segmented_from_msg(roundtrip(convert.segmented_to_msg(segmented, header, model.Status())))
    np.testing.assert_array_equal(back.hidden_side.faces, seen.faces[:2])
    np.testing.assert_allclose(back.hidden_side.vertices, seen.vertices + 1.0, rtol=1e-7)
    assert back.hidden_side.face_labels.tolist() == [0, 0] and back.hidden_side.refuted_parts == [3]
    assert back.completed().mesh.face_count == seen.face_count + 2
    segmented.hidden_side = None
    plain = convert.segmented_to_msg(segmented, header, model.Status())
    assert not plain.has_hidden_side and convert.segmented_from_msg(plain).hidden_side is None


def test_shape_msgs_mesh_roundtrip():
    mesh = tetrahedron()
    shape = roundtrip(convert.mesh_to_shape_msg(mesh))
    back = convert.mesh_from_shape_msg(shape, object_id="tet")
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.vertices, mesh.vertices)


def test_segmented_object_roundtrip_keeps_parts_superquadric_and_handle():
    segmented = sample_segmented()
    header = Header(frame_id="world")
    header.stamp.sec = 42
    status = model.Status(timings={"segmentation": 0.01, "superquadric": 0.02})
    msg = roundtrip(convert.segmented_to_msg(segmented, header, status))
    assert msg.header.stamp.sec == 42 and msg.object_id == "tet"
    back = convert.segmented_from_msg(msg)
    np.testing.assert_array_equal(back.face_labels, segmented.face_labels)
    assert back.handle_part == 0
    sq, ref = back.parts[0].superquadric, segmented.parts[0].superquadric
    np.testing.assert_allclose(sq.shape_parameters(), ref.shape_parameters())
    np.testing.assert_allclose(sq.orientation, ref.orientation)
    assert sq.model_class is model.ModelClass.BENT_CYLINDER
    assert back.parts[1].superquadric is None
    assert back.parts[0].handle_score == pytest.approx(0.9)
    assert convert.status_from_msg(msg.status).timings == status.timings


def assert_same_grasp(back: model.Grasp, grasp: model.Grasp) -> None:
    assert len(back.contacts) == len(grasp.contacts)
    for a, b in zip(back.contacts, grasp.contacts, strict=True):
        np.testing.assert_allclose(a.position, b.position)
        np.testing.assert_allclose(a.normal, b.normal)
        assert (a.finger, a.face, a.seen) == (b.finger, b.face, b.seen)
    for name in ("friction_coefficient", "basis_quality", "epsilon", "grasp_quality"):
        assert getattr(back, name) == pytest.approx(getattr(grasp, name)), name
    for name in ("cone_edges", "force_closure", "handle_part", "object_id", "hand_name", "id",
                 "contact_model", "pre_grasp_posture", "grasp_posture"):
        assert getattr(back, name) == getattr(grasp, name), name
    np.testing.assert_allclose(back.grasp_pose.position, grasp.grasp_pose.position)
    np.testing.assert_allclose(back.grasp_pose.orientation, grasp.grasp_pose.orientation)
    for name in ("pre_grasp_approach", "post_grasp_retreat"):
        a, b = getattr(back, name), getattr(grasp, name)
        np.testing.assert_allclose(a.direction, b.direction)
        assert a.desired_distance == pytest.approx(b.desired_distance)  # float32 on the wire
        assert a.min_distance == pytest.approx(b.min_distance)
    assert back.max_contact_force == pytest.approx(grasp.max_contact_force)


def test_grasp_roundtrip_keeps_every_field():
    grasp = sample_grasp()
    header = Header(frame_id="world")
    header.stamp.sec = 9
    msg = roundtrip(convert.grasp_to_msg(grasp, header, model.Status()))
    assert_same_grasp(convert.grasp_from_msg(msg), grasp)
    # Every stamped part is in the grasp's frame.
    for stamped in (msg.grasp_pose, msg.pre_grasp_posture, msg.grasp_posture,
                    msg.pre_grasp_approach.direction, msg.post_grasp_retreat.direction):
        assert stamped.header.frame_id == "world" and stamped.header.stamp.sec == 9
    for posture in (msg.pre_grasp_posture, msg.grasp_posture):
        assert len(posture.points) == 1
        assert posture.points[0].time_from_start.sec == 1
    assert list(msg.grasp_posture.points[0].positions) == [0.01, 0.02]


def test_point_contact_grasp_has_empty_postures():
    grasp = sample_grasp()
    grasp.pre_grasp_posture = grasp.grasp_posture = model.Posture()
    grasp.hand_name, grasp.contact_model = "none", "hard"
    msg = roundtrip(convert.grasp_to_msg(grasp, Header(frame_id="world"), model.Status()))
    assert msg.grasp_posture.points == [] and msg.pre_grasp_posture.joint_names == []
    assert_same_grasp(convert.grasp_from_msg(msg), grasp)


def test_posture_with_wrong_position_count_is_rejected():
    msg = convert.grasp_to_msg(sample_grasp(), Header(frame_id="world"), model.Status())
    msg.grasp_posture.points[0].positions = [0.1]
    with pytest.raises(GbcError, match="1 positions for 2 joint names") as info:
        convert.grasp_from_msg(msg)
    assert info.value.code is ErrorCode.INVALID_INPUT


def test_grasp_list_roundtrip_keeps_rank_and_status():
    first, second = sample_grasp(), sample_grasp()
    second.id, second.grasp_quality, second.epsilon = "tet/1", 0.05, 0.05
    status = model.Status(message="note", timings={"grasp": 0.5})
    header = Header(frame_id="world")
    msg = roundtrip(convert.grasp_list_to_msg([first, second], header, status, object_id="tet"))
    assert msg.object_id == "tet" and msg.header.frame_id == "world"
    assert msg.status.message == "note" and [g.id for g in msg.grasps] == ["tet/0", "tet/1"]
    assert all(g.status.message == "note" for g in msg.grasps)
    back = convert.grasp_list_from_msg(msg)
    assert_same_grasp(back[0], first)
    assert_same_grasp(back[1], second)


def test_failed_grasp_list_is_empty_with_the_status():
    status = model.Status.failure(GbcError(ErrorCode.INVALID_PARAMETER, "unknown hand 'x'"))
    msg = roundtrip(convert.grasp_list_to_msg([], Header(frame_id="world"), status, object_id="mug"))
    assert msg.object_id == "mug" and msg.grasps == []
    assert msg.status.code == msgs.Status.INVALID_PARAMETER
    assert convert.grasp_list_from_msg(msg) == []


def test_failure_messages_carry_status_and_object_id():
    status = model.Status.failure(GbcError(ErrorCode.NO_FORCE_CLOSURE, "none in 1 s"))
    msg = roundtrip(convert.grasp_to_msg(None, Header(), status, object_id="mug_3"))
    assert msg.object_id == "mug_3" and not msg.status.success
    assert msg.status.code == msgs.Status.NO_FORCE_CLOSURE and msg.epsilon == -1.0
    seg = roundtrip(convert.segmented_to_msg(None, Header(), status, object_id="mug_3"))
    with pytest.raises(GbcError) as info:
        convert.segmented_from_msg(seg)
    assert info.value.code is ErrorCode.UPSTREAM_FAILURE


def test_service_request_and_response_roundtrip():
    request = PlanGrasp.Request(
        mesh=convert.mesh_to_msg(tetrahedron()), fingers=4, friction_coefficient=0.5, time_budget=2.0, seed=7,
        hand_name="franka_hand",
    )
    request.object_pose.position.x = 0.25
    request.object_pose.orientation.w = 1.0
    back = roundtrip(request)
    assert back.fingers == 4 and back.seed == 7 and len(back.mesh.vertices) == 12
    assert back.hand_name == "franka_hand" and back.object_pose.position.x == 0.25
    response = PlanGrasp.Response(
        status=convert.status_to_msg(model.Status()),
        segmented_object=convert.segmented_to_msg(sample_segmented(), Header(), model.Status()),
        grasp=convert.grasp_to_msg(sample_grasp(), Header(), model.Status()),
        grasps=[convert.grasp_to_msg(sample_grasp(), Header(), model.Status())],
    )
    back = roundtrip(response)
    assert back.grasp.force_closure and list(back.segmented_object.face_labels) == [0, 0, 1, 1]
    assert back.grasps[0].grasp_posture.joint_names == ["j1", "j2"]


def test_status_error_codes_match_message_constants():
    for code in ErrorCode:
        assert getattr(msgs.Status, code.name) == int(code)
    for cls in model.ModelClass:
        assert getattr(msgs.Superquadric, cls.name) == int(cls)


@pytest.mark.parametrize(
    "vertices, triangles, message",
    [
        ([], [], "no vertices"),
        ([0.0, 0, 0, 1, 0, 0, 0, 1, 0], [], "no triangles"),
        ([0.0, 0, 0, 1, 0, 0, 0, 1, 0], [0, 1, 3], r"indices must lie in \[0, 2\]"),
        ([0.0, 0, 0, float("nan"), 0, 0, 0, 1, 0], [0, 1, 2], "NaN or inf"),
        ([0.0, 0, 0, float("inf"), 0, 0, 0, 1, 0], [0, 1, 2], "NaN or inf"),
        ([0.0, 0, 0, 1, 0], [0, 1, 2], "not a multiple of 3"),
        ([0.0, 0, 0, 1, 0, 0, 0, 1, 0], [0, 1], "not a multiple of 3"),
    ],
)
def test_mesh_conversion_rejects_bad_input(vertices, triangles, message):
    msg = msgs.ObjectMesh(vertices=vertices, triangles=triangles)
    with pytest.raises(GbcError, match=message) as info:
        convert.mesh_from_msg(msg)
    assert info.value.code is ErrorCode.INVALID_INPUT


def test_segmented_message_with_inconsistent_labels_is_rejected():
    msg = convert.segmented_to_msg(sample_segmented(), Header(), model.Status())
    msg.face_labels = [0, 0, 1]
    with pytest.raises(GbcError, match="face_labels has 3 entries"):
        convert.segmented_from_msg(msg)
    msg.face_labels = [0, 0, 1, 5]
    with pytest.raises(GbcError, match=r"labels \[5\] with no Part"):
        convert.segmented_from_msg(msg)
