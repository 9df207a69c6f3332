"""The pinhole camera model: pixels and depth to optical-frame points, and back."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.camera import CameraIntrinsics, depth_in_metres, depth_to_points, look_at
from gbc_common.errors import ErrorCode, GbcError


def test_points_project_back_to_their_pixels() -> None:
    camera = CameraIntrinsics.from_k(64, 48, [50.0, 0.0, 31.0, 0.0, 52.0, 22.5, 0.0, 0.0, 1.0])
    depth = np.random.default_rng(0).uniform(0.3, 2.0, (48, 64))
    points = depth_to_points(depth, camera)
    pixels = points @ camera.matrix.T
    u, v = np.meshgrid(np.arange(64), np.arange(48))
    np.testing.assert_allclose(pixels[..., 0] / pixels[..., 2], u, atol=1e-9)
    np.testing.assert_allclose(pixels[..., 1] / pixels[..., 2], v, atol=1e-9)
    np.testing.assert_allclose(points[..., 2], depth)


def test_depth_encodings_follow_rep_118() -> None:
    millimetres = np.array([[0, 1500, 65535]], dtype=np.uint16)
    np.testing.assert_allclose(depth_in_metres(millimetres, "16UC1"), [[np.nan, 1.5, 65.535]])
    metres = np.array([[np.nan, 0.0, -1.0, np.inf, 0.75]], dtype=np.float32)
    np.testing.assert_allclose(depth_in_metres(metres, "32FC1"), [[np.nan] * 4 + [0.75]])
    with pytest.raises(GbcError, match="encoding 'mono8'"):
        depth_in_metres(millimetres, "mono8")


def test_look_at_points_the_optical_axis_at_the_target_with_image_down_below() -> None:
    eye, target = np.array([0.4, -0.3, 0.5]), np.array([0.0, 0.1, 0.05])
    pose = look_at(eye, target)
    np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)
    forward = (target - eye) / np.linalg.norm(target - eye)
    np.testing.assert_allclose(pose[:3, 2], forward, atol=1e-12)
    assert pose[2, 1] < 0  # image y (down) points down in the world
    np.testing.assert_allclose(look_at(eye, eye + np.array([0, 0, -1.0]))[:3, 2], [0, 0, -1.0], atol=1e-12)


@pytest.mark.parametrize("k", [np.zeros(9), [np.nan] * 9, [-5.0, 0, 1, 0, 5, 1, 0, 0, 1], [1.0] * 4])
def test_an_uncalibrated_or_broken_camera_is_refused(k) -> None:
    with pytest.raises(GbcError) as error:
        CameraIntrinsics.from_k(640, 480, k)
    assert error.value.code == ErrorCode.INVALID_INPUT


def test_a_depth_image_of_another_size_is_refused() -> None:
    with pytest.raises(GbcError, match="depth image is 10x5, the camera 64x48"):
        depth_to_points(np.ones((5, 10)), CameraIntrinsics.from_fov(64, 48, 60.0))
