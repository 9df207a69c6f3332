"""sensor_msgs/PointCloud2 <-> numpy, without sensor_msgs_py (not available here).

The message's PointFields describe a packed record per point (name, offset, datatype,
count); this builds the matching numpy structured dtype (byte order from is_bigendian,
itemsize point_step, rows padded to row_step) and reads x/y/z (and normal_x/y/z when all
three are present) as float64. Points with a NaN or inf coordinate are dropped, as
organised clouds mark missing returns that way; the rest must lie in the sane range of
gbc_common.extent (data flagged with the wrong byte order decodes to 1e38 and is refused
here). sensor_msgs is imported inside the functions so this module loads without ROS.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.extent import check_extent

# PointField datatype constants (sensor_msgs/PointField) -> numpy type codes.
_NUMPY_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_XYZ = ("x", "y", "z")
_NORMALS = ("normal_x", "normal_y", "normal_z")


def cloud_object_id(cloud: Any) -> str:
    """The object id of a PointCloud2, which has no id field: `cloud_<sec>_<nanosec>` of
    its header stamp (every output derived from it carries this id)."""
    return f"cloud_{cloud.header.stamp.sec}_{cloud.header.stamp.nanosec:09d}"


def _record_dtype(msg: Any) -> np.dtype:
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for field in msg.fields:
        code = _NUMPY_TYPES.get(int(field.datatype))
        if code is None:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"PointField {field.name!r} has unknown datatype {field.datatype}",
            )
        count = max(int(field.count), 1)
        names.append(field.name)
        formats.append((order + code, (count,)) if count > 1 else order + code)
        offsets.append(int(field.offset))
    try:
        return np.dtype(
            {"names": names, "formats": formats, "offsets": offsets, "itemsize": int(msg.point_step)}
        )
    except ValueError as error:
        raise GbcError(
            ErrorCode.INVALID_INPUT, f"PointCloud2 fields do not fit point_step: {error}"
        ) from None


def cloud_to_arrays(msg: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """(points (N, 3) float64, normals (N, 3) float64 or None) of a PointCloud2.

    Non-finite points are dropped; GbcError(INVALID_INPUT) for a malformed message or
    points outside the sane range (gbc_common.extent.check_extent).
    """
    names = {field.name for field in msg.fields}
    missing = [axis for axis in _XYZ if axis not in names]
    if missing:
        raise GbcError(ErrorCode.INVALID_INPUT, f"PointCloud2 lacks fields {missing}")
    dtype = _record_dtype(msg)
    height, width = int(msg.height), int(msg.width)
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    data = memoryview(msg.data).cast("B") if not isinstance(msg.data, bytes) else msg.data
    if height * width == 0:
        return np.zeros((0, 3)), (np.zeros((0, 3)) if set(_NORMALS) <= names else None)
    if row_step < width * point_step or len(data) < (height - 1) * row_step + width * point_step:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"PointCloud2 data has {len(data)} bytes, too few for {height} x {width} points "
            f"(point_step {point_step}, row_step {row_step})",
        )
    raw = np.frombuffer(data, dtype=np.uint8)
    rows = [
        raw[row * row_step : row * row_step + width * point_step].view(dtype) for row in range(height)
    ]
    records = np.concatenate(rows) if height > 1 else rows[0]
    for axis in (*_XYZ, *(_NORMALS if set(_NORMALS) <= names else ())):
        if records[axis].ndim != 1:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"PointField {axis!r} has count {records[axis].shape[1]}; a coordinate has count 1",
            )
    # Wrong-endian or garbage data decodes to NaNs, which are dropped below.
    with np.errstate(invalid="ignore"):
        points = np.column_stack([records[axis].astype(np.float64) for axis in _XYZ])
        normals = None
        if set(_NORMALS) <= names:
            normals = np.column_stack([records[axis].astype(np.float64) for axis in _NORMALS])
    finite = np.isfinite(points).all(axis=1)
    if normals is not None:
        finite &= np.isfinite(normals).all(axis=1)
        normals = normals[finite]
    points = points[finite]
    check_extent(points, "point cloud")
    return points, normals


def arrays_to_cloud(
    points: np.ndarray, normals: np.ndarray | None = None, header: Any = None
) -> Any:
    """An unorganised (height 1) little-endian float32 PointCloud2 of the points."""
    from sensor_msgs.msg import PointCloud2, PointField

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    names = list(_XYZ)
    columns = [points]
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        if normals.shape != points.shape:
            raise GbcError(ErrorCode.INVALID_INPUT, "normals must match points in shape")
        names += list(_NORMALS)
        columns.append(normals)
    packed = np.ascontiguousarray(np.hstack(columns), dtype="<f4")
    msg = PointCloud2()
    if header is not None:
        msg.header = header
    msg.height = 1
    msg.width = points.shape[0]
    msg.fields = [
        PointField(name=name, offset=4 * index, datatype=PointField.FLOAT32, count=1)
        for index, name in enumerate(names)
    ]
    msg.is_bigendian = False
    msg.point_step = 4 * len(names)
    msg.row_step = msg.point_step * msg.width
    msg.is_dense = bool(np.isfinite(packed).all())
    msg.data = packed.tobytes()
    return msg
