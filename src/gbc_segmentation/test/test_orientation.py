"""Visibility orientation: estimated normals turn outwards, also on thin walls and handles
where sign propagation along neighbours crosses from one side to the other."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.geometry import sample_surface
from gbc_objects.catalog import make_object
from gbc_segmentation.orientation import orient_by_visibility, sphere_directions


def _unsigned_cloud(points: np.ndarray):
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(20))
    return cloud


def _outward_share(name: str, count: int) -> float:
    samples = sample_surface(make_object(name, 0).mesh, count, seed=1)
    normals = orient_by_visibility(_unsigned_cloud(samples.points), 32, 20)
    return float(np.mean(np.einsum("ij,ij->i", normals, samples.normals) > 0.0))


def test_sphere_directions_are_unit_and_spread():
    directions = sphere_directions(32)
    assert np.allclose(np.linalg.norm(directions, axis=1), 1.0)
    # Evenly spread: no two closer than 20 degrees, and they balance out.
    cosines = directions @ directions.T - 2.0 * np.eye(32)
    assert cosines.max() < np.cos(np.radians(20.0))
    assert np.linalg.norm(directions.mean(axis=0)) < 0.05


def test_sphere_normals_all_point_outwards():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(3000, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    normals = orient_by_visibility(_unsigned_cloud(points), 32, 20)
    assert np.all(np.einsum("ij,ij->i", normals, points) > 0.9)


@pytest.mark.parametrize("name", ["pan", "spoon"])
def test_thin_walls_and_handles_face_outwards(name):
    # Both faces of the pan's wall and of the spoon's handle lie closer together than 20
    # neighbours reach; the true sampled normals tell each side apart.
    assert _outward_share(name, 6000) >= 0.95


def _box_surface(half: float, count: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """Points on a cube's surface and their outward normals."""
    points = rng.uniform(-half, half, (count, 3))
    axis = rng.integers(0, 3, count)
    side = np.where(rng.random(count) < 0.5, -1.0, 1.0)
    points[np.arange(count), axis] = side * half
    normals = np.zeros((count, 3))
    normals[np.arange(count), axis] = side
    return points, normals


def test_hidden_points_fall_back_to_facing_away_from_the_centre():
    # A small box inside a closed box: no viewpoint sees it and no seen point is among its
    # neighbours, so its normals take the fallback; the outer box is seen from outside.
    rng = np.random.default_rng(3)
    outer, outer_normals = _box_surface(1.0, 6000, rng)
    inner, inner_normals = _box_surface(0.3, 1500, rng)
    normals = orient_by_visibility(_unsigned_cloud(np.vstack([outer, inner])), 32, 20)
    agree = np.einsum("ij,ij->i", normals, np.vstack([outer_normals, inner_normals])) > 0.0
    assert agree[:6000].mean() > 0.97
    assert agree[6000:].mean() > 0.97
