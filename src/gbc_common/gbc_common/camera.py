"""A pinhole depth camera: intrinsics (sensor_msgs/CameraInfo's K) and the optical frame.

The optical frame is ROS's (REP 103 `_optical_frame`): z forward along the view, x right,
y down in the image. A pixel (u, v) with depth z (metres, along z) is the point
((u - cx) z / fx, (v - cy) z / fy, z). Depth images are read the way ROS drivers write
them (REP 118): 16UC1 in millimetres, 32FC1 in metres; 0, NaN and inf mean no reading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError

MAX_PIXELS = 4096 * 4096  # a depth image larger than this is refused before any allocation


@dataclass(frozen=True)
class CameraIntrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if not (isinstance(self.width, int | np.integer) and isinstance(self.height, int | np.integer)):
            raise GbcError(ErrorCode.INVALID_INPUT, "camera width and height must be integers")
        if self.width <= 0 or self.height <= 0 or self.width * self.height > MAX_PIXELS:
            raise GbcError(ErrorCode.INVALID_INPUT,
                           f"camera image {self.width}x{self.height}: each side must be > 0 and at "
                           f"most {MAX_PIXELS} pixels in all")
        values = np.array([self.fx, self.fy, self.cx, self.cy], dtype=np.float64)
        if not np.all(np.isfinite(values)) or self.fx <= 0 or self.fy <= 0:
            raise GbcError(ErrorCode.INVALID_INPUT,
                           f"camera intrinsics fx={self.fx}, fy={self.fy}, cx={self.cx}, cy={self.cy}: "
                           "focal lengths must be finite and > 0 (an uncalibrated CameraInfo has K = 0)")

    @classmethod
    def from_k(cls, width: int, height: int, k: np.ndarray) -> CameraIntrinsics:
        """From CameraInfo's row-major 3x3 K (9 numbers)."""
        k = np.asarray(k, dtype=np.float64).reshape(-1)
        if k.size != 9:
            raise GbcError(ErrorCode.INVALID_INPUT, f"camera K must have 9 numbers, got {k.size}")
        return cls(int(width), int(height), float(k[0]), float(k[4]), float(k[2]), float(k[5]))

    @classmethod
    def from_fov(cls, width: int, height: int, horizontal_fov_degrees: float) -> CameraIntrinsics:
        """Square pixels, the principal point at the image centre."""
        focal = 0.5 * width / np.tan(np.radians(horizontal_fov_degrees) / 2.0)
        return cls(int(width), int(height), float(focal), float(focal), (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def rays(self) -> np.ndarray:
        """(H, W, 3) directions through each pixel centre with z = 1 (optical frame)."""
        u, v = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
        return np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u)], axis=-1)


def depth_in_metres(depth: np.ndarray, encoding: str) -> np.ndarray:
    """A depth image (H, W) as float64 metres, NaN where there is no reading."""
    _check_two_dimensional(depth)
    if encoding == "16UC1":
        metres = np.asarray(depth, dtype=np.float64) / 1000.0
        metres[np.asarray(depth) == 0] = np.nan
    elif encoding == "32FC1":
        metres = np.asarray(depth, dtype=np.float64).copy()
    else:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"depth image encoding {encoding!r}: 16UC1 (mm) or 32FC1 (m) expected")
    metres[~np.isfinite(metres) | (metres <= 0.0)] = np.nan
    return metres


def depth_to_points(depth_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """(H, W, 3) points in the optical frame, NaN where the depth is (an organized cloud)."""
    depth_m = np.asarray(depth_m, dtype=np.float64)
    _check_two_dimensional(depth_m)
    if depth_m.shape != (intrinsics.height, intrinsics.width):
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"the depth image is {depth_m.shape[1] if depth_m.ndim == 2 else '?'}x"
                       f"{depth_m.shape[0]}, the camera {intrinsics.width}x{intrinsics.height}")
    return intrinsics.rays() * depth_m[..., None]


def _check_two_dimensional(depth: np.ndarray) -> None:
    if np.ndim(depth) != 2:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"a depth image is (height, width), got shape {np.shape(depth)}")


def depth_image_points(image: np.ndarray, encoding: str, intrinsics: CameraIntrinsics) -> np.ndarray:
    """A depth image as REP 118 encodes it to its organized cloud (H, W, 3), optical frame."""
    return depth_to_points(depth_in_metres(image, encoding), intrinsics)


def look_at(eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 1.0)
            ) -> np.ndarray:
    """4x4 pose (world from optical frame) of a camera at `eye` looking at `target`, image
    up as close to `up` as the view allows."""
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    forward = target - eye
    if np.linalg.norm(forward) <= 0:
        raise GbcError(ErrorCode.INVALID_INPUT, "camera eye and target coincide")
    z = forward / np.linalg.norm(forward)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:  # looking along `up`: any image x across it
        x = np.cross(z, np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)  # image down
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, y, z])
    pose[:3, 3] = eye
    return pose
