"""Exact hand-object collision and clearance (python-fcl) against independent references."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_hands import ObjectCollider, hand_names, load_hand


@pytest.mark.parametrize("name", hand_names())
def test_link_distance_matches_a_sampled_surface_reference(name: str) -> None:
    hand = load_hand(name)
    poses = hand.model.link_poses(hand.spec.posture("open"))
    link = hand.spec.fingers[0].tip_link
    mesh = hand.collider.posed_mesh(link, poses[link])
    # A small sphere 5 mm beyond the link's farthest point along +x.
    centre = mesh.vertices[np.argmax(mesh.vertices[:, 0])] + np.array([0.005 + 0.002, 0, 0])
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.002).apply_translation(centre)
    target = ObjectCollider(sphere.vertices, sphere.faces)
    hand.collider.set_poses(poses)
    distance = {c.link: c.distance for c in hand.collider.clearances(target)}[link]
    # Reference: densely sampled link surface to the sphere's centre, minus its radius.
    samples = trimesh.sample.sample_surface_even(mesh, 20000, seed=0)[0]
    reference = np.linalg.norm(np.vstack([samples, mesh.vertices]) - centre, axis=1).min() - 0.002
    assert abs(distance - reference) < 7e-4
    assert hand.collider.intersects(target, [link]) is None


@pytest.mark.parametrize("name", hand_names())
def test_an_object_through_a_link_intersects_and_has_no_clearance(name: str) -> None:
    hand = load_hand(name)
    poses = hand.model.link_poses(hand.spec.posture("open"))
    hand.collider.set_poses(poses)
    link = hand.spec.fingers[0].tip_link
    centre = hand.collider.posed_mesh(link, poses[link]).centroid
    box = trimesh.creation.box((0.2, 0.002, 0.002)).apply_translation(centre)
    target = ObjectCollider(box.vertices, box.faces)
    assert hand.collider.intersects(target, [link]) == link
    assert {c.link: c.distance for c in hand.collider.clearances(target)}[link] == 0.0


@pytest.mark.parametrize("name", hand_names())
def test_the_open_hand_has_no_self_collision_and_overlapping_fingertips_have(name: str) -> None:
    hand = load_hand(name)
    poses = hand.model.link_poses(hand.spec.posture("open"))
    hand.collider.set_poses(poses)
    assert hand.collider.self_collisions() == []
    first, second = hand.spec.fingers[0].tip_link, hand.spec.fingers[1].tip_link
    hand.collider.set_link_pose(first, poses[second])  # one fingertip put inside the other
    assert tuple(sorted((first, second))) in hand.collider.self_collisions()


def test_hits_along_finds_every_wall_a_ray_crosses_like_trimesh() -> None:
    # A hollow can (a wall 4 mm thick): a ray across it crosses four faces.
    outer = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=48)
    inner = trimesh.creation.cylinder(radius=0.026, height=0.1, sections=48)
    inner.invert()
    wall = trimesh.util.concatenate([outer, inner])
    target = ObjectCollider(wall.vertices, wall.faces)
    rng = np.random.default_rng(0)
    heights = rng.uniform(-0.04, 0.04, 20)
    angles = rng.uniform(0, 2 * np.pi, 20)
    origins = np.stack([0.05 * np.cos(angles), 0.05 * np.sin(angles), heights], axis=1)
    directions = -origins * np.array([1, 1, 0]) / 0.05
    distances, faces = target.hits_along(origins, directions, max_distance=0.2)
    reference = trimesh.ray.ray_triangle.RayMeshIntersector(wall)
    locations, rows, _ = reference.intersects_location(origins, directions, multiple_hits=True)
    for row in range(len(origins)):
        expected = np.sort(np.linalg.norm(locations[rows == row] - origins[row], axis=1))
        found = distances[row][np.isfinite(distances[row])]
        assert len(found) == 4 == len(expected)
        np.testing.assert_allclose(found, expected, atol=1e-5)
        assert (faces[row][: len(found)] >= 0).all()


@pytest.mark.parametrize("name", hand_names())
def test_bounding_spheres_hold_every_point_of_each_link(name: str) -> None:
    from gbc_hands.collision import bounding_spheres

    hand = load_hand(name)
    for link, mesh in hand.collider.meshes.items():
        spheres = bounding_spheres(mesh)
        points = np.vstack([trimesh.sample.sample_surface(mesh, 3000, seed=1)[0], mesh.vertices])
        outside = np.linalg.norm(points[:, None, :] - spheres.centres[None], axis=2) - spheres.radii
        assert (outside.min(axis=1) <= 1e-9).all(), link


@pytest.mark.parametrize("name", hand_names())
def test_distance_bounds_never_exceed_fcl_and_keep_the_verdicts(name: str) -> None:
    """Links posed about a mug at random: each sphere bound is below fcl's exact distance,
    and clearances with stop_below gives the exact verdict (the first link nearer than it)."""
    hand = load_hand(name)
    mug = trimesh.creation.annulus(0.03, 0.04, 0.08)
    target = ObjectCollider(mug.vertices, mug.faces)
    rng = np.random.default_rng(3)
    poses = hand.model.link_poses(hand.spec.posture("open"))
    links = sorted(hand.collider.bodies)
    exact_verdicts, bound_verdicts, bounded = [], [], 0
    for _ in range(40):
        wrist = np.eye(4)
        wrist[:3, :3] = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
        wrist[:3, 3] = rng.uniform(-0.09, 0.09, 3)
        hand.collider.set_poses({k: wrist @ v for k, v in poses.items()})
        bounds = hand.collider.distance_bounds(target, links)
        exact = np.array([target.distance(hand.collider.bodies[k]) for k in links])
        assert (bounds <= exact + 1e-9).all()
        found = hand.collider.clearances(target, links, stop_below=0.002)
        bounded += sum(c.bound for c in found)
        exact_verdicts.append(next((k for k, d in zip(links, exact, strict=True) if d < 0.002), None))
        bound_verdicts.append(found[-1].link if found[-1].distance < 0.002 else None)
    assert bound_verdicts == exact_verdicts
    assert bounded > 0  # the bound does spare exact distances
