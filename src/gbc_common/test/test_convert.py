"""Round trips of every message through rclpy.serialization and the conversion layer."""

from __future__ import annotations

import math

import numpy as np
import pytest

rclpy_serialization = pytest.importorskip("rclpy.serialization")
msgs = pytest.importorskip("gbc_interfaces.msg")

from std_msgs.msg import Header  # noqa: E402

from gbc_common import convert, model  # noqa: E402
from gbc_common.errors import ErrorCode, GbcError  # noqa: E402
from gbc_interfaces.srv import PlanGrasp  # noqa: E402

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
    contacts = [model.Contact([0.01 * i, 0, 0], [0, 0, 1], finger=i, face=i) for i in range(4)]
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
        hand_name="",
        grasp_pose=model.Pose([0, 0, 0.1], [0, 0, 0, 1]),
        joint_names=["j1"],
        joint_positions=[0.5],
    )


def roundtrip(msg):
    return deserialize(serialize(msg), type(msg))


def test_mesh_roundtrip_is_exact_in_float32():
    mesh = tetrahedron()
    back = convert.mesh_from_msg(roundtrip(convert.mesh_to_msg(mesh)))
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.vertices, mesh.vertices.astype(np.float32).astype(np.float64))
    assert back.object_id == "tet" and back.frame_id == "world"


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


def test_grasp_roundtrip():
    grasp = sample_grasp()
    msg = roundtrip(convert.grasp_to_msg(grasp, Header(frame_id="world"), model.Status()))
    back = convert.grasp_from_msg(msg)
    assert len(back.contacts) == 4 and back.contacts[2].finger == 2 and back.contacts[3].face == 3
    np.testing.assert_allclose(back.contacts[1].position, grasp.contacts[1].position)
    assert back.force_closure and back.epsilon == pytest.approx(0.1)
    assert back.joint_names == ["j1"] and back.joint_positions == [0.5]
    assert msg.grasp_pose.header.frame_id == "world"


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
        mesh=convert.mesh_to_msg(tetrahedron()), fingers=4, friction_coefficient=0.5, time_budget=2.0, seed=7
    )
    back = roundtrip(request)
    assert back.fingers == 4 and back.seed == 7 and len(back.mesh.vertices) == 12
    response = PlanGrasp.Response(
        status=convert.status_to_msg(model.Status()),
        segmented_object=convert.segmented_to_msg(sample_segmented(), Header(), model.Status()),
        grasp=convert.grasp_to_msg(sample_grasp(), Header(), model.Status()),
    )
    back = roundtrip(response)
    assert back.grasp.force_closure and list(back.segmented_object.face_labels) == [0, 0, 1, 1]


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
