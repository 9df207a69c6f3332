"""Mesh geometry every stage needs: face areas and normals, area-weighted surface samples.

One implementation here, so that superquadric fitting and contact sampling draw points the
same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh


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
