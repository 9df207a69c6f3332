"""Forward and inverse model of a tapered, bent superquadric (conventions of gbc_common.model).

Canonical frame: axis z, half-sizes a1 (x), a2 (y), a3 (z). A canonical point (x, y, z)
of the plain superellipsoid is first tapered,

    X = (kx z / a3 + 1) x,    Y = (ky z / a3 + 1) y,    Z = z,

then bent: the z axis becomes a circular arc of length 2 a3 in the x-z plane that subtends
the angle `bend`, so its curvature is k = bend / (2 a3) and its centre lies at (1/k, 0, 0)
(bend > 0 curves towards +x). A point at height z and offset X from the axis goes to

    X' = X cos(kz) + (1 - cos(kz)) / k,    Y' = Y,    Z' = sin(kz) / k - X sin(kz),

i.e. cross sections stay planar and normal to the arc. Both maps are written with
sinc-style terms so that k -> 0 is exact, not a division by zero.

Every function here works on batches: parameters broadcast as (..., 1) against points
(..., N), so the fitter evaluates many parameter vectors (finite-difference Jacobians,
restarts) in one numpy call.
"""

from __future__ import annotations

import numpy as np

from gbc_common.model import Superquadric

# Smallest |coordinate / size| inside logarithms; keeps log() finite on the axes.
TINY = 1e-300
# Taper factors (1 + k z / a3) below this are clamped, so un-tapering never divides by 0.
MIN_TAPER_FACTOR = 0.02
# |k| below this (curvature times size, dimensionless) is treated with the k -> 0 series.
SMALL_CURVATURE = 1e-9
# log F^(-e1/2), the scale onto the surface along the ray, is clipped to +-this, so the
# scale and its products stay finite.
MAX_LOG_SCALE = 60.0


def _sinc(u: np.ndarray) -> np.ndarray:
    """sin(u) / u, 1 at u = 0."""
    return np.sinc(u / np.pi)


def signed_power(value: np.ndarray, exponent: np.ndarray | float) -> np.ndarray:
    """sign(v) |v|^e, finite for v = 0 and small e."""
    return np.sign(value) * np.abs(value) ** exponent


# ---------------------------------------------------------------- deformations (canonical)


def taper(x, y, z, a3, kx, ky):
    """Tapered coordinates (X, Y, Z) of canonical points."""
    return (kx * z / a3 + 1.0) * x, (ky * z / a3 + 1.0) * y, z


def untaper(X, Y, Z, a3, kx, ky):
    """Inverse of `taper`; the factors are clamped at MIN_TAPER_FACTOR (points beyond the tip)."""
    fx = np.maximum(kx * Z / a3 + 1.0, MIN_TAPER_FACTOR)
    fy = np.maximum(ky * Z / a3 + 1.0, MIN_TAPER_FACTOR)
    return X / fx, Y / fy, Z


def bend_points(X, Y, Z, a3, bend):
    """Bend tapered points (X, Y, Z) so the z axis becomes the arc described above."""
    k = bend / (2.0 * a3)
    theta = k * Z
    half = _sinc(0.5 * theta)
    # (1 - cos t) / k = k z^2 / 2 * sinc(t / 2)^2 and sin(t) / k = z sinc(t), exact at k = 0.
    Xb = X * np.cos(theta) + 0.5 * k * Z * Z * half * half
    Zb = Z * _sinc(theta) - X * np.sin(theta)
    return Xb, Y, Zb


def unbend_points(Xb, Yb, Zb, a3, bend):
    """Inverse of `bend_points` for points on the axis side of the centre of curvature."""
    k = bend / (2.0 * a3)
    k = np.where(np.abs(k) < SMALL_CURVATURE, SMALL_CURVATURE, k)
    u = 1.0 - k * Xb
    v = k * Zb
    h = np.hypot(u, v)  # = 1 - k X, the scaled distance from the centre of curvature
    # X = (1 - h) / k written without cancellation: (1 - h^2) / (k (1 + h)).
    X = (2.0 * Xb - k * (Xb * Xb + Zb * Zb)) / (1.0 + h)
    Z = np.arctan2(v, u) / k
    return X, Yb, Z


# ---------------------------------------------------------------- implicit function


def log_inside_outside(x, y, z, a1, a2, a3, e1, e2):
    """log F of eq. 4 at canonical (undeformed) points, computed in the log domain.

    F < 1 inside, 1 on the surface, > 1 outside. Working with logs keeps F finite for
    exponents down to 0.1 (|x/a|^20) and for points on the axes (log 0 -> a large negative).
    """
    lx = np.log(np.maximum(np.abs(x / a1), TINY))
    ly = np.log(np.maximum(np.abs(y / a2), TINY))
    lz = np.log(np.maximum(np.abs(z / a3), TINY))
    section = np.logaddexp(2.0 / e2 * lx, 2.0 / e2 * ly)
    return np.logaddexp(e2 / e1 * section, 2.0 / e1 * lz)


def radial_distance(x, y, z, a1, a2, a3, e1, e2):
    """Signed radial distance |p| (1 - F^(-e1/2)) to the superellipsoid (EMS's residual).

    F is homogeneous of degree 2/e1, so p F^(-e1/2) is the surface point on the ray from
    the centre through p; positive outside. Exponents are clipped so that F^(-e1/2) stays
    finite for points at the centre.
    """
    log_f = log_inside_outside(x, y, z, a1, a2, a3, e1, e2)
    scale = np.exp(np.clip(-0.5 * e1 * log_f, -MAX_LOG_SCALE, MAX_LOG_SCALE))
    return np.sqrt(x * x + y * y + z * z) * (1.0 - scale)


# ---------------------------------------------------------------- whole superquadrics


def to_canonical(sq: Superquadric, points: np.ndarray) -> np.ndarray:
    """Object-frame points (N, 3) in the superquadric's (deformed) canonical frame."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return (points - sq.position) @ sq.rotation_matrix()


def undeform(sq: Superquadric, local: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Un-bend then un-taper points of the deformed canonical frame."""
    X, Y, Z = unbend_points(local[:, 0], local[:, 1], local[:, 2], sq.a3, sq.bend)
    return untaper(X, Y, Z, sq.a3, sq.kx, sq.ky)


def inside_outside(sq: Superquadric, points: np.ndarray) -> np.ndarray:
    """F (eq. 4) of object-frame points after un-bending and un-tapering: <1 in, 1 on, >1 out.

    Values are clipped to [1e-300, 1e300] so they are always finite.
    """
    x, y, z = undeform(sq, to_canonical(sq, points))
    log_f = log_inside_outside(x, y, z, sq.a1, sq.a2, sq.a3, sq.e1, sq.e2)
    return np.exp(np.clip(log_f, -690.0, 690.0))


def deform(sq: Superquadric, x, y, z) -> np.ndarray:
    """Canonical undeformed points -> object frame (taper, bend, rotate, translate), (N, 3)."""
    X, Y, Z = taper_and_bend(x, y, z, sq.a3, sq.kx, sq.ky, sq.bend)
    return np.stack([X, Y, Z], axis=-1) @ sq.rotation_matrix().T + sq.position


def taper_and_bend(x, y, z, a3, kx, ky, bend):
    """Canonical undeformed points -> the deformed canonical frame (X, Y, Z)."""
    return bend_points(*taper(x, y, z, a3, kx, ky), a3, bend)


def canonical_surface(a1, a2, a3, e1, e2, eta: np.ndarray, omega: np.ndarray):
    """Undeformed canonical surface points (x, y, z) at latitudes eta in [-pi/2, pi/2] and
    longitudes omega (parameters scalars, or arrays broadcasting against the angles)."""
    ce = signed_power(np.cos(eta), e1)
    x = a1 * ce * signed_power(np.cos(omega), e2)
    y = a2 * ce * signed_power(np.sin(omega), e2)
    z = a3 * signed_power(np.sin(eta), e1)
    return x, y, z


def parametric_points(sq: Superquadric, eta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Surface points at latitudes eta in [-pi/2, pi/2] and longitudes omega, object frame."""
    return deform(sq, *canonical_surface(sq.a1, sq.a2, sq.a3, sq.e1, sq.e2, eta, omega))


def outward_normals(sq: Superquadric, points: np.ndarray) -> np.ndarray:
    """Unit outward normals at (near-)surface points: the gradient of log F(undeform(p)).

    Central differences of the composed implicit function, so tapering and bending are
    included without hand-derived Jacobians; the step is 1e-5 of the smallest half-size.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    step = 1e-5 * min(sq.a1, sq.a2, sq.a3)
    local = to_canonical(sq, points)
    gradient = np.empty_like(local)
    for axis in range(3):
        offset = np.zeros(3)
        offset[axis] = step
        plus = log_inside_outside(*undeform(sq, local + offset), sq.a1, sq.a2, sq.a3, sq.e1, sq.e2)
        minus = log_inside_outside(*undeform(sq, local - offset), sq.a1, sq.a2, sq.a3, sq.e1, sq.e2)
        gradient[:, axis] = plus - minus
    normals = gradient @ sq.rotation_matrix().T
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    fallback = points - sq.position  # a flat spot of F: the direction from the centre
    normals = np.where(length > 1e-300, normals / np.maximum(length, 1e-300), fallback)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0, normals / np.maximum(length, 1e-300), np.array([0.0, 0.0, 1.0]))
