"""PointCloud2 <-> numpy: round trips and hand-packed clouds of other layouts."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import GbcError
from gbc_ros.pointcloud import arrays_to_cloud, cloud_to_arrays

sensor_msgs = pytest.importorskip("sensor_msgs.msg")


def test_round_trip_with_normals():
    rng = np.random.default_rng(0)
    points = rng.random((50, 3))
    normals = rng.normal(size=(50, 3))
    msg = arrays_to_cloud(points, normals)
    assert msg.width == 50 and msg.height == 1 and msg.point_step == 24
    back, back_normals = cloud_to_arrays(msg)
    np.testing.assert_allclose(back, points, atol=1e-6)
    np.testing.assert_allclose(back_normals, normals, atol=1e-6)
    assert cloud_to_arrays(arrays_to_cloud(points))[1] is None


def test_big_endian_float64_organised_cloud_with_padding_and_nan():
    PointField = sensor_msgs.PointField
    height, width, point_step, row_step = 2, 3, 40, 3 * 40 + 8  # padded records and rows
    dtype = np.dtype({"names": ["z", "x", "y"], "formats": [">f8", ">f8", ">f4"],
                      "offsets": [0, 16, 32], "itemsize": point_step})
    expected = np.arange(18, dtype=np.float64).reshape(6, 3)
    expected[4] = np.nan  # a missing return
    data = bytearray(height * row_step)
    for row in range(height):
        records = np.zeros(width, dtype=dtype)
        chunk = expected[row * width:(row + 1) * width]
        records["x"], records["y"], records["z"] = chunk[:, 0], chunk[:, 1], chunk[:, 2]
        data[row * row_step: row * row_step + width * point_step] = records.tobytes()
    msg = sensor_msgs.PointCloud2(
        height=height, width=width, point_step=point_step, row_step=row_step, is_bigendian=True,
        fields=[PointField(name="z", offset=0, datatype=PointField.FLOAT64, count=1),
                PointField(name="x", offset=16, datatype=PointField.FLOAT64, count=1),
                PointField(name="y", offset=32, datatype=PointField.FLOAT32, count=1)],
        data=bytes(data),
    )
    points, normals = cloud_to_arrays(msg)
    assert normals is None
    np.testing.assert_allclose(points, np.delete(expected, 4, axis=0))


def test_short_data_and_missing_fields_raise():
    msg = arrays_to_cloud(np.zeros((4, 3)))
    msg.data = bytes(msg.data)[:20]
    with pytest.raises(GbcError, match="too few"):
        cloud_to_arrays(msg)
    msg = arrays_to_cloud(np.zeros((4, 3)))
    msg.fields = msg.fields[:2]
    with pytest.raises(GbcError, match="lacks"):
        cloud_to_arrays(msg)
