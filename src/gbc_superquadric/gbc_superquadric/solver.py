"""Batched Levenberg-Marquardt for many superquadric candidates at once.

Parameter vector (14, in the fitter's normalised units, see fit.py):
    0-2 centre t, 3-5 rotation vector r (rotation R = R0 Rodrigues(r), R0 per candidate),
    6-8 a1 a2 a3, 9 e1, 10 e2, 11 kx, 12 ky, 13 bend.
The residual of a point p is the radial distance (EMS) of R^T (p - t) after un-bending and
un-tapering. Every candidate (axis ordering, deformation) is one row of a batch: one numpy
pass evaluates all residuals and their analytic Jacobians (chain rule through the
un-tapering; the un-bending map, which has no logarithms, by forward differences), so the
Python overhead is paid once per iteration, not once per restart and parameter. Bounds
are enforced by projecting each step onto the box.
"""

from __future__ import annotations

import numpy as np

from gbc_superquadric.model import (
    MIN_TAPER_FACTOR,
    TINY,
    radial_distance,
    unbend_points,
    untaper,
)

PARAMETER_COUNT = 14
T, R, A, E1, E2, KX, KY, BEND = slice(0, 3), slice(3, 6), slice(6, 9), 9, 10, 11, 12, 13
FD_STEP = 1e-6
# |bend| <= BEND_RADIUS_LIMIT * 2 a3 / a1 keeps the centre of curvature (radius 2 a3 / |bend|)
# outside the section, where un-bending is one-to-one; without it a tiny a3 with a half-turn
# bend "explains" any blob.
BEND_RADIUS_LIMIT = 1.0


def project(params: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Clip to the box bounds, then limit the bend by the arc radius (see above)."""
    params = np.clip(params, lower, upper)
    limit = BEND_RADIUS_LIMIT * 2.0 * params[:, 8] / params[:, 6]
    params[:, BEND] = np.clip(params[:, BEND], -limit, limit)
    return params


def rodrigues(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (B, 3, 3) of rotation vectors (B, 3): cos I + sinc K + c r r^T."""
    theta = np.sqrt(np.einsum("bi,bi->b", rotvec, rotvec))
    s = np.sinc(theta / np.pi)  # sin(t) / t
    c = 0.5 * np.sinc(theta / (2 * np.pi)) ** 2  # (1 - cos t) / t^2
    out = (c[:, None, None] * rotvec[:, :, None]) * rotvec[:, None, :]
    out[:, [0, 1, 2], [0, 1, 2]] += np.cos(theta)[:, None]
    sr = s[:, None] * rotvec
    out[:, 0, 1] -= sr[:, 2]
    out[:, 0, 2] += sr[:, 1]
    out[:, 1, 0] += sr[:, 2]
    out[:, 1, 2] -= sr[:, 0]
    out[:, 2, 0] -= sr[:, 1]
    out[:, 2, 1] += sr[:, 0]
    return out


def rotations(params: np.ndarray, base: np.ndarray) -> np.ndarray:
    """R = R0 Rodrigues(r) for params (B, 14) and base rotations R0 (B, 3, 3)."""
    rotvec = params[:, R]
    if not rotvec.any():
        return base
    return base @ rodrigues(rotvec)


def local_points(params: np.ndarray, base: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 3) in each candidate's canonical frame, (B, N, 3)."""
    return (points[None, :, :] - params[:, None, T]) @ rotations(params, base)


def shape_residuals(local: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Radial residuals (B, N) of canonical points (B, N, 3) for shape rows (B, 8).

    Un-bending and un-tapering are skipped when the whole batch has none (exactly the
    identity then), which makes the plain restarts cheaper.
    """
    col = shape[:, :, None]
    a1, a2, a3, e1, e2, kx, ky, bend = (col[:, i] for i in range(8))
    X, Y, Z = local[..., 0], local[..., 1], local[..., 2]
    if np.any(bend != 0.0):
        X, Y, Z = unbend_points(X, Y, Z, a3, bend)
    if np.any(kx != 0.0) or np.any(ky != 0.0):
        X, Y, Z = untaper(X, Y, Z, a3, kx, ky)
    return radial_distance(X, Y, Z, a1, a2, a3, e1, e2)


def residuals(params: np.ndarray, base: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Radial residuals (B, N) of the points (N, 3) for B parameter vectors."""
    return shape_residuals(local_points(params, base, points), params[:, 6:])


def _radial_with_gradient(x, y, z, a1, a2, a3, e1, e2):
    """Radial residual r of undeformed canonical points and its analytic derivatives.

    Returns (r, dr/d(x, y, z) as 3 arrays, dr/d(a1, a2, a3, e1, e2) as 5 arrays). Same log
    domain as model.log_inside_outside: with l = log|x / a1| etc., A = 2 l_x / e2,
    B = 2 l_y / e2, S = lse(A, B), C = e2 S / e1, D = 2 l_z / e1, L = log F = lse(C, D), the
    weights s_A = exp(A - S) ... are the softmax shares, and r = |q| (1 - w), w = F^(-e1/2).
    Every factor 1 / x comes with a share that vanishes faster than x, so it is guarded.
    """
    lx = np.log(np.maximum(np.abs(x / a1), TINY))
    ly = np.log(np.maximum(np.abs(y / a2), TINY))
    lz = np.log(np.maximum(np.abs(z / a3), TINY))
    A, B, D = 2.0 / e2 * lx, 2.0 / e2 * ly, 2.0 / e1 * lz
    S = np.logaddexp(A, B)
    C = e2 / e1 * S
    L = np.logaddexp(C, D)
    sA, sB = np.exp(A - S), np.exp(B - S)
    sC, sD = np.exp(C - L), np.exp(D - L)
    exponent = -0.5 * e1 * L
    w = np.exp(np.clip(exponent, -60.0, 60.0))
    rho = np.sqrt(x * x + y * y + z * z)
    r = rho * (1.0 - w)
    # dr/dL at fixed |q| (0 where the clip is active: w is constant there).
    dL = np.where(np.abs(exponent) < 60.0, 0.5 * e1 * rho * w, 0.0)
    gx_log = sC * sA * (2.0 / e1)  # dL/dl_x, times 1 / x for dL/dx and -1 / a1 for dL/da1
    gy_log = sC * sB * (2.0 / e1)
    gz_log = sD * (2.0 / e1)
    radial = np.where(rho > 0.0, (1.0 - w) / np.where(rho > 0.0, rho, 1.0), 0.0)

    def over(value, coordinate):
        return np.where(coordinate != 0.0, value / np.where(coordinate != 0.0, coordinate, 1.0), 0.0)

    d_x = dL * over(gx_log, x) + radial * x
    d_y = dL * over(gy_log, y) + radial * y
    d_z = dL * over(gz_log, z) + radial * z
    d_a1 = -dL * gx_log / a1
    d_a2 = -dL * gy_log / a2
    d_a3 = -dL * gz_log / a3
    dL_de1 = -(sC * C + sD * D) / e1
    dL_de2 = sC * (S - sA * A - sB * B) / e1
    # w = exp(-e1 L / 2) depends on e1 directly as well as through L.
    d_e1 = np.where(np.abs(exponent) < 60.0, rho * w * 0.5 * (L + e1 * dL_de1), 0.0)
    d_e2 = dL * dL_de2
    return r, (d_x, d_y, d_z), (d_a1, d_a2, d_a3, d_e1, d_e2)


def _untaper_with_gradient(X, Y, Z, a3, kx, ky):
    """`untaper` and its derivatives: (x, y, z), d(x, y)/d(X, Y, Z, a3, kx, ky)."""
    rx, ry = kx * Z / a3 + 1.0, ky * Z / a3 + 1.0
    fx, fy = np.maximum(rx, MIN_TAPER_FACTOR), np.maximum(ry, MIN_TAPER_FACTOR)
    x, y = X / fx, Y / fy
    # Where the factor is clamped it does not depend on Z, a3 or k.
    cx = np.where(rx > MIN_TAPER_FACTOR, -x / fx, 0.0)  # dx/dfx
    cy = np.where(ry > MIN_TAPER_FACTOR, -y / fy, 0.0)
    dx = {"X": 1.0 / fx, "Z": cx * kx / a3, "a3": -cx * kx * Z / (a3 * a3), "kx": cx * Z / a3}
    dy = {"Y": 1.0 / fy, "Z": cy * ky / a3, "a3": -cy * ky * Z / (a3 * a3), "ky": cy * Z / a3}
    return (x, y, Z), dx, dy


def residuals_and_gradients(local: np.ndarray, shape: np.ndarray):
    """Residuals (B, N) of canonical points (B, N, 3) for shapes (B, 8) and their
    derivatives: d/d(local) (B, N, 3) and d/d(shape) (B, N, 8), analytic except for the
    un-bending map, whose (cheap, log-free) derivatives are forward differences.
    """
    col = shape[:, :, None]
    a1, a2, a3, e1, e2, kx, ky, bend = (col[:, i] for i in range(8))
    X, Y, Z = local[..., 0], local[..., 1], local[..., 2]
    count, n = X.shape
    zeros = np.zeros((count, n))
    # J_b: d(Xu, Yu, Zu) / d(Xl, Yl, Zl, a3, bend) of the un-bending (identity without bend).
    bent = bool(np.any(bend != 0.0))
    if bent:
        Xu, Yu, Zu = unbend_points(X, Y, Z, a3, bend)
        h = FD_STEP * (1.0 + np.maximum(np.abs(X).max(), np.abs(Z).max()))
        xs, _, zs = unbend_points(X + h, Y, Z, a3, bend)
        dXu_dX, dZu_dX = (xs - Xu) / h, (zs - Zu) / h
        xs, _, zs = unbend_points(X, Y, Z + h, a3, bend)
        dXu_dZ, dZu_dZ = (xs - Xu) / h, (zs - Zu) / h
        hb = FD_STEP * (1.0 + np.abs(bend))
        xs, _, zs = unbend_points(X, Y, Z, a3, bend + hb)
        dXu_db, dZu_db = (xs - Xu) / hb, (zs - Zu) / hb
        # The map depends on a3 only through k = bend / (2 a3): d/da3 = -(bend / a3) d/dbend.
        dXu_da3, dZu_da3 = -bend / a3 * dXu_db, -bend / a3 * dZu_db
    else:
        Xu, Yu, Zu = X, Y, Z
    tapered = bool(np.any(kx != 0.0) or np.any(ky != 0.0))
    if tapered:
        (x, y, z), dx, dy = _untaper_with_gradient(Xu, Yu, Zu, a3, kx, ky)
    else:
        x, y, z = Xu, Yu, Zu
    r, (gx, gy, gz), (ga1, ga2, ga3, ge1, ge2) = _radial_with_gradient(x, y, z, a1, a2, a3, e1, e2)
    # Back through the un-tapering: gradient with respect to (Xu, Yu, Zu), a3, kx, ky.
    if tapered:
        gXu, gYu = gx * dx["X"], gy * dy["Y"]
        gZu = gz + gx * dx["Z"] + gy * dy["Z"]
        ga3 = ga3 + gx * dx["a3"] + gy * dy["a3"]
        gkx, gky = gx * dx["kx"], gy * dy["ky"]
    else:
        gXu, gYu, gZu, gkx, gky = gx, gy, gz, zeros, zeros
    # Back through the un-bending.
    if bent:
        gX = gXu * dXu_dX + gZu * dZu_dX
        gZ = gXu * dXu_dZ + gZu * dZu_dZ
        ga3 = ga3 + gXu * dXu_da3 + gZu * dZu_da3
        gbend = gXu * dXu_db + gZu * dZu_db
    else:
        gX, gZ, gbend = gXu, gZu, zeros
    d_local = np.stack([gX, gYu, gZ], axis=-1)
    d_shape = np.stack(
        [np.broadcast_to(g, (count, n)) for g in (ga1, ga2, ga3, ge1, ge2, gkx, gky, gbend)],
        axis=-1,
    )
    return r, d_local, d_shape


def jacobians(params: np.ndarray, base: np.ndarray, points: np.ndarray, free: np.ndarray):
    """Residuals (B, N) and Jacobians (B, N, 14) at rotation vector r = 0; columns of fixed
    parameters are zero.

    Pose columns come from the residual's gradient g in the canonical frame:
    d/dt = -R g and, for R(d) = R Rodrigues(d), d/dd = g x local.
    """
    local = local_points(params, base, points)
    current, gradient, d_shape = residuals_and_gradients(local, params[:, 6:])
    rot = rotations(params, base)
    jac = np.empty((params.shape[0], points.shape[0], PARAMETER_COUNT))
    jac[:, :, T] = -gradient @ np.swapaxes(rot, 1, 2)
    jac[:, :, R] = np.cross(gradient, local)
    jac[:, :, 6:] = d_shape
    jac *= free[:, None, :]
    return current, jac


def levenberg_marquardt(
    params: np.ndarray,
    base: np.ndarray,
    points: np.ndarray,
    free: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    iterations: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimise the sum of squared residuals for every candidate.

    Returns (params, base, cost): the rotation of candidate b is base[b] (params' r = 0).

    Marquardt scaling (damping proportional to diag J^T J, i.e. x_scale='jac'), lambda
    divided by 3 after a successful step and multiplied by 4 after a rejected one; a
    candidate stops when its cost falls by less than 1e-7 relative or lambda explodes.
    """
    params = project(params.astype(np.float64, copy=True), lower, upper)
    base = rotations(params, base)  # start at r = 0 (rotation bounds then bound each step)
    params[:, R] = 0.0
    free = free.astype(np.float64)
    count = params.shape[0]
    current = residuals(params, base, points)
    cost = np.einsum("bn,bn->b", current, current)
    damping = np.full(count, 1e-3)
    active = np.ones(count, dtype=bool)
    need_jac = np.ones(count, dtype=bool)
    normal = np.zeros((count, PARAMETER_COUNT, PARAMETER_COUNT))
    gradient = np.zeros((count, PARAMETER_COUNT))
    eye = np.eye(PARAMETER_COUNT)
    for _ in range(iterations):
        update = np.flatnonzero(active & need_jac)
        if update.size:
            _, jac = jacobians(params[update], base[update], points, free[update])
            jac_t = np.swapaxes(jac, 1, 2)
            normal[update] = jac_t @ jac
            gradient[update] = (jac_t @ current[update][..., None])[..., 0]
        run = np.flatnonzero(active)
        if run.size == 0:
            break
        diag = np.einsum("bii->bi", normal[run])
        scale = np.maximum(diag, 1e-12 * (1.0 + diag.max(axis=1, keepdims=True)))
        fixed = free[run] == 0
        system = normal[run] + (damping[run, None] * scale)[:, :, None] * eye
        system[fixed] = eye[None].repeat(run.size, 0)[fixed]
        rhs = -gradient[run]
        rhs[fixed] = 0.0
        step = np.linalg.solve(system, rhs[..., None])[..., 0]
        trial = project(params[run] + step, lower, upper)
        trial_res = residuals(trial, base[run], points)
        trial_cost = np.einsum("bn,bn->b", trial_res, trial_res)
        better = np.isfinite(trial_cost) & (trial_cost < cost[run])
        accepted = run[better]
        gain = (cost[accepted] - trial_cost[better]) / np.maximum(cost[accepted], 1e-300)
        params[accepted] = trial[better]
        # Fold the accepted rotation into the base so the Jacobian is always taken at r = 0.
        base[accepted] = rotations(params[accepted], base[accepted])
        params[accepted, R] = 0.0
        current[accepted] = trial_res[better]
        cost[accepted] = trial_cost[better]
        damping[accepted] = np.maximum(damping[accepted] / 3.0, 1e-9)
        rejected = run[~better]
        damping[rejected] *= 4.0
        need_jac[:] = False
        need_jac[accepted] = True
        active[accepted[gain < 1e-7]] = False
        active[rejected[damping[rejected] > 1e8]] = False
    return params, base, cost
