"""Contact candidates on the grasped part: area-weighted surface samples with wrenches.

Every method (the paper's condition and the random-sampling baselines) draws its contacts
from the same `ContactCandidates`, so that they compete on the same points: picking a
candidate index uniformly at random is picking a surface point area-weighted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_areas, sample_surface
from gbc_common.model import NO_HANDLE, ObjectMesh, SegmentedObject
from gbc_grasp.wrench import primitive_wrenches


@dataclass
class ContactCandidates:
    """Candidate contacts on one part and their primitive wrenches."""

    points: np.ndarray  # (K, 3)
    normals: np.ndarray  # (K, 3) outward unit normals
    faces: np.ndarray  # (K,) face index in the whole object's mesh
    center: np.ndarray  # (3,) area-weighted surface centroid: the torque origin
    length: float  # characteristic length: max distance of the part's vertices from center
    wrenches: np.ndarray  # (K, m, 6) primitive wrenches
    friction_coefficient: float
    cone_edges: int

    @property
    def count(self) -> int:
        return int(self.points.shape[0])


def part_center_and_length(mesh: ObjectMesh, faces: np.ndarray) -> tuple[np.ndarray, float]:
    """Area-weighted surface centroid of `faces` and the largest vertex distance from it."""
    triangles = mesh.vertices[mesh.faces[faces]]
    areas = face_areas(mesh)[faces]
    total = float(areas.sum())
    if not np.isfinite(total) or total <= 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "the grasped part has zero surface area")
    center = (triangles.mean(axis=1) * areas[:, None]).sum(axis=0) / total
    length = float(np.linalg.norm(triangles.reshape(-1, 3) - center, axis=1).max())
    return center, length


def handle_faces(segmented: SegmentedObject) -> np.ndarray:
    """Face indices of the chosen handle part; NO_HANDLE or an empty part raise GbcError."""
    label = segmented.handle_part
    if label == NO_HANDLE:
        raise GbcError(ErrorCode.NO_HANDLE, "no handle part chosen: run choose_handle first")
    faces = segmented.part_faces(label)
    if faces.size == 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"handle part {label} has no faces")
    return faces


def sample_candidates(
    mesh: ObjectMesh,
    faces: np.ndarray,
    count: int,
    mu: float,
    edges: int,
    seed: int,
) -> ContactCandidates:
    """`count` area-weighted contact candidates on `faces` of `mesh`, with their wrenches."""
    center, length = part_center_and_length(mesh, faces)
    if not length > 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "the grasped part is a single point")
    samples = sample_surface(mesh, count, seed, face_subset=faces)
    wrenches = primitive_wrenches(samples.points, samples.normals, mu, edges, center, length)
    return ContactCandidates(
        points=samples.points,
        normals=samples.normals,
        faces=samples.faces,
        center=center,
        length=length,
        wrenches=wrenches,
        friction_coefficient=float(mu),
        cone_edges=int(edges),
    )
