"""The hidden side of a one-view object, completed by its parts' fitted superquadrics.

A depth camera sees one side of an object. Each part's superquadric, fitted to that side,
models the whole part; the completion keeps the pieces of its surface that the camera
could not have seen and drops those in seen free space:
- a superquadric face is hidden when the camera's ray to it meets the seen surface at
  least `free_space_margin` before reaching it (it lies behind what was seen);
- a face whose ray meets nothing seen, or meets the seen surface only behind (or within
  the margin of) the face, lies where the camera looked through empty space, or at the
  silhouette's uncertain edge: it is dropped;
- a fit with more than `max_free_share` of its surface in seen free space (farther than
  the margin in front of the seen surface, or beside its silhouette) is a fit that the
  free space refutes: its part gets no completion at all.
The completed object is the seen mesh, its faces first and unchanged, followed by the kept
faces, each labelled with its part: contacts on faces below `seen_faces` are on seen
surface.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_areas
from gbc_common.model import HiddenSide, ObjectMesh, SegmentedObject
from gbc_common.rays import RayScene
from gbc_superquadric.mesh import superquadric_mesh


@dataclass
class CompletedObject:
    segmented: SegmentedObject  # the seen faces first, then the completing ones
    seen_faces: int  # faces [0, seen_faces) are the seen mesh's
    completed_faces: int  # faces added on the hidden side
    crossing_parts: list[int] = field(default_factory=list)  # fits in seen free space: not completed

    def seen(self, face: int) -> bool:
        """Whether mesh face `face` is seen surface (not a completing superquadric face)."""
        return 0 <= face < self.seen_faces


def face_sides(seen: RayScene, vertices: np.ndarray, faces: np.ndarray, camera_origin: np.ndarray,
               free_space_margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Masks of `faces` (of `vertices`, the seen mesh's frame) (hidden, in free space) from
    the camera at `camera_origin`: hidden at least `free_space_margin` behind the seen
    mesh; in free space when the camera's ray to it meets no seen surface, or meets it
    more than the margin behind the face (the camera looked through it)."""
    centres = vertices[faces].mean(axis=1)
    offsets = centres - camera_origin
    distance = np.linalg.norm(offsets, axis=1)
    directions = offsets / np.maximum(distance, 1e-12)[:, None]
    hits, _ = seen.first_hits(np.broadcast_to(camera_origin, centres.shape), directions)
    hidden = np.isfinite(hits) & (hits < distance - free_space_margin)
    free = ~np.isfinite(hits) | (hits > distance + free_space_margin)
    return hidden, free


def hidden_side(segmented: SegmentedObject, camera_origin: np.ndarray, free_space_margin: float,
                resolution: int, max_free_share: float = 1.0) -> HiddenSide:
    """The faces each fitted part of `segmented` (seen from `camera_origin`, its mesh's
    frame) adds on the side the camera could not see, labelled with the part. A fit with
    more than `max_free_share` of its surface area in seen free space crosses what the
    camera saw empty: it describes no hidden side, and its part is listed as refuted."""
    if free_space_margin < 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER,
                       f"free_space_margin must be >= 0, got {free_space_margin}")
    camera_origin = np.asarray(camera_origin, dtype=np.float64).reshape(3)
    mesh = segmented.mesh
    seen = RayScene(mesh.vertices, mesh.faces)  # built once, for every part's rays
    vertices, faces = [np.zeros((0, 3))], [np.zeros((0, 3), dtype=np.int64)]
    labels = [np.zeros(0, dtype=np.int64)]
    offset = 0
    crossing: list[int] = []
    for part in segmented.parts:
        if part.superquadric is None or part.superquadric.degenerate:
            continue
        part_vertices, part_faces = superquadric_mesh(part.superquadric, resolution)
        keep, free = face_sides(seen, part_vertices, part_faces, camera_origin, free_space_margin)
        areas = face_areas(ObjectMesh(part_vertices, part_faces))
        if areas[free].sum() > max_free_share * areas.sum():
            crossing.append(part.label)
            continue
        if not keep.any():
            continue
        vertices.append(part_vertices)
        faces.append(part_faces[keep] + offset)
        labels.append(np.full(int(keep.sum()), part.label, dtype=np.int64))
        offset += part_vertices.shape[0]
    return HiddenSide(np.concatenate(vertices), np.concatenate(faces), np.concatenate(labels), crossing)


def complete_hidden_side(segmented: SegmentedObject, camera_origin: np.ndarray,
                         free_space_margin: float, resolution: int,
                         max_free_share: float = 1.0) -> CompletedObject:
    """`segmented` with its `hidden_side` (as `hidden_side` makes it) added after its seen faces."""
    hidden = hidden_side(segmented, camera_origin, free_space_margin, resolution, max_free_share)
    with_hidden = dataclasses.replace(segmented, hidden_side=hidden)
    return CompletedObject(with_hidden.completed(), segmented.mesh.face_count, hidden.face_count,
                           hidden.refuted_parts)
