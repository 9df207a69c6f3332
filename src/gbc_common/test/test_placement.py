"""object_pose: a mesh given in its own frame, placed into the frame of its header."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import placed, placement
from gbc_common.model import ObjectMesh


def test_all_zero_pose_is_the_identity():
    assert placement([0, 0, 0], [0, 0, 0, 0]) is None
    assert placement([0, 0, 0], [0, 0, 0, 1]) is None


def test_zero_quaternion_with_a_position_translates_only():
    rotation, translation = placement([0.1, 0, 0], [0, 0, 0, 0])
    np.testing.assert_array_equal(rotation, np.eye(3))
    np.testing.assert_array_equal(translation, [0.1, 0, 0])


def test_quaternion_is_normalised_and_applied():
    half = math.pi / 4  # 90 degrees about z, given at length 3
    rotation, translation = placement([1, 2, 3], 3 * np.array([0, 0, math.sin(half), math.cos(half)]))
    mesh = ObjectMesh(np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]]), np.array([[0, 1, 2]]), "tri", "world")
    moved = placed(mesh, rotation, translation)
    np.testing.assert_allclose(moved.vertices, [[1, 3, 3], [0, 2, 3], [1, 2, 4]], atol=1e-12)
    assert moved.frame_id == "world" and moved.object_id == "tri"
    np.testing.assert_array_equal(moved.faces, mesh.faces)


@pytest.mark.parametrize(
    "position, quaternion, message",
    [
        ([0, 0, 0], [0, 0, math.nan, 1], "not finite"),
        ([math.inf, 0, 0], [0, 0, 0, 1], "not finite"),
        ([0, 0, 0], [1e-12, 0, 0, 0], "not a rotation"),
    ],
)
def test_bad_poses_are_invalid_input(position, quaternion, message):
    with pytest.raises(GbcError, match=message) as info:
        placement(position, quaternion)
    assert info.value.code is ErrorCode.INVALID_INPUT


def test_a_placed_seen_side_takes_its_viewpoint_along():
    mesh = ObjectMesh(np.eye(3), [[0, 1, 2]], viewpoint=[0.0, 0.0, -1.0])
    quarter_turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    turned = placed(mesh, quarter_turn, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(turned.viewpoint, [1.0, 2.0, 2.0])


@pytest.mark.parametrize("viewpoint", [[0.0, 1.0], [0.0, np.nan, 1.0]])
def test_a_bad_viewpoint_is_invalid_input(viewpoint):
    with pytest.raises(GbcError) as caught:
        ObjectMesh(np.eye(3), [[0, 1, 2]], viewpoint=viewpoint)
    assert caught.value.code == ErrorCode.INVALID_INPUT and "viewpoint" in str(caught.value)


def test_a_placed_grasp_keeps_its_contacts_where_the_hand_holds_them():
    from scipy.spatial.transform import Rotation

    from gbc_common.geometry import placed_grasp
    from gbc_common.model import Contact, Grasp, GripperTranslation, Pose, Posture

    rng = np.random.default_rng(3)
    wrist = Rotation.from_rotvec(rng.normal(size=3))
    contacts = [Contact(rng.normal(size=3), np.array([0.0, 0.6, 0.8]), finger=i) for i in range(2)]
    grasp = Grasp(contacts=contacts,
                  grasp_pose=Pose(rng.normal(size=3), wrist.as_quat()),
                  grasp_posture=Posture(["j"], [0.02]),
                  pre_grasp_approach=GripperTranslation(np.array([0.0, 0.0, 1.0]), 0.1, 0.05),
                  post_grasp_retreat=GripperTranslation(np.array([0.0, 0.0, -1.0]), 0.1, 0.05),
                  max_contact_force=7.0)
    turn = Rotation.from_rotvec([0.3, -1.1, 0.4])
    shift = np.array([0.5, -0.2, 0.9])
    moved = placed_grasp(grasp, turn.as_matrix(), shift)
    # Each contact, seen from the wrist, is where it was: the hand holds the same grasp.
    for before, after in zip(grasp.contacts, moved.contacts, strict=True):
        local_before = wrist.inv().apply(before.position - grasp.grasp_pose.position)
        local_after = Rotation.from_quat(moved.grasp_pose.orientation).inv().apply(
            after.position - moved.grasp_pose.position)
        np.testing.assert_allclose(local_after, local_before, atol=1e-12)
        np.testing.assert_allclose(after.normal, turn.apply(before.normal), atol=1e-12)
    np.testing.assert_allclose(moved.pre_grasp_approach.direction, turn.apply([0.0, 0.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(moved.post_grasp_retreat.direction, turn.apply([0.0, 0.0, -1.0]), atol=1e-12)
    assert moved.grasp_posture.positions == [0.02] and moved.max_contact_force == 7.0
    assert moved.pre_grasp_approach.desired_distance == 0.1
    # The inverse placement gives the grasp back; the original is untouched.
    back = placed_grasp(moved, turn.inv().as_matrix(), -turn.inv().apply(shift))
    np.testing.assert_allclose(back.grasp_pose.position, grasp.grasp_pose.position, atol=1e-12)
    assert abs(abs(back.grasp_pose.orientation @ grasp.grasp_pose.orientation) - 1.0) < 1e-12
    np.testing.assert_allclose(back.contacts[1].position, grasp.contacts[1].position, atol=1e-12)
    assert moved.contacts[0] is not grasp.contacts[0]
