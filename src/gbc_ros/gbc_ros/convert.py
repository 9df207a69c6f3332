"""The one conversion layer: gbc_common.model dataclasses <-> gbc_interfaces messages.

Also shape_msgs/Mesh at the boundary. Imports message classes (not rclpy), so only nodes,
the service and tests import this module; stage libraries never do.
Bulk geometry travels as flat float32/uint32 arrays: conversions go through the buffer
protocol, never one Python object per vertex.
"""

from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, Vector3, Vector3Stamped
from shape_msgs.msg import Mesh as ShapeMesh
from shape_msgs.msg import MeshTriangle
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from gbc_common import model
from gbc_common.errors import ErrorCode, GbcError
from gbc_interfaces.msg import Contact as ContactMsg
from gbc_interfaces.msg import Grasp as GraspMsg
from gbc_interfaces.msg import GraspList as GraspListMsg
from gbc_interfaces.msg import GripperTranslation as GripperTranslationMsg
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
from gbc_interfaces.msg import Part as PartMsg
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_interfaces.msg import StageTiming
from gbc_interfaces.msg import Status as StatusMsg
from gbc_interfaces.msg import Superquadric as SuperquadricMsg


def _float32_array(values: np.ndarray) -> array.array:
    out = array.array("f")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float32).tobytes())
    return out


def _uint32_array(values: np.ndarray) -> array.array:
    out = array.array("I")
    out.frombytes(np.ascontiguousarray(values, dtype=np.uint32).tobytes())
    return out


def _int32_array(values: np.ndarray) -> array.array:
    out = array.array("i")
    out.frombytes(np.ascontiguousarray(values, dtype=np.int32).tobytes())
    return out


# --- Status -------------------------------------------------------------------------------


def status_to_msg(status: model.Status) -> StatusMsg:
    return StatusMsg(
        success=bool(status.success),
        code=int(status.code),
        message=status.message,
        timings=[StageTiming(stage=k, seconds=float(v)) for k, v in status.timings.items()],
        stage=status.stage,
    )


def status_from_msg(msg: StatusMsg) -> model.Status:
    try:
        code = ErrorCode(msg.code)
    except ValueError:
        code = ErrorCode.INTERNAL_ERROR
    return model.Status(
        success=bool(msg.success),
        code=code,
        message=msg.message,
        timings={t.stage: float(t.seconds) for t in msg.timings},
        stage=msg.stage,
    )


# --- Meshes -------------------------------------------------------------------------------


def mesh_to_msg(
    mesh: model.ObjectMesh, header: Header | None = None, status: model.Status | None = None
) -> ObjectMeshMsg:
    """ObjectMesh dataclass -> message (vertices to float32, triangles to uint32)."""
    if mesh.face_count and (mesh.faces.min() < 0 or mesh.faces.max() >= mesh.vertex_count):
        raise GbcError(ErrorCode.INVALID_INPUT, "triangle indices out of range for this mesh")
    header = header if header is not None else Header(frame_id=mesh.frame_id)
    return ObjectMeshMsg(
        header=header,
        object_id=mesh.object_id,
        vertices=_float32_array(mesh.vertices.reshape(-1)),
        triangles=_uint32_array(mesh.faces.reshape(-1)),
        status=status_to_msg(status or model.Status()),
        one_view=mesh.viewpoint is not None,
        viewpoint=Point() if mesh.viewpoint is None else Point(x=float(mesh.viewpoint[0]),
                                                               y=float(mesh.viewpoint[1]),
                                                               z=float(mesh.viewpoint[2])),
    )


def mesh_digest(msg: ObjectMeshMsg) -> str:
    """sha256 of a mesh message's geometry as it travels (float32 vertices, uint32
    triangles): the same mesh gives the same digest in every process."""
    import hashlib

    digest = hashlib.sha256(np.asarray(msg.vertices, dtype=np.float32).tobytes())
    digest.update(np.asarray(msg.triangles, dtype=np.uint32).tobytes())
    return digest.hexdigest()


def _rows_from_flat(values, wire: type, dtype: type, name: str, kind: str) -> np.ndarray:
    """A message's flat x0 y0 z0 ... (or i0 j0 k0 ...) array as (N, 3) rows of `dtype`."""
    if len(values) % 3:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{name} has {len(values)} {kind}, not a multiple of 3")
    return np.frombuffer(values, dtype=wire).astype(dtype).reshape(-1, 3)


def mesh_from_msg(msg: ObjectMeshMsg) -> model.ObjectMesh:
    """Message -> validated ObjectMesh; GbcError(INVALID_INPUT) names what is wrong."""
    vertices = _rows_from_flat(msg.vertices, np.float32, np.float64, "vertices", "values")
    faces = _rows_from_flat(msg.triangles, np.uint32, np.int64, "triangles", "indices")
    viewpoint = np.array([msg.viewpoint.x, msg.viewpoint.y, msg.viewpoint.z]) if msg.one_view else None
    mesh = model.ObjectMesh(vertices, faces, object_id=msg.object_id, frame_id=msg.header.frame_id,
                            viewpoint=viewpoint)
    return mesh.validate()


def mesh_to_shape_msg(mesh: model.ObjectMesh) -> ShapeMesh:
    """ObjectMesh -> shape_msgs/Mesh (one Point per vertex: use at the boundary only)."""
    mesh.validate()
    return ShapeMesh(
        triangles=[MeshTriangle(vertex_indices=[int(i) for i in f]) for f in mesh.faces],
        vertices=[Point(x=float(x), y=float(y), z=float(z)) for x, y, z in mesh.vertices],
    )


def mesh_from_shape_msg(msg: ShapeMesh, object_id: str = "", frame_id: str = "") -> model.ObjectMesh:
    vertices = np.array([(p.x, p.y, p.z) for p in msg.vertices], dtype=np.float64).reshape(-1, 3)
    faces = np.array([list(t.vertex_indices) for t in msg.triangles], dtype=np.int64).reshape(-1, 3)
    return model.ObjectMesh(vertices, faces, object_id=object_id, frame_id=frame_id).validate()


# --- Poses --------------------------------------------------------------------------------


def pose_to_msg(position: np.ndarray, orientation: np.ndarray) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    o = pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in orientation)
    return pose


def pose_from_msg(msg: Pose) -> tuple[np.ndarray, np.ndarray]:
    p, o = msg.position, msg.orientation
    return np.array([p.x, p.y, p.z]), np.array([o.x, o.y, o.z, o.w])


# --- Superquadrics and parts --------------------------------------------------------------


def superquadric_to_msg(sq: model.Superquadric) -> SuperquadricMsg:
    return SuperquadricMsg(
        a1=float(sq.a1),
        a2=float(sq.a2),
        a3=float(sq.a3),
        e1=float(sq.e1),
        e2=float(sq.e2),
        kx=float(sq.kx),
        ky=float(sq.ky),
        bend=float(sq.bend),
        pose=pose_to_msg(sq.position, sq.orientation),
        model_class=int(sq.model_class),
        residual=float(sq.residual),
        degenerate=bool(sq.degenerate),
    )


def superquadric_from_msg(msg: SuperquadricMsg) -> model.Superquadric:
    position, orientation = pose_from_msg(msg.pose)
    try:
        model_class = model.ModelClass(msg.model_class)
    except ValueError:
        raise GbcError(ErrorCode.INVALID_INPUT, f"unknown model_class {msg.model_class}") from None
    return model.Superquadric(
        a1=msg.a1,
        a2=msg.a2,
        a3=msg.a3,
        e1=msg.e1,
        e2=msg.e2,
        kx=msg.kx,
        ky=msg.ky,
        bend=msg.bend,
        position=position,
        orientation=orientation,
        model_class=model_class,
        residual=msg.residual,
        degenerate=msg.degenerate,
    )


def part_to_msg(part: model.Part) -> PartMsg:
    msg = PartMsg(
        label=int(part.label),
        face_count=int(part.face_count),
        area=float(part.area),
        has_superquadric=part.superquadric is not None,
        handle_score=float(part.handle_score),
    )
    if part.superquadric is not None:
        msg.superquadric = superquadric_to_msg(part.superquadric)
    return msg


def part_from_msg(msg: PartMsg) -> model.Part:
    return model.Part(
        label=int(msg.label),
        face_count=int(msg.face_count),
        area=float(msg.area),
        superquadric=superquadric_from_msg(msg.superquadric) if msg.has_superquadric else None,
        handle_score=float(msg.handle_score),
    )


# --- Segmented objects --------------------------------------------------------------------


def segmented_to_msg(
    segmented: model.SegmentedObject | None,
    header: Header,
    status: model.Status,
    object_id: str = "",
) -> SegmentedObjectMsg:
    """A SegmentedObject message; `segmented` may be None for a failure status."""
    msg = SegmentedObjectMsg(header=header, status=status_to_msg(status), handle_part=model.NO_HANDLE)
    msg.object_id = object_id
    if segmented is None:
        return msg
    msg.object_id = segmented.object_id or object_id
    msg.mesh = mesh_to_msg(segmented.mesh, header)
    msg.face_labels = _int32_array(segmented.face_labels)
    msg.parts = [part_to_msg(part) for part in segmented.parts]
    msg.handle_part = int(segmented.handle_part)
    hidden = segmented.hidden_side
    if hidden is not None:
        msg.has_hidden_side = True
        msg.hidden_side_vertices = _float32_array(hidden.vertices.reshape(-1))
        msg.hidden_side_triangles = _uint32_array(hidden.faces.reshape(-1))
        msg.hidden_side_labels = _int32_array(hidden.face_labels)
        msg.refuted_parts = [int(label) for label in hidden.refuted_parts]
    return msg


def _hidden_side_from_msg(msg: SegmentedObjectMsg, known: set[int]) -> model.HiddenSide | None:
    if not msg.has_hidden_side:
        return None
    vertices = _rows_from_flat(msg.hidden_side_vertices, np.float32, np.float64, "hidden_side_vertices",
                               "values")
    faces = _rows_from_flat(msg.hidden_side_triangles, np.uint32, np.int64, "hidden_side_triangles",
                            "indices")
    labels = np.frombuffer(msg.hidden_side_labels, dtype=np.int32).astype(np.int64)
    if set(np.unique(labels).tolist()) - known:
        raise GbcError(ErrorCode.INVALID_INPUT, "hidden_side_labels use labels with no Part")
    return model.HiddenSide(vertices, faces, labels, [int(label) for label in msg.refuted_parts])


def segmented_from_msg(msg: SegmentedObjectMsg) -> model.SegmentedObject:
    """Message -> SegmentedObject; raises when the message carries a failure or is malformed."""
    if msg.status.code != StatusMsg.OK:
        raise GbcError(ErrorCode.UPSTREAM_FAILURE, f"upstream failure: {msg.status.message}")
    mesh = mesh_from_msg(msg.mesh)
    labels = np.frombuffer(msg.face_labels, dtype=np.int32).astype(np.int64)
    if labels.shape[0] != mesh.face_count:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"face_labels has {labels.shape[0]} entries for {mesh.face_count} triangles",
        )
    parts = [part_from_msg(p) for p in msg.parts]
    known = {p.label for p in parts}
    if len(known) != len(parts) or any(label < 0 for label in known):
        raise GbcError(ErrorCode.INVALID_INPUT, "part labels must be distinct and non-negative")
    if labels.size and labels.min() < 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"face_labels has negative label {int(labels.min())}")
    unknown = set(np.unique(labels).tolist()) - known
    if unknown:
        raise GbcError(ErrorCode.INVALID_INPUT, f"face_labels use labels {sorted(unknown)} with no Part")
    if msg.handle_part != model.NO_HANDLE and msg.handle_part not in known:
        raise GbcError(ErrorCode.INVALID_INPUT, f"handle_part {msg.handle_part} is not a part label")
    return model.SegmentedObject(mesh=mesh, face_labels=labels, parts=parts, handle_part=msg.handle_part,
                                 hidden_side=_hidden_side_from_msg(msg, known))


# --- Grasps -------------------------------------------------------------------------------


def contact_to_msg(contact: model.Contact) -> ContactMsg:
    return ContactMsg(
        position=Point(**dict(zip("xyz", (float(v) for v in contact.position), strict=True))),
        normal=Vector3(**dict(zip("xyz", (float(v) for v in contact.normal), strict=True))),
        finger=int(contact.finger),
        face=int(contact.face),
        seen=bool(contact.seen),
    )


def contact_from_msg(msg: ContactMsg) -> model.Contact:
    return model.Contact(
        position=np.array([msg.position.x, msg.position.y, msg.position.z]),
        normal=np.array([msg.normal.x, msg.normal.y, msg.normal.z]),
        finger=int(msg.finger),
        face=int(msg.face),
        seen=bool(msg.seen),
    )


# A posture is one trajectory point reached POSTURE_TIME after the start, as in the MoveIt
# pick-and-place tutorial: a point at 0 s would ask the hand controller for a jump.
POSTURE_TIME = Duration(sec=1)


def posture_to_msg(posture: model.Posture, header: Header) -> JointTrajectory:
    """A Posture as a one-point JointTrajectory (no point at all for an empty posture)."""
    if len(posture.positions) != len(posture.joint_names):
        raise GbcError(
            ErrorCode.INTERNAL_ERROR,
            f"posture has {len(posture.positions)} positions for {len(posture.joint_names)} joints",
        )
    msg = JointTrajectory(header=header, joint_names=list(posture.joint_names))
    if posture.joint_names:
        point = JointTrajectoryPoint(time_from_start=POSTURE_TIME)
        point.positions = [float(v) for v in posture.positions]
        msg.points = [point]
    return msg


def posture_from_msg(msg: JointTrajectory) -> model.Posture:
    """The posture a trajectory ends in (its last point); empty without points."""
    if not msg.points:
        return model.Posture(list(msg.joint_names), [])
    positions = [float(v) for v in msg.points[-1].positions]
    if len(positions) != len(msg.joint_names):
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"posture point has {len(positions)} positions for {len(msg.joint_names)} joint names",
        )
    return model.Posture(list(msg.joint_names), positions)


def translation_to_msg(translation: model.GripperTranslation, header: Header) -> GripperTranslationMsg:
    direction = Vector3Stamped(header=header)
    direction.vector = Vector3(**dict(zip("xyz", (float(v) for v in translation.direction), strict=True)))
    return GripperTranslationMsg(
        direction=direction,
        desired_distance=float(translation.desired_distance),
        min_distance=float(translation.min_distance),
    )


def translation_from_msg(msg: GripperTranslationMsg) -> model.GripperTranslation:
    v = msg.direction.vector
    return model.GripperTranslation(
        direction=np.array([v.x, v.y, v.z]),
        desired_distance=float(msg.desired_distance),
        min_distance=float(msg.min_distance),
    )


def grasp_to_msg(
    grasp: model.Grasp | None, header: Header, status: model.Status, object_id: str = ""
) -> GraspMsg:
    """A Grasp message; `grasp` may be None for a failure status.

    Every stamped part (grasp_pose, both postures, approach and retreat directions) gets
    `header`: every pose and direction of a grasp is in the input's frame.
    """
    msg = GraspMsg(
        header=header,
        status=status_to_msg(status),
        object_id=object_id,
        epsilon=-1.0,
        grasp_quality=-1.0,
        handle_part=model.NO_HANDLE,
    )
    msg.grasp_pose.header = header
    msg.pre_grasp_posture.header = header
    msg.grasp_posture.header = header
    msg.pre_grasp_approach.direction.header = header
    msg.post_grasp_retreat.direction.header = header
    if grasp is None:
        return msg
    msg.object_id = grasp.object_id or object_id
    msg.id = grasp.id
    msg.handle_part = int(grasp.handle_part)
    msg.hand_name = grasp.hand_name
    msg.contacts = [contact_to_msg(c) for c in grasp.contacts]
    msg.contact_model = grasp.contact_model
    msg.friction_coefficient = float(grasp.friction_coefficient)
    msg.cone_edges = int(grasp.cone_edges)
    msg.force_closure = bool(grasp.force_closure)
    msg.basis_quality = _finite_or(grasp.basis_quality, 0.0)
    msg.epsilon = _finite_or(grasp.epsilon, -1.0)
    msg.grasp_quality = _finite_or(grasp.grasp_quality, -1.0)
    msg.grasp_pose.pose = pose_to_msg(grasp.grasp_pose.position, grasp.grasp_pose.orientation)
    msg.pre_grasp_posture = posture_to_msg(grasp.pre_grasp_posture, header)
    msg.grasp_posture = posture_to_msg(grasp.grasp_posture, header)
    msg.pre_grasp_approach = translation_to_msg(grasp.pre_grasp_approach, header)
    msg.post_grasp_retreat = translation_to_msg(grasp.post_grasp_retreat, header)
    msg.max_contact_force = _finite_or(grasp.max_contact_force, 0.0)
    return msg


def grasp_from_msg(msg: GraspMsg) -> model.Grasp:
    position, orientation = pose_from_msg(msg.grasp_pose.pose)
    return model.Grasp(
        contacts=[contact_from_msg(c) for c in msg.contacts],
        friction_coefficient=msg.friction_coefficient,
        cone_edges=msg.cone_edges,
        force_closure=msg.force_closure,
        basis_quality=msg.basis_quality,
        epsilon=msg.epsilon,
        grasp_quality=msg.grasp_quality,
        handle_part=msg.handle_part,
        object_id=msg.object_id,
        hand_name=msg.hand_name,
        id=msg.id,
        grasp_pose=model.Pose(position, orientation),
        pre_grasp_posture=posture_from_msg(msg.pre_grasp_posture),
        grasp_posture=posture_from_msg(msg.grasp_posture),
        pre_grasp_approach=translation_from_msg(msg.pre_grasp_approach),
        post_grasp_retreat=translation_from_msg(msg.post_grasp_retreat),
        max_contact_force=float(msg.max_contact_force),
        contact_model=msg.contact_model,
    )


def grasp_list_to_msg(
    grasps: list[model.Grasp], header: Header, status: model.Status, object_id: str = ""
) -> GraspListMsg:
    """The ranked grasps of one object (best first; empty for a failure status). Each
    grasp carries the list's status, so grasps[0] alone is what `gbc/grasp` publishes."""
    return GraspListMsg(
        header=header,
        object_id=(grasps[0].object_id if grasps else "") or object_id,
        status=status_to_msg(status),
        grasps=[grasp_to_msg(g, header, status, object_id) for g in grasps],
    )


def grasp_list_from_msg(msg: GraspListMsg) -> list[model.Grasp]:
    """The ranked grasps of a GraspList (empty when it carries a failure)."""
    return [grasp_from_msg(g) for g in msg.grasps]


def _finite_or(value: float, fallback: float) -> float:
    value = float(value)
    return value if math.isfinite(value) else fallback
