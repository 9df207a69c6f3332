"""Simulated depth views: placement on the table, camera poses, ray-cast depth and its noise."""

from __future__ import annotations

import numpy as np
import trimesh

from gbc_common.camera import CameraIntrinsics, depth_to_points, look_at
from gbc_objects import make_object
from gbc_objects.views import (
    NOTHING,
    TABLE,
    DepthNoise,
    camera_poses_around,
    place_on_table,
    render_view,
    scene_layout,
)

SMALL = CameraIntrinsics.from_fov(160, 120, 60.0)
ABOVE = look_at(np.array([0.0, 0.0, 1.0]), np.zeros(3), np.array([0.0, 1.0, 0.0]))
BOX = trimesh.creation.box((0.1, 0.1, 0.1))


def points_of(view) -> tuple[np.ndarray, np.ndarray]:
    """The (N, 3) optical-frame points of the pixels that read a depth, and their object indices."""
    valid = np.isfinite(view.depth)
    return depth_to_points(view.depth, view.intrinsics)[valid], view.object_index[valid]


def placed_box(yaw: float = 0.0) -> np.ndarray:
    return place_on_table(BOX.vertices, yaw, np.zeros(2))


def edge_mask(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels whose depth differs by more than `jump` from a 4-neighbour."""
    down = np.abs(np.diff(depth, axis=0)) > jump
    right = np.abs(np.diff(depth, axis=1)) > jump
    edge = np.zeros(depth.shape, dtype=bool)
    edge[:-1] |= down
    edge[1:] |= down
    edge[:, :-1] |= right
    edge[:, 1:] |= right
    return edge


def to_world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


def test_place_on_table_turns_and_rests_the_object():
    mug = make_object("mug", 0).mesh.vertices + np.array([0.3, -0.2, 0.5])
    placed = place_on_table(mug, np.pi / 2, np.array([0.1, 0.2]))
    assert abs(placed[:, 2].min()) < 1e-12
    centre = 0.5 * (placed[:, :2].min(axis=0) + placed[:, :2].max(axis=0))
    assert np.allclose(centre, [0.1, 0.2], atol=1e-12)
    # a quarter turn about z maps the object's x extent onto y
    assert np.isclose(np.ptp(placed[:, 1]), np.ptp(mug[:, 0]), atol=1e-12)
    assert np.isclose(np.ptp(placed[:, 2]), np.ptp(mug[:, 2]), atol=1e-12)


def test_box_from_straight_above_reads_its_top_and_the_table():
    view = render_view([(placed_box(), BOX.faces)], ABOVE, SMALL, None, None)
    assert view.depth.shape == (120, 80 * 2) and view.depth.dtype == np.float32
    assert abs(view.depth[60, 80] - 0.9) < 1e-4
    assert view.object_index[60, 80] == 0 and view.face_index[60, 80] >= 0
    for corner in [(0, 0), (0, -1), (-1, 0), (-1, -1)]:
        assert view.object_index[corner] == TABLE and view.face_index[corner] == -1
        assert abs(view.depth[corner] - 1.0) < 1e-4  # z-depth, not the longer ray length
    assert np.all(np.isfinite(view.depth)) and not np.any(view.object_index == NOTHING)


def test_points_lie_on_the_true_surfaces_and_faces():
    box = placed_box(0.4)
    mesh = trimesh.Trimesh(box, BOX.faces, process=False)
    oblique = look_at(np.array([0.5, 0.3, 0.6]), np.array([0.0, 0.0, 0.05]))
    for pose in (ABOVE, oblique):
        view = render_view([(box, BOX.faces)], pose, SMALL, None, None)
        points, index = points_of(view)
        assert points.shape == (np.isfinite(view.depth).sum(), 3)
        world = to_world(points, pose)
        assert np.all(np.abs(world[index == TABLE, 2]) < 1e-4)
        on_box = world[index == 0]
        assert len(on_box) > 50
        assert mesh.nearest.on_surface(on_box)[1].max() < 1e-4
        # each box point lies in the plane of the face the view says it sees
        faces = view.face_index[np.isfinite(view.depth) & (view.object_index == 0)]
        normals, corners = mesh.face_normals[faces], box[BOX.faces[faces, 0]]
        assert np.abs(np.sum((on_box - corners) * normals, axis=1)).max() < 1e-4


def test_axial_noise_on_a_flat_table_matches_the_model():
    noise = DepthNoise()
    view = render_view([], ABOVE, SMALL, noise, np.random.default_rng(3))
    assert np.all(np.isfinite(view.depth)) and np.all(view.object_index == TABLE)
    expected = float(noise.sigma(1.0))
    assert abs(expected - (0.0012 + 0.0019 * 0.36)) < 1e-12
    assert abs(np.std(view.depth) - expected) < 0.25 * expected
    assert abs(np.mean(view.depth) - 1.0) < 1e-3
    # quantised to whole millimetres
    assert np.allclose(view.depth * 1000.0, np.round(view.depth * 1000.0), atol=1e-3)


def test_noise_is_deterministic_for_the_seed():
    placed = [(placed_box(), BOX.faces)]
    first, second, other = (render_view(placed, ABOVE, SMALL, DepthNoise(), np.random.default_rng(seed))
                            for seed in (7, 7, 8))
    assert np.array_equal(first.depth, second.depth, equal_nan=True)
    assert np.array_equal(first.object_index, second.object_index)
    assert not np.array_equal(first.depth, other.depth, equal_nan=True)


def test_edges_drop_at_about_the_stated_rate_and_flat_interiors_never():
    placed = [(place_on_table(trimesh.creation.box((0.2, 0.2, 0.1)).vertices, 0.3, np.zeros(2)),
               trimesh.creation.box((0.2, 0.2, 0.1)).faces)]
    truth = render_view(placed, ABOVE, SMALL, None, None)
    edge = edge_mask(truth.depth, 0.02)
    assert edge.sum() > 150
    noise = DepthNoise(edge_dropout=0.5)
    view = render_view(placed, ABOVE, SMALL, noise, np.random.default_rng(1))
    dropped = np.isnan(view.depth)
    assert 0.35 < dropped[edge].mean() < 0.65
    assert not np.any(dropped[~edge])
    assert np.all(view.object_index[dropped] == NOTHING) and np.all(view.face_index[dropped] == -1)
    kept = ~dropped
    assert np.array_equal(view.object_index[kept], truth.object_index[kept])
    never = render_view(placed, ABOVE, SMALL, DepthNoise(edge_dropout=0.0), np.random.default_rng(1))
    assert not np.any(np.isnan(never.depth))


def test_grazing_and_range_read_nothing():
    low = look_at(np.array([0.0, -1.0, 0.15]), np.zeros(3))  # the table far off is seen grazing
    truth = render_view([], low, SMALL, None, None)
    view = render_view([], low, SMALL, DepthNoise(edge_dropout=0.0), np.random.default_rng(0))
    rays = SMALL.rays() @ low[:3, :3].T
    incidence_cos = np.abs(rays[..., 2]) / np.linalg.norm(rays, axis=-1)  # the table's normal is z
    limit = np.cos(np.radians(75.0))
    clear = (truth.object_index == TABLE) & (np.abs(incidence_cos - limit) > 1e-4)
    grazing = incidence_cos < limit
    assert grazing[clear].sum() > 1000 and (~grazing[clear]).sum() > 1000
    assert np.array_equal(np.isnan(view.depth[clear]), grazing[clear])
    too_near = DepthNoise(min_range=1.1, max_range=3.0)
    view = render_view([], ABOVE, SMALL, too_near, np.random.default_rng(0))
    assert np.all(np.isnan(view.depth)) and np.all(view.object_index == NOTHING)


def footprint_of(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    xy = vertices[:, :2]
    centre = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    return centre, float(np.linalg.norm(xy - centre, axis=1).max())


def test_scene_layout_keeps_footprints_apart_and_compact():
    meshes = [make_object(name, 0).mesh for name in ("mug", "hammer", "pan", "bottle")]
    gap = 0.03
    placed = scene_layout(meshes, np.random.default_rng(0), gap=gap)
    assert len(placed) == 4
    circles = [footprint_of(vertices) for vertices in placed]
    for i, (ci, ri) in enumerate(circles):
        assert abs(placed[i][:, 2].min()) < 1e-12
        for cj, rj in circles[i + 1:]:
            assert np.linalg.norm(ci - cj) >= ri + rj + gap - 1e-9
    # compact: no object is farther out than the sum of every footprint's diameter and gaps
    reach = sum(2.0 * r + gap for _, r in circles)
    assert all(np.linalg.norm(c) + r <= reach for c, r in circles)
    again = scene_layout(meshes, np.random.default_rng(0), gap=gap)
    assert all(np.array_equal(a, b) for a, b in zip(placed, again, strict=True))


def test_camera_poses_around_look_at_the_target_from_above():
    target = np.array([0.1, -0.2, 0.05])
    for rng in (None, np.random.default_rng(2)):
        poses = camera_poses_around(target, 0.7, count=8, rng=rng)
        assert len(poses) == 8
        azimuths = []
        for pose in poses:
            eye = pose[:3, 3]
            assert eye[2] > 0.0 and np.isclose(np.linalg.norm(eye - target), 0.7)
            towards = (target - eye) / np.linalg.norm(target - eye)
            assert np.abs(pose[:3, 2] - towards).max() < 1e-9
            azimuths.append(np.arctan2(eye[1] - target[1], eye[0] - target[0]))
        assert np.min(np.diff(np.sort(azimuths))) > 0.5 * (2 * np.pi / 8)
        elevations = [np.degrees(np.arcsin((p[2, 3] - target[2]) / 0.7)) for p in poses]
        assert np.allclose(elevations, [30.0, 55.0] * 4)


def test_mug_views_from_around_see_the_mug_and_its_handle():
    labelled = make_object("mug", 0)
    mug = place_on_table(labelled.mesh.vertices, 0.0, np.zeros(2))
    target = np.array([0.0, 0.0, 0.5 * mug[:, 2].max()])
    handle = np.isin(labelled.face_part, labelled.handle_labels)
    rng = np.random.default_rng(0)
    handle_views = 0
    for pose in camera_poses_around(target, 0.5, count=8, rng=rng):
        view = render_view([(mug, labelled.mesh.faces)], pose, SMALL, DepthNoise(), rng)
        on_mug = view.object_index == 0
        assert on_mug.sum() > 100
        handle_views += bool(np.any(handle[view.face_index[on_mug]]))
    assert 1 <= handle_views < 8  # the body hides the handle from some side
