"""PointCloud2 decoding refuses points outside the sane range: little-endian float32 data
flagged big-endian (decoded up to 3e38), float32 1e30 and float64 1e200 coordinates."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_ros.pointcloud import arrays_to_cloud, cloud_to_arrays

sensor_msgs = pytest.importorskip("sensor_msgs.msg")


def _sphere(count: int = 500, radius: float = 0.05) -> np.ndarray:
    directions = np.random.default_rng(5).normal(size=(count, 3))
    return radius * directions / np.linalg.norm(directions, axis=1, keepdims=True)


def _float64_cloud(points: np.ndarray):
    msg = arrays_to_cloud(points)
    for field in msg.fields:
        field.datatype, field.offset = sensor_msgs.PointField.FLOAT64, 8 * "xyz".index(field.name)
    msg.point_step, msg.row_step = 24, 24 * msg.width
    msg.data = np.ascontiguousarray(points, dtype="<f8").tobytes()
    return msg


def test_little_endian_data_flagged_big_endian_is_refused():
    msg = arrays_to_cloud(_sphere())
    msg.is_bigendian = True
    # What the flag makes of the data: finite values up to the float32 limit.
    with np.errstate(invalid="ignore"):
        decoded = np.frombuffer(bytes(msg.data), dtype=">f4").astype(np.float64)
    assert np.nanmax(np.abs(decoded)) > 1e37
    with pytest.raises(GbcError, match="outside the sane range") as error:
        cloud_to_arrays(msg)
    assert error.value.code is ErrorCode.INVALID_INPUT


@pytest.mark.parametrize(
    "msg",
    [
        pytest.param(arrays_to_cloud(_sphere() * 2e31), id="float32 1e30"),
        pytest.param(_float64_cloud(_sphere() * 1e200), id="float64 1e200"),
        pytest.param(_float64_cloud(_sphere(radius=300.0)), id="600 m across"),
    ],
)
def test_absurd_coordinates_are_refused(msg):
    with pytest.raises(GbcError) as error:
        cloud_to_arrays(msg)
    assert error.value.code is ErrorCode.INVALID_INPUT


def test_an_object_far_out_in_its_frame_is_accepted_and_missing_returns_still_dropped():
    points = _sphere() + np.array([900.0, -40.0, 3.0])
    points[7] = np.nan
    decoded, _ = cloud_to_arrays(_float64_cloud(points))
    np.testing.assert_array_equal(decoded, np.delete(points, 7, axis=0))
