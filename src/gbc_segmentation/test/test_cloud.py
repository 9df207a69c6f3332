"""cloud_to_mesh: a sphere cloud becomes a sphere mesh; thin noisy walls stay whole;
degenerate clouds raise."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import GbcError
from gbc_common.geometry import face_areas, sample_surface
from gbc_common.objects.catalog import make_object
from gbc_segmentation import CloudToMeshParams, cloud_to_mesh
from gbc_segmentation.cleanup import boundary_edges
from gbc_segmentation.cloud import scan_noise


def _sphere_cloud(count: int, radius: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(count, 3))
    return radius * directions / np.linalg.norm(directions, axis=1, keepdims=True)


def test_sphere_cloud_meshes_onto_the_sphere():
    points = _sphere_cloud(4000, 0.05, 0)
    mesh = cloud_to_mesh(points)
    radii = np.linalg.norm(mesh.vertices, axis=1)
    assert np.abs(radii - 0.05).max() < 0.005
    # The surface covers the whole sphere: area close to 4 pi r^2.
    v = mesh.vertices[mesh.faces]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum()
    assert area == pytest.approx(4 * np.pi * 0.05**2, rel=0.05)


def test_half_sphere_is_not_closed_by_a_balloon():
    points = _sphere_cloud(6000, 0.05, 1)
    points = points[points[:, 2] > 0]
    mesh = cloud_to_mesh(points)
    # Nothing of the reconstruction may lie far below the points' support.
    assert mesh.vertices[:, 2].min() > -0.01


@pytest.mark.parametrize(
    "points",
    [np.zeros((0, 3)), np.eye(3), np.outer(np.linspace(0, 1, 100), [1.0, 2.0, 3.0])],
    ids=["empty", "three", "collinear"],
)
def test_degenerate_clouds_raise(points):
    with pytest.raises(GbcError):
        cloud_to_mesh(points)


def test_planar_cloud_raises():
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.random((500, 2)), np.zeros(500)])
    with pytest.raises(GbcError, match="planar"):
        cloud_to_mesh(points)


def test_nan_points_are_dropped_and_normals_checked():
    points = _sphere_cloud(3000, 0.05, 2)
    with pytest.raises(GbcError, match="normals"):
        cloud_to_mesh(points, np.ones((10, 3)))
    points[:5] = np.nan
    mesh = cloud_to_mesh(points, points / 0.05, CloudToMeshParams(smoothing_iterations=0))
    assert np.isfinite(mesh.vertices).all()


def test_fine_depth_is_kept_only_while_it_is_not_creased():
    points = _sphere_cloud(4000, 0.05, 2)
    coarse = cloud_to_mesh(points, None, CloudToMeshParams(fine_poisson_depth=0))
    # A clean sphere has no concave creases: the finer octree is used (more vertices).
    fine = cloud_to_mesh(points, None, CloudToMeshParams(fine_poisson_depth=7))
    assert fine.vertex_count > coarse.vertex_count
    # With no creases tolerated at all and a tiny crease angle, it falls back to the coarse.
    strict = CloudToMeshParams(fine_poisson_depth=7, max_crease_fraction=0.0, crease_angle=1.0)
    assert cloud_to_mesh(points, None, strict).vertex_count == coarse.vertex_count


def test_scan_noise_is_the_spread_about_the_surface_not_a_wall_thickness():
    rng = np.random.default_rng(30)
    sphere = _sphere_cloud(6000, 0.05, 3)
    normals = sphere / 0.05
    noisy = sphere + rng.normal(0.0, 0.0005, sphere.shape)
    assert scan_noise(noisy, normals, 30) == pytest.approx(0.0005, rel=0.25)
    assert scan_noise(sphere, normals, 30) < 0.0001
    # The two faces of a clean 2 mm plate, facing away from each other: each point's
    # neighbours on the far face must not count, or the noise would read about 1 mm.
    face = np.column_stack([rng.random((3000, 2)) * 0.1, np.zeros(3000)])
    plate = np.vstack([face, face + np.array([0.0, 0.0, 0.002])])
    plate_normals = np.repeat([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], 3000, axis=0)
    assert scan_noise(plate, plate_normals, 30) < 0.0001


def _hole_length(mesh) -> float:
    """Total length of the edges that bound only one face."""
    ends = mesh.vertices[boundary_edges(mesh.faces, mesh.vertex_count)]
    return float(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1).sum())


def test_outward_offset_keeps_a_thin_noisy_pan_wall_whole():
    pan = make_object("pan", 7).mesh
    diagonal = pan.bounding_box_diagonal()
    samples = sample_surface(pan, 8000, seed=1)
    rng = np.random.default_rng(1)
    points = samples.points + rng.normal(0.0, 0.005 * diagonal, samples.points.shape)
    truth_area = face_areas(pan).sum()
    offset = cloud_to_mesh(points, None, CloudToMeshParams(outward_offset=1.0))
    # Both sides of the wall come back: about the true area and hardly any holes.
    assert face_areas(offset).sum() == pytest.approx(truth_area, rel=0.1)
    assert _hole_length(offset) < 2.0 * diagonal
    # Without the offset the two sides' opposite normals cancel: a holed sheet.
    plain = cloud_to_mesh(points)
    assert face_areas(plain).sum() < 0.9 * truth_area
    assert _hole_length(plain) > 3.0 * diagonal
