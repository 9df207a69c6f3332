"""Completing a one-view object's hidden side with its fitted superquadrics."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric
from gbc_superquadric.completion import complete_hidden_side
from gbc_superquadric.mesh import superquadric_mesh

CAMERA = np.zeros(3)
RADIUS = 0.05
CENTRE = np.array([0.0, 0.0, 0.5])


def _sphere(centre=CENTRE, radius=RADIUS) -> Superquadric:
    return Superquadric(a1=radius, a2=radius, a3=radius, e1=1.0, e2=1.0, position=centre)


def _front_half(sphere: Superquadric) -> ObjectMesh:
    """The faces of the sphere's mesh the camera sees (facing it)."""
    vertices, faces = superquadric_mesh(sphere, 24)
    corners = vertices[faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    facing = np.einsum("ij,ij->i", normals, corners.mean(axis=1) - CAMERA) < 0
    return ObjectMesh(vertices, faces[facing], "ball", "camera")


def _seen_object(fitted: Superquadric, seen: ObjectMesh) -> SegmentedObject:
    return SegmentedObject(seen, np.full(seen.face_count, 3), [Part(3, seen.face_count, 1.0, fitted)], 3)


def _near_root(points: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Distance from the camera to the sphere's front surface along the ray to each point
    (ray-sphere intersection, the near root; nan where the ray misses)."""
    direction = points / np.linalg.norm(points, axis=1, keepdims=True)
    b = direction @ centre
    disc = b**2 - (centre @ centre - radius**2)
    return np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0.0)), np.nan)


def test_the_hidden_half_is_added_behind_the_seen_surface_and_labelled_with_its_part():
    sphere = _sphere()
    seen = _front_half(sphere)
    completed = complete_hidden_side(_seen_object(sphere, seen), CAMERA, 0.003, 16)
    mesh = completed.segmented.mesh
    assert completed.seen_faces == seen.face_count and completed.completed_faces > 0
    np.testing.assert_array_equal(mesh.faces[: seen.face_count], seen.faces)  # seen faces first, kept
    added = mesh.vertices[mesh.faces[seen.face_count:]].mean(axis=1)
    assert np.all(completed.segmented.face_labels[seen.face_count:] == 3)
    # Every added face lies behind the true front surface along its camera ray, by the margin.
    front = _near_root(added, CENTRE, RADIUS)
    assert np.all(np.isfinite(front))
    assert np.all(np.linalg.norm(added, axis=1) > front + 0.003 - 1e-4)
    # And together they are most of the back hemisphere (the silhouette's rim is dropped).
    vertices, faces = superquadric_mesh(sphere, 16)
    centres = vertices[faces].mean(axis=1)
    back = (centres - CENTRE) @ CENTRE > 0.3 * RADIUS * np.linalg.norm(CENTRE)
    assert completed.completed_faces >= 0.9 * back.sum()
    assert completed.seen(0) and not completed.seen(seen.face_count)


def test_superquadric_surface_in_seen_free_space_is_dropped():
    """A fit that bulges out beside the seen surface (where the camera looked past it) and in
    front of it keeps nothing of that: only faces whose ray meets the seen surface first."""
    seen = _front_half(_sphere())
    too_big = _sphere(CENTRE + np.array([0.03, 0.0, -0.02]), 1.6 * RADIUS)
    completed = complete_hidden_side(_seen_object(too_big, seen), CAMERA, 0.003, 16)
    added = completed.segmented.mesh.vertices[completed.segmented.mesh.faces[seen.face_count:]].mean(axis=1)
    front = _near_root(added, CENTRE, RADIUS)  # the seen surface along each kept face's ray
    assert np.all(np.isfinite(front)), "a kept face lies outside the seen silhouette"
    assert np.all(np.linalg.norm(added, axis=1) > front)
    assert completed.crossing_parts == []  # every share allowed (max_free_share 1)
    refuted = complete_hidden_side(_seen_object(too_big, seen), CAMERA, 0.003, 16, max_free_share=0.35)
    assert refuted.crossing_parts == [3] and refuted.completed_faces == 0


def test_a_fit_that_matches_the_seen_side_is_not_refuted_by_the_free_space():
    sphere = _sphere()
    completed = complete_hidden_side(_seen_object(sphere, _front_half(sphere)), CAMERA, 0.003, 16,
                                     max_free_share=0.35)
    assert completed.crossing_parts == [] and completed.completed_faces > 0


def test_a_part_without_a_fit_adds_nothing_and_a_negative_margin_is_refused():
    seen = _front_half(_sphere())
    bare = SegmentedObject(seen, np.zeros(seen.face_count), [Part(0, seen.face_count, 1.0, None)], 0)
    completed = complete_hidden_side(bare, CAMERA, 0.003, 16)
    assert completed.completed_faces == 0 and completed.segmented.mesh.face_count == seen.face_count
    with pytest.raises(GbcError) as error:
        complete_hidden_side(bare, CAMERA, -0.001, 16)
    assert error.value.code == ErrorCode.INVALID_PARAMETER and "free_space_margin" in str(error.value)
