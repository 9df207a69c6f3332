"""Point clouds that once crashed the service (huge float32 and float64 coordinates,
little-endian data flagged big-endian), as PointCloud2 messages: the hostile inputs that
need ROS messages (gbc_objects.hostile holds the rest, ROS-free)."""

from __future__ import annotations

import numpy as np


def absurd_clouds(stamp: int = 700) -> dict:
    """Clouds that crashed the service, stamped `stamp`, `stamp` + 1, + 2; name -> msg."""
    from std_msgs.msg import Header

    from gbc_ros.pointcloud import arrays_to_cloud

    def header(offset: int) -> Header:
        result = Header(frame_id="scanner")
        result.stamp.sec = stamp + offset
        return result

    points = np.random.default_rng(5).normal(size=(500, 3)) * 0.05
    huge32 = arrays_to_cloud(points * 2e31, None, header(0))
    huge64 = arrays_to_cloud(points, None, header(1))
    for field in huge64.fields:
        field.datatype, field.offset = 8, 8 * "xyz".index(field.name)
    huge64.point_step, huge64.row_step = 24, 24 * huge64.width
    huge64.data = np.ascontiguousarray(points * 1e200, dtype="<f8").tobytes()
    swapped = arrays_to_cloud(points, None, header(2))
    swapped.is_bigendian = True
    return {"float32 1e30": huge32, "float64 1e200": huge64, "big-endian flag": swapped}
