"""The sane range of input coordinates, checked before any native code sees them.

Every stage works in metres on graspable objects. Coordinates far outside that range are
not objects but broken input (a byte-order flag over the wrong data, a file in other
units), and native libraries fail on them in ways Python cannot catch: open3d's Poisson
reconstruction segfaults on points spanning 3e38, and areas or volumes of 1e200 overflow
to inf. So meshes and clouds are checked against these limits where they enter:

- MAX_COORDINATE: |x|, |y|, |z| at most 1e4 m (10 km). An object may sit in a world
  frame far from the origin, but beyond this float32 messages resolve no better than a
  millimetre.
- MAX_EXTENT: bounding-box diagonal at most 100 m. The largest bundled object is 0.51 m
  across and a robot hand grasps nothing near 100 m, yet a cloud with a few stray far
  returns still passes. It also catches millimetre files read as metres for objects over
  10 cm (a 17 cm mug in millimetres spans 175 "m").
- MIN_EXTENT: bounding-box diagonal at least 1e-6 m. Below a micron nothing is graspable,
  and squared lengths (areas, normals from cross products) would approach underflow.
"""

from __future__ import annotations

import numpy as np

from gbc_common.errors import ErrorCode, GbcError

MAX_COORDINATE = 1e4  # metres
MAX_EXTENT = 100.0  # metres, bounding-box diagonal
MIN_EXTENT = 1e-6  # metres, bounding-box diagonal
MILLIMETRE = 1e-3  # metres


def _millimetre_hint(largest: float, diagonal: float) -> str:
    """Advice to convert units when the points would fit the range in millimetres."""
    if largest * MILLIMETRE <= MAX_COORDINATE and MIN_EXTENT <= diagonal * MILLIMETRE <= MAX_EXTENT:
        return "; if the coordinates are millimetres, convert them to metres (gbc: --units mm)"
    return ""


def check_extent(points: np.ndarray, what: str) -> None:
    """Raise GbcError(INVALID_INPUT) unless `points` (N, 3) lie in the sane range.

    Every coordinate finite and within +-MAX_COORDINATE m, and the bounding-box diagonal
    in [MIN_EXTENT, MAX_EXTENT] m. `what` names the points in the message ("mesh
    vertices", "point cloud"). No points: nothing to check (callers count them).
    """
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{what} must have shape (N, 3), got {points.shape}")
    if not np.issubdtype(points.dtype, np.number) or np.issubdtype(points.dtype, np.complexfloating):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{what} must be real numbers, got {points.dtype}")
    if points.shape[0] == 0:
        return
    with np.errstate(invalid="ignore"):  # signalling NaNs warn on the cast; refused below
        points = points.astype(np.float64, copy=False)
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{what}: {int(bad.sum())} of {points.shape[0]} have NaN or inf coordinates "
            f"(first: index {int(np.flatnonzero(bad)[0])})",
        )
    low, high = points.min(axis=0), points.max(axis=0)
    largest = float(max(np.abs(low).max(), np.abs(high).max()))
    with np.errstate(over="ignore"):  # spans near 1e308 overflow to inf: refused below
        diagonal = float(np.linalg.norm(high - low))
    if largest > MAX_COORDINATE:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{what}: a coordinate of magnitude {largest:.3g} m lies outside the sane range "
            f"+-{MAX_COORDINATE:g} m{_millimetre_hint(largest, diagonal)}",
        )
    if diagonal > MAX_EXTENT:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{what}: bounding-box diagonal {diagonal:.3g} m exceeds the {MAX_EXTENT:g} m "
            f"of any graspable object{_millimetre_hint(largest, diagonal)}",
        )
    if diagonal < MIN_EXTENT:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{what}: bounding-box diagonal {diagonal:.3g} m is below the {MIN_EXTENT:g} m "
            f"of any graspable object",
        )
