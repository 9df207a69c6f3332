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

from gbc_common.geometry import face_areas
from gbc_common.model import HiddenSide, ObjectMesh, SegmentedObject
from gbc_superquadric.free_space import SeenFreeSpace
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


def face_sides(free_space: SeenFreeSpace, vertices: np.ndarray, faces: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Masks of `faces` (of `vertices`, the seen mesh's frame) (hidden, in free space) by
    their centres (`SeenFreeSpace.sides`): hidden at least the margin behind the seen
    mesh; in free space when the camera's ray meets no seen surface, or meets it more than
    the margin behind the face (the camera looked through it)."""
    return free_space.sides(vertices[faces].mean(axis=1))


def hidden_side(segmented: SegmentedObject, free_space: SeenFreeSpace, resolution: int,
                max_free_share: float = 1.0) -> HiddenSide:
    """The faces each fitted part of `segmented` (its mesh seen as `free_space` says)
    adds on the side the camera could not see, labelled with the part. A fit with more
    than `max_free_share` of its surface area in seen free space crosses what the camera
    saw empty: it describes no hidden side, and its part is listed as refuted."""
    vertices, faces = [np.zeros((0, 3))], [np.zeros((0, 3), dtype=np.int64)]
    labels = [np.zeros(0, dtype=np.int64)]
    offset = 0
    crossing: list[int] = []
    for part in segmented.parts:
        if part.superquadric is None or part.superquadric.degenerate:
            continue
        part_vertices, part_faces = superquadric_mesh(part.superquadric, resolution)
        keep, free = face_sides(free_space, part_vertices, part_faces)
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
    """`segmented`, seen from `camera_origin` (its mesh's frame), with its hidden side (as
    `hidden_side` makes it) added after its seen faces."""
    free_space = SeenFreeSpace(segmented.mesh, camera_origin, free_space_margin)
    hidden = hidden_side(segmented, free_space, resolution, max_free_share)
    with_hidden = dataclasses.replace(segmented, hidden_side=hidden)
    return CompletedObject(with_hidden.completed(), segmented.mesh.face_count, hidden.face_count,
                           hidden.refuted_parts)
