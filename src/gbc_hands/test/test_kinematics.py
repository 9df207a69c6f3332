"""Hand kinematics against an independent URDF chain, Jacobians against finite differences,
and fingertip IK on sampled reachable and unreachable targets, for every shipped hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gbc_hands import hand_names, load_hand
from gbc_hands.kinematics import pseudo_inverse
from gbc_hands.urdf import MOVING_TYPES

HANDS = hand_names()


def _reference_link_poses(hand, actuated: np.ndarray) -> dict[str, np.ndarray]:
    """URDF forward kinematics written from the spec (joint origin, then axis motion)."""
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.parse(hand.spec.urdf).getroot()
    full = dict(zip(hand.model.moving_joints, hand.model.full_positions(actuated), strict=False))
    children: dict[str, list] = {}
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    poses = {hand.spec.wrist_link: np.eye(4)}
    stack = [hand.spec.wrist_link]
    while stack:
        parent = stack.pop()
        for joint in children.get(parent, []):
            origin = joint.find("origin")
            transform = np.eye(4)
            if origin is not None:
                transform[:3, 3] = np.fromstring(origin.get("xyz", "0 0 0"), sep=" ")
                rpy = np.fromstring(origin.get("rpy", "0 0 0"), sep=" ")
                transform[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # URDF: fixed axes
            motion = np.eye(4)
            if joint.get("type") in MOVING_TYPES:
                axis_element = joint.find("axis")
                text = axis_element.get("xyz", "1 0 0") if axis_element is not None else "1 0 0"
                axis = np.fromstring(text, sep=" ")
                axis = axis / np.linalg.norm(axis)
                value = full[joint.get("name")]
                if joint.get("type") == "prismatic":
                    motion[:3, 3] = axis * value
                else:
                    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                    motion[:3, :3] = np.eye(3) + np.sin(value) * k + (1 - np.cos(value)) * k @ k
            child = joint.find("child").get("link")
            poses[child] = poses[parent] @ transform @ motion
            stack.append(child)
    return poses


def _random_postures(hand, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    postures = rng.uniform(hand.model.lower, hand.model.upper, (count * 4, hand.model.lower.size))
    return np.array([p for p in postures if hand.model.within_limits(p)][:count])


@pytest.mark.parametrize("name", HANDS)
def test_forward_kinematics_matches_an_independent_urdf_chain(name: str) -> None:
    hand = load_hand(name)
    for posture in _random_postures(hand, 10, seed=1):
        mujoco_poses = hand.model.link_poses(posture)
        reference = _reference_link_poses(hand, posture)
        for finger in hand.spec.fingers:
            np.testing.assert_allclose(mujoco_poses[finger.tip_link], reference[finger.tip_link], atol=1e-6)


@pytest.mark.parametrize("name", HANDS)
def test_pad_jacobian_matches_finite_differences(name: str) -> None:
    hand = load_hand(name)
    posture = _random_postures(hand, 1, seed=2)[0]
    step = 1e-6
    for finger in range(len(hand.spec.fingers)):
        point, normal, jac_p, jac_n = hand.model.pad_jacobian(posture, finger)
        for k in range(posture.size):
            moved = posture.copy()
            moved[k] += step
            points, normals = hand.model.pad_frames(moved)
            np.testing.assert_allclose((points[finger] - point) / step, jac_p[:, k], atol=1e-4)
            np.testing.assert_allclose((normals[finger] - normal) / step, jac_n[:, k], atol=1e-4)


@pytest.mark.parametrize("name", HANDS)
def test_ik_reaches_sampled_reachable_targets_and_reports_unreachable_ones(name: str) -> None:
    hand = load_hand(name)
    model = hand.model
    reached = 0
    targets = _random_postures(hand, 12, seed=3)
    for posture in targets:
        points, normals = model.pad_frames(posture)
        for finger in range(len(hand.spec.fingers)):
            workspace = hand.workspaces[finger]
            start = hand.spec.posture("open")
            nearest = workspace.nearest(points[finger])[1]
            joints = model.finger_joints[finger]
            start[joints] = workspace.postures[nearest][joints]
            result = model.solve_finger(finger, points[finger], normals[finger], start)
            assert model.within_limits(result.actuated)
            reached += result.residual <= 1e-3
            far = points[finger] + 0.5 * (points[finger] - workspace.center) / np.linalg.norm(
                points[finger] - workspace.center)
            unreachable = model.solve_finger(finger, far, normals[finger], start)
            assert unreachable.residual > 0.1
    assert reached >= 0.9 * len(targets) * len(hand.spec.fingers)


def test_pseudo_inverse_is_numpys_pinv() -> None:
    rng = np.random.default_rng(5)
    normal = rng.normal(size=3)
    rates = np.cross(rng.normal(size=(4, 3)), normal).T  # a pad normal's rates: rank 2
    matrices = (rng.normal(size=(3, 4)), rng.normal(size=(3, 2)), rates, np.zeros((3, 4)), np.zeros((3, 0)))
    for matrix in matrices:
        np.testing.assert_array_equal(pseudo_inverse(matrix), np.linalg.pinv(matrix))


def test_nearest_postures_are_each_points_nearest_sample() -> None:
    hand = load_hand("allegro_right")
    workspace = hand.workspaces[0]
    points = workspace.center + np.random.default_rng(6).normal(scale=0.03, size=(7, 3))
    expected = [workspace.postures[workspace.nearest(point)[1]] for point in points]
    np.testing.assert_array_equal(workspace.nearest_postures(points), expected)
