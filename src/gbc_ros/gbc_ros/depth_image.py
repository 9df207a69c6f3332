"""sensor_msgs/Image (depth) and CameraInfo to numpy and the camera model, and back.

Depth images as ROS drivers publish them (REP 118): 16UC1 in millimetres or 32FC1 in
metres, rows `step` bytes apart, either byte order. A view has no object id field: its id
is `view_<sec>_<nanosec>` of the header stamp, and its objects are `<view id>/object_<k>`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gbc_common.camera import MAX_PIXELS, CameraIntrinsics
from gbc_common.errors import ErrorCode, GbcError

ENCODINGS = {"16UC1": np.uint16, "mono16": np.uint16, "32FC1": np.float32}


def view_id(header: Any) -> str:
    return f"view_{header.stamp.sec}_{header.stamp.nanosec:09d}"


def depth_from_msg(msg: Any) -> tuple[np.ndarray, str]:
    """The image (H, W) and its encoding, 16UC1 (mm) or 32FC1 (m); GbcError naming what is wrong."""
    encoding = msg.encoding
    if encoding not in ENCODINGS:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"depth image encoding {encoding!r}: 16UC1 (mm) or 32FC1 (m) expected")
    dtype = np.dtype(ENCODINGS[encoding]).newbyteorder(">" if msg.is_bigendian else "<")
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height <= 0 or width <= 0 or height * width > MAX_PIXELS:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"depth image {width}x{height}: empty or over {MAX_PIXELS} pixels")
    if step < width * dtype.itemsize or len(msg.data) < step * height:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"depth image {width}x{height} {encoding}: step {step} and {len(msg.data)} bytes "
                       f"of data do not hold it (needs step >= {width * dtype.itemsize}, "
                       f"{step * height} bytes)")
    rows = np.frombuffer(bytes(msg.data), dtype=np.uint8, count=step * height).reshape(height, step)
    image = rows[:, : width * dtype.itemsize].copy().view(dtype).reshape(height, width)
    return image.astype(dtype.newbyteorder("=")), "16UC1" if encoding == "mono16" else encoding


def intrinsics_from_msg(msg: Any) -> CameraIntrinsics:
    """A CameraInfo's K and size (distortion is taken as already removed: a rectified or
    depth-registered image, as depth cameras publish)."""
    return CameraIntrinsics.from_k(int(msg.width), int(msg.height), np.asarray(msg.k, dtype=np.float64))


def depth_to_msg(depth: np.ndarray, header: Any, encoding: str = "32FC1") -> Any:
    """A depth image message (32FC1 metres, or 16UC1 millimetres from metres)."""
    from sensor_msgs.msg import Image

    if encoding == "16UC1":
        values = np.nan_to_num(np.round(np.asarray(depth, dtype=np.float64) * 1000.0), nan=0.0)
        array = np.clip(values, 0, 65535).astype("<u2")
    elif encoding == "32FC1":
        array = np.asarray(depth, dtype="<f4")
    else:
        raise GbcError(ErrorCode.INVALID_INPUT, f"depth encoding {encoding!r}: 16UC1 or 32FC1")
    msg = Image(header=header, height=array.shape[0], width=array.shape[1], encoding=encoding,
                is_bigendian=0, step=array.shape[1] * array.itemsize)
    msg.data = array.tobytes()
    return msg


def camera_info_to_msg(camera: CameraIntrinsics, header: Any) -> Any:
    from sensor_msgs.msg import CameraInfo

    info = CameraInfo(header=header, width=camera.width, height=camera.height,
                      distortion_model="plumb_bob")
    info.k = camera.matrix.reshape(-1).tolist()
    info.d = [0.0] * 5
    info.r = np.eye(3).reshape(-1).tolist()
    projection = np.zeros((3, 4))
    projection[:, :3] = camera.matrix
    info.p = projection.reshape(-1).tolist()
    return info
