"""Mesh geometry every stage needs: face areas and normals, outward orientation,
area-weighted surface samples, rigid placement of an object given in its own frame.

One implementation here, so that superquadric fitting and contact sampling draw points the
same way.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Grasp, ObjectMesh, Pose, matrix_to_quaternion, quaternion_to_matrix


def face_cross(mesh: ObjectMesh) -> np.ndarray:
    """Cross product of each triangle's edges (length = twice the area, outward for CCW)."""
    v = mesh.vertices[mesh.faces]
    return np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])


def face_areas(mesh: ObjectMesh) -> np.ndarray:
    return 0.5 * np.linalg.norm(face_cross(mesh), axis=1)


def bounding_diagonal(points: np.ndarray) -> float:
    """Length of the diagonal of the points' axis-aligned bounding box."""
    return float(np.linalg.norm(np.ptp(points, axis=0)))


def unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Each row scaled to unit length; zero rows stay zero."""
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0)


def face_normals(mesh: ObjectMesh) -> np.ndarray:
    """Unit face normals; zero for degenerate faces."""
    return unit_rows(face_cross(mesh))


def signed_volume(mesh: ObjectMesh, origin: np.ndarray) -> float:
    """Sum of the signed volumes of the tetrahedra (origin, face): the enclosed volume,
    positive when the faces wind counter-clockwise seen from outside, for a closed mesh
    (any origin); an open mesh's depends on the origin."""
    v = mesh.vertices[mesh.faces] - origin
    return float(np.einsum("ij,ij->", v[:, 0], np.cross(v[:, 1], v[:, 2])) / 6.0)


def outward_oriented(mesh: ObjectMesh) -> tuple[ObjectMesh, bool]:
    """The mesh with its faces wound counter-clockwise seen from outside, and whether the
    winding of every face had to be reversed (the mesh was inside out).

    The sign of the enclosed volume tells the two apart, but only for a closed or nearly
    closed surface: moving the origin by d changes an open mesh's signed volume by
    A . d / 3, A the summed area vector of the faces (zero when closed, the projected area
    of the holes otherwise). So the sign is trusted only when no origin within the bounding
    box could change it, with a factor two to spare: |V| > |A| x diagonal / 3 about the box
    centre. A bowl-like sheet such as a half sphere is ambiguous and left as it is. The
    volume is global, not per connected piece, so an inner shell wound inwards (the wall of
    a cavity) is kept. Reversing keeps the face order (face labels and face indices still
    refer to the input's faces) and reverses each face's corners, as trimesh's `invert`
    does, so a mesh inverted that way comes back exactly as it was. `mesh` must be valid
    (ObjectMesh.validate).
    """
    low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    volume = signed_volume(mesh, (low + high) / 2.0)
    area_vector = 0.5 * face_cross(mesh).sum(axis=0)
    ambiguity = float(np.linalg.norm(area_vector)) * float(np.linalg.norm(high - low)) / 3.0
    if volume >= 0.0 or -volume <= ambiguity:
        return mesh, False
    flipped = ObjectMesh(mesh.vertices, mesh.faces[:, ::-1], mesh.object_id, mesh.frame_id, mesh.viewpoint)
    return flipped, True


def placement(position: np.ndarray, quaternion: np.ndarray, what: str = "object_pose",
              ) -> tuple[np.ndarray, np.ndarray] | None:
    """(rotation, translation) of a pose that places an object (or a camera: `what` names
    the pose in errors) given in its own frame; None for the identity. An all-zero
    quaternion (a message's default) is the identity rotation. GbcError(INVALID_INPUT) for
    a non-finite position or quaternion, or one of (numerically) zero length; any other
    quaternion is normalised."""
    position = np.asarray(position, dtype=np.float64).reshape(3)
    quaternion = np.asarray(quaternion, dtype=np.float64).reshape(4)
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quaternion))):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{what} is not finite: {position}, {quaternion}")
    if not quaternion.any():
        rotation = np.eye(3)
    else:
        length = float(np.linalg.norm(quaternion))
        if length < 1e-9:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"{what} quaternion {quaternion.tolist()} has length {length:.3g}: not a rotation",
            )
        rotation = quaternion_to_matrix(quaternion / length)
    if not position.any() and np.array_equal(rotation, np.eye(3)):
        return None
    return rotation, position


def placed(mesh: ObjectMesh, rotation: np.ndarray, translation: np.ndarray) -> ObjectMesh:
    """The mesh with every vertex (and its viewpoint) mapped to rotation @ v + translation
    (faces, id and frame kept): a mesh in its own frame moved into the frame its pose is
    given in."""
    vertices = mesh.vertices @ np.asarray(rotation).T + np.asarray(translation)
    viewpoint = None if mesh.viewpoint is None else np.asarray(rotation) @ mesh.viewpoint + translation
    return ObjectMesh(vertices, mesh.faces.copy(), mesh.object_id, mesh.frame_id, viewpoint)


def convex_hull(points: np.ndarray) -> ConvexHull | None:
    """qhull's convex hull of `points` (2-D or 3-D; facet planes n.x + d <= 0 inside,
    `equations`), or None when it is not full-dimensional (flat, collinear, too few)."""
    try:
        return ConvexHull(points)
    except (QhullError, ValueError):
        return None


def hull_planes(points: np.ndarray) -> np.ndarray | None:
    """The facet planes (n, d) of the convex hull of `points`, n.x + d <= 0 inside; None
    when the hull is not full-dimensional."""
    hull = convex_hull(points)
    return None if hull is None else hull.equations


def placed_grasp(grasp: Grasp, rotation: np.ndarray, translation: np.ndarray) -> Grasp:
    """A copy of `grasp` with its wrist pose, contacts and approach and retreat directions
    mapped as `placed` maps the mesh it was planned on; postures and forces are frame-free."""
    rotation, translation = np.asarray(rotation, dtype=np.float64), np.asarray(translation, dtype=np.float64)
    moved = copy.deepcopy(grasp)
    wrist = rotation @ quaternion_to_matrix(grasp.grasp_pose.orientation)
    moved.grasp_pose = Pose(rotation @ grasp.grasp_pose.position + translation, matrix_to_quaternion(wrist))
    for contact in moved.contacts:
        contact.position = rotation @ contact.position + translation
        contact.normal = rotation @ contact.normal
    for motion in (moved.pre_grasp_approach, moved.post_grasp_retreat):
        motion.direction = rotation @ motion.direction
    return moved


@dataclass
class SurfaceSamples:
    points: np.ndarray  # (K, 3)
    normals: np.ndarray  # (K, 3) outward face normals
    faces: np.ndarray  # (K,) index of the face each sample lies on


def sample_surface(
    mesh: ObjectMesh,
    count: int,
    seed: int,
    face_subset: np.ndarray | None = None,
) -> SurfaceSamples:
    """`count` points uniformly distributed by area over the mesh (or over `face_subset`).

    Deterministic for a given seed. Raises DEGENERATE_GEOMETRY when the faces have no area.
    """
    if count <= 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"sample count must be positive, got {count}")
    faces = np.arange(mesh.face_count) if face_subset is None else np.asarray(face_subset)
    if faces.size == 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "no faces to sample")
    cross = face_cross(mesh)[faces]
    double_areas = np.linalg.norm(cross, axis=1)
    total = double_areas.sum()
    if not np.isfinite(total) or total <= 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "faces to sample have zero total area")
    rng = np.random.default_rng(seed)
    chosen = rng.choice(faces.size, size=count, p=double_areas / total)
    # Uniform barycentric coordinates by folding the unit square onto the triangle.
    u, v = rng.random((2, count))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    tri = mesh.vertices[mesh.faces[faces[chosen]]]
    points = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
    normals = cross[chosen] / double_areas[chosen, None]
    return SurfaceSamples(points=points, normals=normals, faces=faces[chosen])
