"""Meshing an object's seen side from the depth image's pixel grid."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.camera import CameraIntrinsics, depth_to_points
from gbc_common.errors import ErrorCode, GbcError
from gbc_segmentation.depth_mesh import grid_mesh, pixel_footprint

CAMERA = CameraIntrinsics.from_fov(80, 60, 58.0)


def _flat_pixels(mask: np.ndarray) -> np.ndarray:
    return np.flatnonzero(mask.ravel())


def test_the_footprint_is_one_over_the_focal_length():
    grid = depth_to_points(np.full((CAMERA.height, CAMERA.width), 0.7), CAMERA)
    assert pixel_footprint(grid) == pytest.approx(1.0 / CAMERA.fx, rel=1e-9)


def test_a_plane_is_meshed_on_itself_facing_the_camera_within_the_vertex_budget():
    depth = np.full((CAMERA.height, CAMERA.width), 0.6)
    grid = depth_to_points(depth, CAMERA)
    mask = np.zeros(depth.shape, dtype=bool)
    mask[10:50, 20:70] = True  # 40 x 50 pixels
    mesh = grid_mesh(grid, _flat_pixels(mask), 10000, 4.0)
    assert mesh.vertex_count == 40 * 50 and mesh.face_count == 2 * 39 * 49
    np.testing.assert_allclose(mesh.vertices[:, 2], 0.6)
    corners = mesh.vertices[mesh.faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert np.all(np.einsum("ij,ij->i", normals, corners.mean(axis=1)) < 0)  # towards the origin
    coarse = grid_mesh(grid, _flat_pixels(mask), 500, 4.0)
    assert coarse.vertex_count <= 500 and coarse.vertex_count >= 0.4 * 500
    # Only the object's pixels become vertices.
    rows = np.round(mesh.vertices[:, 1] / 0.6 * CAMERA.fy + CAMERA.cy).astype(int)
    cols = np.round(mesh.vertices[:, 0] / 0.6 * CAMERA.fx + CAMERA.cx).astype(int)
    assert mask[rows, cols].all()


def test_no_triangle_spans_a_depth_jump_and_specks_are_dropped():
    depth = np.full((CAMERA.height, CAMERA.width), 0.5)
    depth[:, 40:] = 0.8  # a step: an occluding edge between columns 39 and 40
    depth[2, 2] = 0.3  # one flying pixel, far from the rest in depth
    grid = depth_to_points(depth, CAMERA)
    mesh = grid_mesh(grid, np.arange(depth.size), 100000, 4.0)
    corners = mesh.vertices[mesh.faces]
    spans = corners[..., 2].max(axis=1) - corners[..., 2].min(axis=1)
    assert spans.max() < 1e-9  # every triangle lies on one side of the step
    assert {0.5, 0.8} == set(np.round(np.unique(mesh.vertices[:, 2]), 6))  # the speck is gone
    assert mesh.face_count > 2 * (CAMERA.height - 1) * (CAMERA.width - 2) * 0.9


def test_smoothing_takes_out_depth_noise_and_keeps_the_surface():
    rng = np.random.default_rng(0)
    depth = 0.6 + rng.normal(0.0, 0.002, (CAMERA.height, CAMERA.width))
    grid = depth_to_points(depth, CAMERA)
    raw = grid_mesh(grid, np.arange(depth.size), 100000, 4.0)
    smooth = grid_mesh(grid, np.arange(depth.size), 100000, 4.0, smoothing=10)
    inner = np.abs(smooth.vertices[:, 0]) < 0.15  # away from the open rim
    assert np.std(smooth.vertices[inner, 2]) < 0.5 * np.std(raw.vertices[inner, 2])
    assert abs(np.mean(smooth.vertices[inner, 2]) - 0.6) < 5e-4


def test_too_few_pixels_are_refused_naming_the_count():
    grid = depth_to_points(np.full((CAMERA.height, CAMERA.width), 0.6), CAMERA)
    with pytest.raises(GbcError) as error:
        grid_mesh(grid, np.array([5, 6]), 1000, 4.0)
    assert error.value.code == ErrorCode.DEGENERATE_GEOMETRY and "2 valid pixels" in str(error.value)
