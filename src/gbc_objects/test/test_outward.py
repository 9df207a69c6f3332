"""outward_oriented: an inside-out closed or nearly closed mesh is detected by the sign of
its enclosed volume and fixed by reversing every face's winding (face order kept); an
outward mesh and an open, ambiguous sheet are left as they are."""

from __future__ import annotations

import glob
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gbc_common.geometry import face_areas, face_normals, outward_oriented
from gbc_common.meshio import load_labelled, load_mesh
from gbc_common.model import ObjectMesh
from gbc_objects import catalog, make_object

SHARED = Path(__file__).resolve().parents[4] / "shared" / "data"


def _sphere(subdivisions: int = 3, radius: float = 0.05, centre=(0.0, 0.0, 0.0)) -> ObjectMesh:
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return ObjectMesh(sphere.vertices + np.asarray(centre), sphere.faces, object_id="sphere")


def _inside_out(mesh: ObjectMesh) -> ObjectMesh:
    return ObjectMesh(mesh.vertices, mesh.faces[:, ::-1], mesh.object_id, mesh.frame_id)


def _radially_outward(mesh: ObjectMesh, centre) -> np.ndarray:
    """Dot of each face normal with the direction from `centre` to the face."""
    centroids = mesh.vertices[mesh.faces].mean(axis=1) - np.asarray(centre)
    return np.einsum("ij,ij->i", face_normals(mesh), centroids)


def _assert_fixed(original: ObjectMesh) -> None:
    fixed, flipped = outward_oriented(_inside_out(original))
    assert flipped
    # Same faces in the same order, each wound as the outward original.
    np.testing.assert_array_equal(np.sort(fixed.faces, axis=1), np.sort(original.faces, axis=1))
    np.testing.assert_allclose(face_normals(fixed), face_normals(original), atol=1e-12)
    assert fixed.object_id == original.object_id


@pytest.mark.parametrize("centre", [(0.0, 0.0, 0.0), (3.0, -2.0, 0.5)])
def test_an_inside_out_sphere_is_detected_and_fixed_anywhere(centre):
    sphere = _sphere(centre=centre)
    assert (_radially_outward(_inside_out(sphere), centre) < 0).all()
    _assert_fixed(sphere)
    fixed, _ = outward_oriented(_inside_out(sphere))
    assert (_radially_outward(fixed, centre) > 0).all()


def test_an_outward_mesh_is_returned_untouched():
    sphere = _sphere()
    same, flipped = outward_oriented(sphere)
    assert not flipped and same is sphere


@pytest.mark.parametrize("name", catalog())
def test_every_library_object_is_outward_and_its_inside_out_copy_is_fixed(name):
    mesh = make_object(name, target_vertices=700).mesh
    assert not outward_oriented(mesh)[1]
    _assert_fixed(mesh)


@pytest.mark.skipif(not SHARED.is_dir(), reason="shared data not present")
def test_real_meshes_open_ones_included_are_outward_and_their_inside_out_copies_fixed():
    meshes = [load_labelled(p).mesh for p in sorted(glob.glob(str(SHARED / "objects" / "*.npz")))]
    meshes += [load_mesh(p) for p in sorted(glob.glob(str(SHARED / "psb-dev" / "*.ply")))]
    assert len(meshes) >= 30
    for mesh in meshes:
        assert not outward_oriented(mesh)[1], mesh.object_id
        assert outward_oriented(_inside_out(mesh))[1], mesh.object_id


def test_a_nearly_closed_inside_out_sphere_is_fixed():
    sphere = _sphere()
    top = sphere.vertices[sphere.faces].mean(axis=1)[:, 2] > 0.045  # a small hole at the pole
    holed = ObjectMesh(sphere.vertices, sphere.faces[~top])
    assert top.any() and outward_oriented(_inside_out(holed))[1]


@pytest.mark.parametrize("wound_in", [False, True])
def test_an_open_half_sphere_is_left_alone_either_way(wound_in):
    sphere = _sphere()
    upper = sphere.vertices[sphere.faces].mean(axis=1)[:, 2] > 0
    half = ObjectMesh(sphere.vertices, sphere.faces[upper])
    half = _inside_out(half) if wound_in else half
    same, flipped = outward_oriented(half)
    assert not flipped and same is half


def test_a_hollow_ball_keeps_its_inward_wound_cavity():
    outer, inner = _sphere(radius=0.05), _inside_out(_sphere(radius=0.04))
    hollow = ObjectMesh(
        np.vstack([outer.vertices, inner.vertices]),
        np.vstack([outer.faces, inner.faces + outer.vertex_count]),
    )
    assert not outward_oriented(hollow)[1]
    fixed, flipped = outward_oriented(_inside_out(hollow))
    assert flipped
    np.testing.assert_allclose(face_normals(fixed), face_normals(hollow), atol=1e-12)


def test_flat_and_degenerate_meshes_are_left_alone():
    square = ObjectMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    assert not outward_oriented(square)[1] and not outward_oriented(_inside_out(square))[1]
    # Random triangles enclose nothing: their volume is noise against the open area.
    for seed in range(5):
        soup = ObjectMesh(np.random.default_rng(seed).random((300, 3)), np.arange(300).reshape(-1, 3))
        assert face_areas(soup).sum() > 0
        assert not outward_oriented(soup)[1] and not outward_oriented(_inside_out(soup))[1]
