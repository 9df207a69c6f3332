"""The shared data model: what the stages hand each other.

Plain dataclasses over numpy arrays, never importing rclpy, so every stage library can be
used and tested without a ROS graph. `gbc_ros.convert` maps them onto gbc_interfaces
messages; nothing else does.

Conventions (one name for one thing across code, messages, JSON and docs):
- lengths are in the mesh's own units (the command line reports in the input's units);
- `face_labels[i]` is the part label of face i; part labels are 0..P-1;
- `handle_part` is a label value of `face_labels`, or NO_HANDLE;
- contact normals point out of the object (outward surface normal);
- quaternions are (x, y, z, w).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.extent import MAX_COORDINATE, check_extent

NO_HANDLE = -1


def _as_float_array(value: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != shape:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{name} must have shape {shape}, got {array.shape}")
    return array


def _rows_of_three(value: object, name: str) -> np.ndarray:
    """`value` as an (N, 3) array of real numbers: given as (N, 3), or flat with 3N entries."""
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as error:  # ragged nested lists
        raise GbcError(ErrorCode.INVALID_INPUT, f"{name} is not an array: {error}") from None
    if array.size and array.dtype.kind not in "iuf":
        raise GbcError(ErrorCode.INVALID_INPUT, f"{name} must be real numbers, got dtype {array.dtype}")
    if array.ndim == 1 and array.shape[0] % 3 == 0:
        return array.reshape(-1, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise GbcError(
            ErrorCode.INVALID_INPUT, f"{name} must have shape (N, 3) or (3N,), got {array.shape}"
        )
    return array


@dataclass
class ObjectMesh:
    """A triangle mesh of one object: vertices (N, 3) float64, faces (M, 3) int64.

    `viewpoint` (3,): set when the mesh is the one side a depth camera saw, its optical
    centre in the mesh's frame (the superquadric fits then keep out of the space that
    camera saw empty); None for a mesh of the whole object.
    """

    vertices: np.ndarray
    faces: np.ndarray
    object_id: str = ""
    frame_id: str = ""
    viewpoint: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.viewpoint is not None:
            viewpoint = np.asarray(self.viewpoint, dtype=np.float64).reshape(-1)
            if viewpoint.shape != (3,) or not np.all(np.isfinite(viewpoint)):
                raise GbcError(ErrorCode.INVALID_INPUT,
                               f"viewpoint must be 3 finite numbers, got {self.viewpoint!r}")
            self.viewpoint = viewpoint
        self.vertices = np.ascontiguousarray(_rows_of_three(self.vertices, "vertices"), dtype=np.float64)
        faces = _rows_of_three(self.faces, "faces")
        if faces.size and not np.issubdtype(faces.dtype, np.integer):
            if not np.all(np.isfinite(faces)) or np.any(faces != np.round(faces)):
                raise GbcError(ErrorCode.INVALID_INPUT, "triangle indices must be integers")
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)

    @property
    def vertex_count(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def face_count(self) -> int:
        return int(self.faces.shape[0])

    def validate(self) -> ObjectMesh:
        """Raise GbcError(INVALID_INPUT) naming the problem; return self when usable.

        Usable: the structure is sound (validate_structure) and the coordinates are metres
        in the sane range of gbc_common.extent (no native code is handed 1e38 m).
        """
        self.validate_structure()
        check_extent(self.vertices, "mesh vertices")
        if self.viewpoint is not None and np.abs(self.viewpoint).max() > MAX_COORDINATE:
            raise GbcError(ErrorCode.INVALID_INPUT, f"mesh viewpoint {self.viewpoint.tolist()} is more than "
                           f"{MAX_COORDINATE:g} m from the origin (not metres?)")
        return self

    def validate_structure(self) -> ObjectMesh:
        """The checks that hold in any units: vertices and triangles present, coordinates
        finite, indices in range (loaders run these before converting units)."""
        if self.vertex_count == 0:
            raise GbcError(ErrorCode.INVALID_INPUT, "mesh has no vertices")
        if self.face_count == 0:
            raise GbcError(ErrorCode.INVALID_INPUT, "mesh has no triangles")
        bad = ~np.isfinite(self.vertices).all(axis=1)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"{int(bad.sum())} vertices have NaN or inf coordinates (first: vertex {first})",
            )
        low, high = int(self.faces.min()), int(self.faces.max())
        if low < 0 or high >= self.vertex_count:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"triangle indices must lie in [0, {self.vertex_count - 1}], found [{low}, {high}]",
            )
        return self

    def bounding_box_diagonal(self) -> float:
        if self.vertex_count == 0:
            return 0.0
        return float(np.linalg.norm(self.vertices.max(axis=0) - self.vertices.min(axis=0)))


class ModelClass(enum.IntEnum):
    """The paper's 7 superquadric model classes (values match Superquadric.msg)."""

    BOX = 0
    CYLINDER = 1
    SPHERE = 2
    BENT_BOX = 3
    BENT_CYLINDER = 4
    TAPERED_BOX = 5
    TAPERED_CYLINDER = 6

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass
class Superquadric:
    """Superquadric of eq. 4 with linear tapering (kx, ky) and bending (bend).

    Canonical frame: the shape's axis is z, half-sizes a1 (x), a2 (y), a3 (z).
    Tapering: X = (kx z / a3 + 1) x, Y = (ky z / a3 + 1) y (Solina & Bajcsy).
    Bending: the z axis becomes a circular arc of length 2 a3 in the x-z plane that
    subtends the angle `bend` (radians); bend > 0 curves towards +x. Tapering is applied
    before bending. `position` and `orientation` (quaternion x, y, z, w) place the
    canonical frame in the object frame.
    """

    a1: float = 1.0
    a2: float = 1.0
    a3: float = 1.0
    e1: float = 1.0
    e2: float = 1.0
    kx: float = 0.0
    ky: float = 0.0
    bend: float = 0.0
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    model_class: ModelClass = ModelClass.BOX
    residual: float = 0.0
    degenerate: bool = False

    def __post_init__(self) -> None:
        self.position = _as_float_array(self.position, (3,), "position")
        self.orientation = _as_float_array(self.orientation, (4,), "orientation")
        self.model_class = ModelClass(self.model_class)

    def shape_parameters(self) -> np.ndarray:
        """The 8 shape and size parameters (a1 a2 a3 e1 e2 kx ky bend), paper section 5.1."""
        return np.array(
            [self.a1, self.a2, self.a3, self.e1, self.e2, self.kx, self.ky, self.bend],
            dtype=np.float64,
        )

    def rotation_matrix(self) -> np.ndarray:
        return quaternion_to_matrix(self.orientation)


@dataclass
class Part:
    """One segment of the object: its label, size, fitted superquadric, handle score."""

    label: int
    face_count: int = 0
    area: float = 0.0
    superquadric: Superquadric | None = None
    handle_score: float = math.nan


@dataclass
class HiddenSide:
    """The hidden side of a one-view object, completed by its parts' fitted superquadrics:
    the completing faces (in the seen mesh's frame), each labelled with its part, and the
    parts whose fits the seen free space refuted (not completed)."""

    vertices: np.ndarray
    faces: np.ndarray
    face_labels: np.ndarray
    refuted_parts: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(_rows_of_three(self.vertices, "vertices"), dtype=np.float64)
        self.faces = np.ascontiguousarray(_rows_of_three(self.faces, "faces"), dtype=np.int64)
        self.face_labels = np.ascontiguousarray(self.face_labels, dtype=np.int64).reshape(-1)
        if self.face_labels.shape[0] != self.faces.shape[0]:
            raise GbcError(ErrorCode.INVALID_INPUT, f"hidden side: {self.face_labels.shape[0]} labels "
                           f"for {self.faces.shape[0]} faces")
        if self.faces.size and (self.faces.min() < 0 or self.faces.max() >= self.vertices.shape[0]):
            raise GbcError(ErrorCode.INVALID_INPUT, "hidden side: triangle indices out of range")

    @property
    def face_count(self) -> int:
        return int(self.faces.shape[0])


@dataclass
class SegmentedObject:
    """The object split into parts: one label per face plus the parts' descriptions.

    `hidden_side`: for a one-view mesh, the faces its parts' fits add on the side the
    camera did not see (the superquadric stage's); `completed()` is the object with them.
    """

    mesh: ObjectMesh
    face_labels: np.ndarray
    parts: list[Part] = field(default_factory=list)
    handle_part: int = NO_HANDLE
    hidden_side: HiddenSide | None = None

    def completed(self) -> SegmentedObject:
        """The object with its hidden side's faces after the seen ones (seen faces keep
        their indices: a face below `mesh.face_count` of the seen mesh is seen surface)."""
        if self.hidden_side is None or self.hidden_side.face_count == 0:
            return self
        hidden = self.hidden_side
        mesh = ObjectMesh(np.concatenate([self.mesh.vertices, hidden.vertices]),
                          np.concatenate([self.mesh.faces, hidden.faces + self.mesh.vertex_count]),
                          self.mesh.object_id, self.mesh.frame_id)
        return SegmentedObject(mesh, np.concatenate([self.face_labels, hidden.face_labels]), self.parts,
                               self.handle_part)

    def __post_init__(self) -> None:
        self.face_labels = np.ascontiguousarray(self.face_labels, dtype=np.int64).reshape(-1)
        if self.face_labels.shape[0] != self.mesh.face_count:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"face_labels has {self.face_labels.shape[0]} entries for {self.mesh.face_count} faces",
            )

    @property
    def object_id(self) -> str:
        return self.mesh.object_id

    def part(self, label: int) -> Part:
        for part in self.parts:
            if part.label == label:
                return part
        raise GbcError(ErrorCode.INVALID_INPUT, f"no part with label {label}")

    def part_faces(self, label: int) -> np.ndarray:
        """Indices of the faces that carry `label`."""
        return np.flatnonzero(self.face_labels == label)


@dataclass
class Contact:
    """One fingertip contact: position, outward surface normal, finger and face index, and
    whether it lies on surface the sensor saw (False: on a superquadric completing the
    hidden side of a one-view object)."""

    position: np.ndarray
    normal: np.ndarray
    finger: int = 0
    face: int = -1
    seen: bool = True

    def __post_init__(self) -> None:
        self.position = _as_float_array(self.position, (3,), "position")
        self.normal = _as_float_array(self.normal, (3,), "normal")


@dataclass
class Pose:
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        self.position = _as_float_array(self.position, (3,), "position")
        self.orientation = _as_float_array(self.orientation, (4,), "orientation")


@dataclass
class Posture:
    """Joint values of a hand, as one point of a trajectory_msgs/JointTrajectory."""

    joint_names: list[str] = field(default_factory=list)
    positions: list[float] = field(default_factory=list)  # rad or m, one per joint name


@dataclass
class GripperTranslation:
    """A straight wrist motion, as moveit_msgs/GripperTranslation."""

    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))  # unit, in the frame
    desired_distance: float = 0.0  # m
    min_distance: float = 0.0  # m

    def __post_init__(self) -> None:
        self.direction = _as_float_array(self.direction, (3,), "direction")


@dataclass
class Grasp:
    """One grasp on the handle part: contacts, and (with a hand) how to execute it.

    `basis_quality` is the paper's Q of eq. 7 for the basis that certified the grasp;
    `epsilon` is the Ferrari-Canny L1 quality (-1 when not force-closure);
    `grasp_quality` is what a robot stack should rank by (epsilon, as moveit_msgs/Grasp).
    With a hand (`hand_name` set), `grasp_pose` is the wrist link's pose in the object's
    frame, the postures are the hand's actuated joints, and the approach and retreat are
    wrist motions in that frame, field for field as moveit_msgs/Grasp. With no hand they
    stay empty and `grasp_pose` is the contact centroid with identity orientation.
    """

    contacts: list[Contact] = field(default_factory=list)
    friction_coefficient: float = 0.5
    cone_edges: int = 8
    force_closure: bool = False
    basis_quality: float = 0.0
    epsilon: float = -1.0
    grasp_quality: float = -1.0
    handle_part: int = NO_HANDLE
    object_id: str = ""
    hand_name: str = ""
    id: str = ""  # unique among the grasps of one answer, as moveit_msgs/Grasp.id
    grasp_pose: Pose = field(default_factory=Pose)
    pre_grasp_posture: Posture = field(default_factory=Posture)
    grasp_posture: Posture = field(default_factory=Posture)
    pre_grasp_approach: GripperTranslation = field(default_factory=GripperTranslation)
    post_grasp_retreat: GripperTranslation = field(default_factory=GripperTranslation)
    max_contact_force: float = 0.0  # N; <= 0: no limit to apply (moveit_msgs/Grasp)
    contact_model: str = "hard"  # "hard" point contacts, or "soft" (pads with torsion)


@dataclass
class Status:
    """Outcome of one stage or pipeline run; every output carries one."""

    success: bool = True
    code: ErrorCode = ErrorCode.OK
    message: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    stage: str = ""  # on failure: the stage that failed (segmentation, grasp, ...)

    @classmethod
    def failure(
        cls, error: GbcError, timings: dict[str, float] | None = None, stage: str = ""
    ) -> Status:
        """The failure `error` describes; `stage` names where it happened unless it says."""
        return cls(
            success=False,
            code=error.code,
            message=str(error),
            timings=dict(timings or {}),
            stage=error.stage or stage,
        )


def quaternion_to_matrix(quaternion: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w); the quaternion need not be unit."""
    x, y, z, w = np.asarray(quaternion, dtype=np.float64)
    norm = x * x + y * y + z * z + w * w
    if norm == 0.0 or not math.isfinite(norm):
        raise GbcError(ErrorCode.INVALID_INPUT, "quaternion must be finite and non-zero")
    s = 2.0 / norm
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w), w >= 0, of a proper rotation matrix."""
    m = np.asarray(rotation, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    quaternion = np.array(q)
    quaternion /= np.linalg.norm(quaternion)
    return -quaternion if quaternion[3] < 0 else quaternion
