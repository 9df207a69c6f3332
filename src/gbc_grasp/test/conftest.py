"""Test objects (trimesh): a two-part object with a cylinder handle, a flat patch, random
contacts on an ellipsoid; exposed as fixtures."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_common.model import ObjectMesh, Part, SegmentedObject


def two_part_object(handle_radius: float = 0.015, handle_length: float = 0.12,
                    sections: int = 24) -> SegmentedObject:
    """Body (label 0, a box) and a separate cylinder handle (label 1) beside it."""
    body = trimesh.creation.box(extents=(0.08, 0.08, 0.1))
    handle = trimesh.creation.cylinder(radius=handle_radius, height=handle_length,
                                       sections=sections)
    handle.apply_translation((0.1, 0.0, 0.0))
    vertices = np.vstack([body.vertices, handle.vertices])
    faces = np.vstack([body.faces, handle.faces + len(body.vertices)])
    labels = np.r_[np.zeros(len(body.faces)), np.ones(len(handle.faces))].astype(int)
    mesh = ObjectMesh(vertices=vertices, faces=faces, object_id="two_part")
    parts = [Part(label=0, face_count=len(body.faces)), Part(label=1, face_count=len(handle.faces))]
    return SegmentedObject(mesh=mesh, face_labels=labels, parts=parts, handle_part=1)


def flat_object() -> SegmentedObject:
    """An open flat square (two triangles) as the handle: one-sided, never force-closure."""
    vertices = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    mesh = ObjectMesh(vertices=vertices, faces=faces, object_id="flat")
    return SegmentedObject(mesh=mesh, face_labels=[0, 0], parts=[Part(0, 2)], handle_part=0)


def random_sphere_contacts(rng: np.random.Generator, count: int,
                           axes: tuple[float, float, float] = (1.0, 0.6, 0.4)
                           ) -> tuple[np.ndarray, np.ndarray]:
    """`count` random points on an ellipsoid with their outward unit normals."""
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    a = np.asarray(axes)
    points = direction * a
    normals = points / a**2
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return points, normals


@pytest.fixture
def two_part() -> SegmentedObject:
    return two_part_object()


@pytest.fixture
def flat() -> SegmentedObject:
    return flat_object()


@pytest.fixture
def sphere_contacts():
    return random_sphere_contacts
