"""cloud_to_mesh: a sphere cloud becomes a sphere mesh; thin noisy walls stay whole (the
offset reconstruction closes their holes) while rims and closed surfaces keep the plain
one; degenerate clouds raise."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import GbcError
from gbc_common.geometry import bounding_diagonal, face_areas, sample_surface
from gbc_objects.catalog import make_object
from gbc_segmentation import CloudToMeshParams, cloud_to_mesh
from gbc_segmentation.cleanup import open_boundary_length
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


def test_the_reconstructions_heap_goes_back_to_the_system_whatever_the_outcome(monkeypatch):
    import gbc_segmentation.cloud as cloud

    released = []
    monkeypatch.setattr(cloud, "release_freed_memory", lambda: released.append(True))
    cloud_to_mesh(_sphere_cloud(2000, 0.05, 2))
    assert released == [True]
    with pytest.raises(GbcError):
        cloud_to_mesh(np.eye(3))
    assert released == [True, True]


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


NO_OFFSET = CloudToMeshParams(outward_offset=0.0)


def test_open_boundary_length_of_a_square_sheet_is_its_perimeter():
    vertices = np.array([[0.0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [1, 0.5, 0]])
    faces = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    assert open_boundary_length(vertices, faces) == pytest.approx(6.0)
    # Closed: a tetrahedron has no open edge.
    tetrahedron = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])
    assert open_boundary_length(vertices[:4], tetrahedron) == 0.0


def test_a_thin_noisy_pan_wall_comes_back_whole_from_the_offset_points():
    pan = make_object("pan", 7).mesh
    diagonal = pan.bounding_box_diagonal()
    samples = sample_surface(pan, 8000, seed=1)
    rng = np.random.default_rng(1)
    points = samples.points + rng.normal(0.0, 0.005 * diagonal, samples.points.shape)
    truth_area = face_areas(pan).sum()
    # Without the offset the two sides' opposite normals cancel: a holed sheet.
    plain = cloud_to_mesh(points, None, NO_OFFSET)
    assert face_areas(plain).sum() < 0.9 * truth_area
    assert open_boundary_length(plain.vertices, plain.faces) > 3.0 * diagonal
    # By default the holes trigger the offset reconstruction, which closes them: both sides
    # of the wall come back, about the true area.
    mesh = cloud_to_mesh(points)
    assert face_areas(mesh).sum() == pytest.approx(truth_area, rel=0.1)
    assert open_boundary_length(mesh.vertices, mesh.faces) < 2.0 * diagonal


def test_surfaces_without_holes_keep_the_plain_reconstruction():
    # Closed: nothing to close, the offset is never tried.
    sphere = _sphere_cloud(4000, 0.05, 0)
    plain_sphere = cloud_to_mesh(sphere, None, NO_OFFSET)
    np.testing.assert_array_equal(cloud_to_mesh(sphere).vertices, plain_sphere.vertices)
    # A noisy half sphere's rim is open boundary (over two diagonals) that the offset
    # cannot close: its surface is rejected and the plain one kept.
    half = _sphere_cloud(6000, 0.05, 1)
    half = half[half[:, 2] > 0]
    diagonal = bounding_diagonal(half)
    noise = 0.005 * diagonal
    half = half + np.random.default_rng(3).normal(0.0, noise, half.shape)
    plain = cloud_to_mesh(half, None, NO_OFFSET)
    assert open_boundary_length(plain.vertices, plain.faces) > 2.0 * diagonal
    np.testing.assert_array_equal(cloud_to_mesh(half).vertices, plain.vertices)


def test_the_offset_points_move_out_by_about_the_scan_noise():
    # The offset reconstruction's points: a noisy sphere's, moved along their outward
    # normals by outward_offset (1) x the estimated noise, which is about the true one.
    import open3d as o3d

    from gbc_segmentation.cloud import _offset_outwards, estimate_outward_normals, scan_noise

    sphere = _sphere_cloud(6000, 0.05, 2)
    noise = 0.005 * bounding_diagonal(sphere)
    sphere = sphere + np.random.default_rng(4).normal(0.0, noise, sphere.shape)
    params = CloudToMeshParams()
    normals = estimate_outward_normals(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sphere)), params)
    assert 0.5 * noise < scan_noise(sphere, normals, params.normal_neighbours) < 1.5 * noise
    moved = _offset_outwards(sphere, normals, params)
    growth = np.linalg.norm(moved, axis=1).mean() - np.linalg.norm(sphere, axis=1).mean()
    assert 0.5 * noise < growth < 1.5 * noise


def _counting_poisson(monkeypatch, deadline=None, cancel_at: int = 0) -> list:
    """Count open3d's Poisson solves (the step a deadline cannot interrupt), the depth of
    each; with `deadline`, cancel it while solve number `cancel_at` (from 1) runs."""
    import open3d as o3d

    solves: list = []
    solve = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson

    def counted(*args, **kwargs):
        solves.append(kwargs.get("depth"))
        if deadline is not None and len(solves) == cancel_at:
            deadline.cancel()
        return solve(*args, **kwargs)

    monkeypatch.setattr(o3d.geometry.TriangleMesh, "create_from_point_cloud_poisson", counted)
    return solves


@pytest.mark.parametrize("cancelled", [True, False], ids=["cancelled", "expired"])
def test_an_ended_deadline_stops_before_any_reconstruction(monkeypatch, cancelled):
    import time

    from gbc_common.deadline import Deadline
    from gbc_common.errors import ErrorCode

    solves = _counting_poisson(monkeypatch)
    deadline = Deadline(1e-6)
    if cancelled:
        deadline.cancel()
    time.sleep(1e-3)
    with pytest.raises(GbcError) as error:
        cloud_to_mesh(_sphere_cloud(2000, 0.05, 0), None, CloudToMeshParams(), deadline)
    assert error.value.code is (ErrorCode.CANCELED if cancelled else ErrorCode.TIMEOUT)
    assert error.value.stage == "cloud_to_mesh"
    assert solves == []


def test_a_cancel_during_a_reconstruction_stops_before_the_next(monkeypatch):
    # The fine solve is cancelled while it runs: neither the coarse solve nor the offset
    # reconstruction follows, and the stop is not taken for a failed depth.
    from gbc_common.deadline import Deadline
    from gbc_common.errors import ErrorCode

    deadline = Deadline.never()
    solves = _counting_poisson(monkeypatch, deadline, cancel_at=1)
    sphere = _sphere_cloud(2000, 0.05, 0)
    with pytest.raises(GbcError) as error:
        cloud_to_mesh(sphere, sphere / 0.05, CloudToMeshParams(), deadline)
    assert error.value.code is ErrorCode.CANCELED
    assert solves == [CloudToMeshParams().fine_poisson_depth]


def test_a_cancel_stops_the_orientation_between_viewpoints(monkeypatch):
    import open3d as o3d

    from gbc_common.deadline import Deadline
    from gbc_common.errors import ErrorCode

    deadline = Deadline.never()
    passes: list = []

    def hidden_point_removal(self, *args):
        passes.append(1)
        deadline.cancel()
        return solve(self, *args)

    solve = o3d.geometry.PointCloud.hidden_point_removal
    monkeypatch.setattr(o3d.geometry.PointCloud, "hidden_point_removal", hidden_point_removal)
    solves = _counting_poisson(monkeypatch)
    with pytest.raises(GbcError) as error:
        cloud_to_mesh(_sphere_cloud(2000, 0.05, 0), None, CloudToMeshParams(), deadline)
    assert error.value.code is ErrorCode.CANCELED
    assert len(passes) == 1 and solves == []


def test_a_cancel_during_the_offset_reconstruction_is_no_fallback_to_the_plain_surface(monkeypatch):
    # A failed offset reconstruction falls back to the plain surface; a cancelled one stops.
    import gbc_segmentation.cloud as cloud
    from gbc_common.deadline import Deadline
    from gbc_common.errors import ErrorCode

    deadline = Deadline.never()
    # The plain surface takes one solve (the fine depth); the offset one is the second.
    solves = _counting_poisson(monkeypatch, deadline, cancel_at=2)
    monkeypatch.setattr(cloud, "open_boundary_length", lambda *_: 100.0)  # holed: offset tried
    sphere = _sphere_cloud(2000, 0.05, 0)
    with pytest.raises(GbcError) as error:
        cloud_to_mesh(sphere, sphere / 0.05, CloudToMeshParams(), deadline)
    assert error.value.code is ErrorCode.CANCELED
    assert len(solves) == 2
