"""A depth view split into the objects standing on its table (gbc_segmentation.scene)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_common.camera import look_at
from gbc_common.errors import ErrorCode, GbcError
from gbc_segmentation.params import CloudToMeshParams
from gbc_segmentation.scene import mesh_seen_sides, split_scene

CAMERA = look_at(np.array([0.05, -0.55, 0.45]), np.array([0.0, 0.0, 0.05]))


def _view(objects: list[trimesh.Trimesh], rng: np.random.Generator, table_side: float = 0.8,
          noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """World points of a table (z = 0) and of the objects' surfaces, in the camera's optical
    frame, with each point's truth: -1 the table, else the object's index."""
    grid = np.linspace(-table_side / 2, table_side / 2, 160)
    table = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)
    world = [np.c_[table, np.zeros(len(table))]]
    truth = [np.full(len(table), -1)]
    for index, mesh in enumerate(objects):
        surface = mesh.sample(4000, seed=int(rng.integers(1 << 31)))
        world.append(surface)
        truth.append(np.full(len(surface), index))
    world, truth = np.concatenate(world), np.concatenate(truth)
    world = world + rng.normal(0.0, noise, world.shape) if noise else world
    inverse = np.linalg.inv(CAMERA)
    return world @ inverse[:3, :3].T + inverse[:3, 3], truth


def _box(extents, centre_xy) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation((centre_xy[0], centre_xy[1], extents[2] / 2))
    return box


def _scene(noise: float = 0.0):
    rng = np.random.default_rng(7)
    objects = [_box((0.06, 0.06, 0.15), (0.12, 0.05)), _box((0.08, 0.05, 0.06), (-0.15, 0.0)),
               trimesh.creation.cylinder(radius=0.03, height=0.1).apply_translation((0.0, 0.15, 0.05))]
    return _view(objects, rng, noise=noise)


def test_each_object_on_the_table_is_one_cluster_named_left_to_right() -> None:
    points, truth = _scene(noise=0.002)
    height = points @ CAMERA[:3, :3].T[:, 2] + CAMERA[2, 3]  # world z
    split = split_scene(points, "view_3")
    assert len(split.objects) == 3
    assert [o.object_id for o in split.objects] == ["view_3/object_0", "view_3/object_1", "view_3/object_2"]
    columns = [np.median(o.points[:, 0] / o.points[:, 2]) for o in split.objects]
    assert columns == sorted(columns)
    for found in split.objects:
        # Every point of a cluster comes from one object, and it holds that object's points
        # but its foot (within above_plane of the table, which goes with the table).
        labels = truth[found.indices]
        assert (labels >= 0).all(), "table points in an object"
        assert len(set(labels.tolist())) == 1
        standing = (truth == labels[0]) & (height > 0.015)
        assert np.isin(np.flatnonzero(standing), found.indices).mean() >= 0.99


def test_the_support_plane_is_the_table_with_its_normal_towards_the_camera() -> None:
    points, truth = _scene()
    split = split_scene(points, "v")
    up_in_camera = np.linalg.inv(CAMERA)[:3, :3] @ np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(split.plane[:3], up_in_camera, atol=1e-3)
    # The camera (the origin) is on the positive side, at its height above the table.
    assert split.plane[3] == pytest.approx(CAMERA[2, 3], abs=1e-3)
    assert split.table_points >= 0.99 * (truth == -1).sum()


def test_normals_face_the_camera() -> None:
    points, _ = _scene()
    for found in split_scene(points, "v").objects:
        assert np.all(np.einsum("ij,ij->i", found.normals, -found.points) >= 0.0)
        np.testing.assert_allclose(np.linalg.norm(found.normals, axis=1), 1.0, atol=1e-9)


def test_an_organized_cloud_with_holes_gives_the_same_objects() -> None:
    points, _ = _scene()
    flat = split_scene(points, "v")
    organized = np.full((len(points) + 5, 3), np.nan)
    organized[5:] = points
    split = split_scene(organized.reshape(-1, 1, 3), "v")
    assert [len(o.points) for o in split.objects] == [len(o.points) for o in flat.objects]
    # Indices are rows of the input as given: they skip the NaN rows.
    np.testing.assert_array_equal(split.objects[0].indices, flat.objects[0].indices + 5)


def test_the_split_is_deterministic() -> None:
    points, _ = _scene(noise=0.002)
    first, second = split_scene(points, "v"), split_scene(points, "v")
    np.testing.assert_array_equal(first.plane, second.plane)
    for a, b in zip(first.objects, second.objects, strict=True):
        np.testing.assert_array_equal(a.indices, b.indices)


def test_a_view_in_the_world_frame_with_its_camera_pose_is_split_as_seen_and_answered_in_the_world() -> None:
    """The same view given in the world (table at z = 0) with the camera's pose there: the
    split is the optical frame's, the plane comes back as the world's z = 0 and every meshed
    object (points, normals, mesh, viewpoint) lies in the world where the optical one does."""
    optical, _ = _scene(noise=0.002)
    world = optical @ CAMERA[:3, :3].T + CAMERA[:3, 3]
    pose = (CAMERA[:3, :3], CAMERA[:3, 3])
    seen, placed = split_scene(optical, "v"), split_scene(world, "v", camera_pose=pose)
    np.testing.assert_allclose(placed.plane, seen.plane, atol=1e-9)
    np.testing.assert_allclose(placed.view_plane(), [0.0, 0.0, 1.0, 0.0], atol=2e-3)
    assert seen.view_plane() is seen.plane
    params = CloudToMeshParams()
    pairs = list(zip(mesh_seen_sides(seen, params), mesh_seen_sides(placed, params), strict=True))
    assert len(pairs) == 3
    for in_optical, in_world in pairs:
        np.testing.assert_array_equal(in_world.found.indices, in_optical.found.indices)
        np.testing.assert_allclose(in_world.found.points, world[in_world.found.indices], atol=1e-9)
        np.testing.assert_allclose(in_world.found.normals, in_optical.found.normals @ CAMERA[:3, :3].T,
                                   atol=1e-9)
        np.testing.assert_allclose(in_world.mesh.vertices,
                                   in_optical.mesh.vertices @ CAMERA[:3, :3].T + CAMERA[:3, 3], atol=1e-9)
        np.testing.assert_allclose(in_world.mesh.viewpoint, CAMERA[:3, 3], atol=1e-9)
        assert in_world.mesh.vertices[:, 2].min() > -0.01  # on the table, not under it


@pytest.mark.parametrize("points", [np.zeros((10, 2)), np.zeros((3, 3)), np.full((50, 3), np.nan),
                                    [["a", "b", "c"]] * 20])
def test_bad_views_are_refused_by_name(points) -> None:
    with pytest.raises(GbcError) as error:
        split_scene(points, "v")
    assert error.value.code == ErrorCode.INVALID_INPUT
