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
