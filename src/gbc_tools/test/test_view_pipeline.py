"""One rendered depth view through the whole pipeline (gbc_tools.view_pipeline)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_common.camera import CameraIntrinsics, depth_to_points, look_at
from gbc_common.errors import ErrorCode
from gbc_objects import make_object
from gbc_objects.views import DepthNoise, place_on_table, render_view
from gbc_tools.pipeline import PipelineConfig
from gbc_tools.view_pipeline import run_view_pipeline

CAMERA = CameraIntrinsics.from_fov(320, 240, 58.0)
POSE = look_at(np.array([0.35, -0.2, 0.35]), np.array([0.0, 0.0, 0.05]))


@pytest.fixture(scope="module")
def mug_view():
    mug = make_object("mug", seed=101)
    placed = place_on_table(mug.mesh.vertices, 0.3, np.zeros(2))
    view = render_view([(placed, mug.mesh.faces)], POSE, CAMERA, DepthNoise(), np.random.default_rng(3))
    return view, placed, mug


def test_a_mug_on_a_table_is_one_object_meshed_where_it_was_seen(mug_view) -> None:
    view, placed, mug = mug_view
    points = depth_to_points(view.depth, CAMERA)
    result = run_view_pipeline(points, "kitchen_7", PipelineConfig(), until="handle")
    assert result.status.success and result.plane is not None
    assert [o.object_id for o in result.objects] == ["kitchen_7/object_0"]
    found = result.objects[0]
    # Its points are the mug's pixels (the split's indices are pixel rows), nearly all of them.
    pixels = view.object_index.reshape(-1)
    assert (pixels[found.indices] == 0).mean() >= 0.99
    assert len(found.indices) >= 0.9 * (pixels == 0).sum()
    assert found.status.success, found.status.message
    # The mesh stays in the camera's frame, on the mug's true surface as the camera saw it.
    inverse = np.linalg.inv(POSE)
    truth = trimesh.Trimesh(placed @ inverse[:3, :3].T + inverse[:3, 3], mug.mesh.faces, process=False)
    _, distance, _ = truth.nearest.on_surface(found.mesh.vertices[:: max(1, found.mesh.vertex_count // 500)])
    assert np.median(distance) < 0.003
    assert found.result.segmented.mesh.object_id == "kitchen_7/object_0"
    assert {"cloud_to_mesh", "segmentation", "superquadric", "handle"} <= set(found.status.timings)


def test_a_grid_meshed_view_lies_on_the_true_surface_within_its_vertex_budget(mug_view) -> None:
    import dataclasses

    view, placed, mug = mug_view
    config = PipelineConfig()
    config.scene = dataclasses.replace(config.scene, grid_mesh=True, grid_max_vertices=1500)
    result = run_view_pipeline(depth_to_points(view.depth, CAMERA), "kitchen_8", config, until="handle")
    found = result.objects[0]
    assert found.status.success, found.status.message
    assert found.mesh.vertex_count <= 1500
    inverse = np.linalg.inv(POSE)
    truth = trimesh.Trimesh(placed @ inverse[:3, :3].T + inverse[:3, 3], mug.mesh.faces, process=False)
    _, distance, _ = truth.nearest.on_surface(found.mesh.vertices)
    assert np.median(distance) < 0.002
    corners = found.mesh.vertices[found.mesh.faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert np.all(np.einsum("ij,ij->i", normals, corners.mean(axis=1)) <= 0)  # the seen side


def test_a_view_of_the_bare_table_answers_no_object() -> None:
    view = render_view([], POSE, CAMERA, None, np.random.default_rng(0))
    result = run_view_pipeline(depth_to_points(view.depth, CAMERA), "empty", PipelineConfig())
    assert result.status.success and result.objects == []


def test_a_view_with_no_reading_is_one_failure_naming_it() -> None:
    result = run_view_pipeline(np.full((24, 32, 3), np.nan), "blind", PipelineConfig())
    assert not result.status.success
    assert result.status.code == ErrorCode.INVALID_INPUT and result.status.stage == "scene"
    assert "valid points" in result.status.message


def test_a_one_sided_part_is_grasped_on_its_completed_hidden_side_and_says_so() -> None:
    """The spatula's handle, seen from one side, gives the jaw no opposite side (seen only:
    HAND_APERTURE); with the hidden side completed by the fits, the grasp has a contact
    there, marked unseen, behind the seen surface along the camera's ray."""
    import dataclasses

    from gbc_common.rays import RayScene
    from gbc_grasp import GraspParams

    spatula = make_object("spatula", seed=101)
    placed = place_on_table(spatula.mesh.vertices, 0.3, np.zeros(2))
    view = render_view([(placed, spatula.mesh.faces)], POSE, CAMERA, DepthNoise(), np.random.default_rng(3))
    points = depth_to_points(view.depth, CAMERA)
    config = PipelineConfig(grasp=GraspParams(hand="franka_hand"))
    seen_only = dataclasses.replace(config, fit=dataclasses.replace(config.fit, complete_hidden_side=False))
    refused = run_view_pipeline(points, "drawer", seen_only).objects[0]
    assert refused.status.code == ErrorCode.HAND_APERTURE
    assert refused.result.segmented.hidden_side is None

    found = run_view_pipeline(points, "drawer", config).objects[0]
    assert found.status.success, found.status.message
    assert "hidden side completed" in found.status.message
    segmented = found.result.segmented
    assert segmented.mesh.face_count == found.mesh.face_count and segmented.hidden_side.face_count > 0
    grasp = found.result.grasps[0]
    assert grasp.friction_coefficient == pytest.approx(
        config.grasp.friction_coefficient * config.grasp.hidden_side_friction_share)
    seen_surface = RayScene(found.mesh.vertices, found.mesh.faces)
    unseen = [c for c in grasp.contacts if not c.seen]
    assert unseen and len(unseen) < len(grasp.contacts)
    completed = segmented.completed().mesh
    for contact in grasp.contacts:
        assert contact.seen == (contact.face < found.mesh.face_count)
        corners = completed.vertices[completed.faces[contact.face]]  # the face it names holds it
        assert np.linalg.norm(corners.mean(axis=0) - contact.position) < 0.02
    for contact in unseen:  # the camera's ray to it meets the seen surface first
        distance = float(np.linalg.norm(contact.position))
        hit = seen_surface.first_hits(np.zeros((1, 3)), contact.position[None] / distance)[0][0]
        assert hit < distance - config.fit.free_space_margin + 1e-4
