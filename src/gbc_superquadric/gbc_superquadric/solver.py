"""Batched Levenberg-Marquardt for many superquadric candidates at once.

Parameter vector (14, in the fitter's normalised units, see fit.py):
    0-2 centre t, 3-5 rotation vector r (rotation R = R0 Rodrigues(r), R0 per candidate),
    6-8 a1 a2 a3, 9 e1, 10 e2, 11 kx, 12 ky, 13 bend.
The residual of a point p is the radial distance (EMS) of R^T (p - t) after un-bending and
un-tapering. Every candidate (axis ordering, deformation) is one row of a batch: one numpy
pass evaluates all residuals and their analytic Jacobians (chain rule through the
un-bending and the un-tapering), so the Python overhead is paid once per iteration, not
once per restart and parameter; candidates may carry their own point sets (the parts of an
object in one batch). Bounds are enforced by projecting each step onto the box.
"""

from __future__ import annotations

import numpy as np

from gbc_superquadric.model import (
    MAX_LOG_SCALE,
    MIN_TAPER_FACTOR,
    SMALL_CURVATURE,
    TINY,
    radial_distance,
    unbend_points,
    untaper,
)

PARAMETER_COUNT = 14
T, R, A, E1, E2, KX, KY, BEND = slice(0, 3), slice(3, 6), slice(6, 9), 9, 10, 11, 12, 13
RX, RY, RZ = 3, 4, 5
A1, A2, A3 = 6, 7, 8
SECTION = slice(A1, A2 + 1)  # a1 a2, the half-sizes across the axis
EXPONENTS = slice(E1, E2 + 1)  # e1 e2
TAPER = slice(KX, KY + 1)  # kx ky
SHAPE = slice(A1, BEND + 1)  # a1 a2 a3 e1 e2 kx ky bend, the order of Superquadric.shape_parameters
DEFORMATION = slice(KX, BEND + 1)  # kx ky bend
# Columns of a shape row params[:, SHAPE] (and of its derivatives d_shape): each slot less
# SHAPE's start.
SHAPE_COLUMNS = tuple(slot - SHAPE.start for slot in (A1, A2, A3, E1, E2, KX, KY, BEND))
SHAPE_A1, SHAPE_A2, SHAPE_A3, SHAPE_E1, SHAPE_E2, SHAPE_KX, SHAPE_KY, SHAPE_BEND = SHAPE_COLUMNS
# |bend| <= BEND_RADIUS_LIMIT * 2 a3 / a1 keeps the centre of curvature (radius 2 a3 / |bend|)
# outside the section, where un-bending is one-to-one; without it a tiny a3 with a half-turn
# bend "explains" any blob.
BEND_RADIUS_LIMIT = 1.0
INITIAL_DAMPING = 1e-3
# Marquardt's schedule: lambda is divided by DAMPING_DECREASE after an accepted step (towards
# Gauss-Newton) and multiplied by DAMPING_INCREASE after a rejected one (towards gradient
# descent), never below MIN_DAMPING; a candidate stops when its cost falls by less than
# MIN_RELATIVE_GAIN or lambda exceeds MAX_DAMPING (no step helps any more).
DAMPING_DECREASE, DAMPING_INCREASE = 3.0, 4.0
MIN_DAMPING, MAX_DAMPING = 1e-9, 1e8
MIN_RELATIVE_GAIN = 1e-7
# Floor of the Marquardt scale diag J^T J, relative to its largest entry: a free parameter
# the residuals do not see still gets a regular system.
MIN_SCALE = 1e-12
# Floor of |grad r| in the distance weights (r / |grad r| is a distance near the surface).
MIN_GRADIENT = 0.1


def project(params: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Clip to the box bounds, then limit the bend by the arc radius (see above)."""
    params = np.clip(params, lower, upper)
    limit = BEND_RADIUS_LIMIT * 2.0 * params[:, A3] / params[:, A1]
    params[:, BEND] = np.clip(params[:, BEND], -limit, limit)
    return params


def rodrigues(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (B, 3, 3) of rotation vectors (B, 3): cos I + sinc K + c r r^T,
    with c = (1 - cos t) / t^2 = 2 sin^2(t / 2) / t^2 (no cancellation for small t)."""
    theta = np.sqrt(np.einsum("bi,bi->b", rotvec, rotvec))
    small = theta < 1e-8
    t = np.where(small, 1.0, theta)
    s = np.where(small, 1.0, np.sin(t) / t)
    half = np.sin(0.5 * t) / t
    c = np.where(small, 0.5, 2.0 * half * half)
    x, y, z = (s[:, None] * rotvec).T
    zero = np.zeros_like(x)
    skew = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=1).reshape(-1, 3, 3)
    out = (c[:, None, None] * rotvec[:, :, None]) * rotvec[:, None, :] + skew
    out += np.cos(theta)[:, None, None] * np.eye(3)
    return out


def rotations(params: np.ndarray, base: np.ndarray) -> np.ndarray:
    """R = R0 Rodrigues(r) for params (B, 14) and base rotations R0 (B, 3, 3)."""
    rotvec = params[:, R]
    if not rotvec.any():
        return base
    return base @ rodrigues(rotvec)


def local_points(params: np.ndarray, base: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 3) or (B, N, 3) in each candidate's canonical frame, (B, N, 3)."""
    rot = rotations(params, base)
    return points @ rot - np.einsum("bi,bij->bj", params[:, T], rot)[:, None, :]


def shape_residuals(local: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Radial residuals (B, N) of canonical points (B, N, 3) for shape rows (B, 8).

    Un-bending and un-tapering are skipped when the whole batch has none (exactly the
    identity then), which makes the plain restarts cheaper.
    """
    col = shape[:, :, None]
    a1, a2, a3, e1, e2, kx, ky, bend = (col[:, column] for column in SHAPE_COLUMNS)
    X, Y, Z = local[..., 0], local[..., 1], local[..., 2]
    if bend.any():
        X, Y, Z = unbend_points(X, Y, Z, a3, bend)
    if kx.any() or ky.any():
        X, Y, Z = untaper(X, Y, Z, a3, kx, ky)
    return radial_distance(X, Y, Z, a1, a2, a3, e1, e2)


def residuals(params: np.ndarray, base: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Radial residuals (B, N) of the points (N, 3) or (B, N, 3) for B parameter vectors."""
    return shape_residuals(local_points(params, base, points), params[:, SHAPE])


def _divide(value: np.ndarray, coordinate: np.ndarray) -> np.ndarray:
    """value / coordinate, 0 where the coordinate is 0 (the values there vanish faster)."""
    return np.divide(value, coordinate, out=np.zeros_like(value), where=coordinate != 0.0)


def _radial_with_gradient(x, y, z, a1, a2, a3, e1, e2):
    """Radial residual r of undeformed canonical points and its analytic derivatives.

    Returns (r, dr/d(x, y, z) as 3 arrays, dr/d(a1, a2, a3, e1, e2) as 5 arrays). Same log
    domain as model.log_inside_outside: with l = log|x / a1| etc., A = 2 l_x / e2,
    B = 2 l_y / e2, S = lse(A, B), C = e2 S / e1, D = 2 l_z / e1, L = log F = lse(C, D), the
    weights s_A = exp(A - S), s_B = 1 - s_A, s_C = exp(C - L), s_D = 1 - s_C are the softmax
    shares, and r = |q| (1 - w), w = F^(-e1/2). Every factor 1 / x comes with a share that
    vanishes faster than x, so it is guarded.
    """
    lx = np.log(np.maximum(np.abs(x / a1), TINY))
    ly = np.log(np.maximum(np.abs(y / a2), TINY))
    lz = np.log(np.maximum(np.abs(z / a3), TINY))
    two_e1, two_e2 = 2.0 / e1, 2.0 / e2
    A, B, D = two_e2 * lx, two_e2 * ly, two_e1 * lz
    S = np.logaddexp(A, B)
    C = (e2 / e1) * S
    L = np.logaddexp(C, D)
    sA = np.exp(A - S)
    sB = 1.0 - sA
    sC = np.exp(C - L)
    sD = 1.0 - sC
    exponent = -0.5 * e1 * L
    unclipped = np.abs(exponent) < MAX_LOG_SCALE
    w = np.exp(np.clip(exponent, -MAX_LOG_SCALE, MAX_LOG_SCALE))
    rho = np.sqrt(x * x + y * y + z * z)
    r = rho * (1.0 - w)
    # dr/dL at fixed |q| (0 where the clip is active: w is constant there).
    rho_w = rho * w
    dL = np.where(unclipped, (0.5 * e1) * rho_w, 0.0)
    g_log = dL * sC * two_e1  # dr/dl_x = g_log s_A, dr/dl_y = g_log s_B
    gx_log, gy_log, gz_log = g_log * sA, g_log * sB, dL * sD * two_e1
    radial = _divide(1.0 - w, rho)
    d_x = _divide(gx_log, x) + radial * x
    d_y = _divide(gy_log, y) + radial * y
    d_z = _divide(gz_log, z) + radial * z
    d_a1, d_a2, d_a3 = -gx_log / a1, -gy_log / a2, -gz_log / a3
    # dL/de1 = -(s_C C + s_D D) / e1 and dL/de2 = s_C (S - s_A A - s_B B) / e1; w depends on
    # e1 directly as well as through L.
    d_e1 = np.where(unclipped, 0.5 * rho_w * (L - (sC * C + sD * D)), 0.0)
    d_e2 = dL * sC * (S - sA * A - sB * B) / e1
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


def _unbend_with_gradient(Xb, Zb, a3, bend):
    """`model.unbend_points` (x and z; y is unchanged) and its analytic derivatives.

    With k = bend / (2 a3), u = 1 - k Xb, v = k Zb, h = |(u, v)|, theta = atan2(v, u):
    X = (1 - h) / k and Z = theta / k, so dX/dXb = u / h, dX/dZb = -v / h,
    dZ/dXb = v / h^2, dZ/dZb = u / h^2; the k derivatives, written without cancellation
    where possible, switch to their Taylor series where k |p| < 1e-3 (theta / k - theta' is
    a difference of nearly equal terms there). a3 and bend enter only through k.
    """
    k = bend / (2.0 * a3)
    k = np.where(np.abs(k) < SMALL_CURVATURE, SMALL_CURVATURE, k)
    u = 1.0 - k * Xb
    v = k * Zb
    h2 = u * u + v * v
    h = np.sqrt(h2)
    rho2 = Xb * Xb + Zb * Zb
    X = (2.0 * Xb - k * rho2) / (1.0 + h)
    theta = np.arctan2(v, u)
    Z = theta / k
    dX_dXb, dX_dZb = u / h, -v / h
    dZ_dXb, dZ_dZb = v / h2, u / h2
    # dX/dk from X = (2 Xb - k rho^2) / (1 + h), dh/dk = (k rho^2 - Xb) / h.
    dh_dk = (k * rho2 - Xb) / h
    dX_dk = -(rho2 * (1.0 + h) + (2.0 * Xb - k * rho2) * dh_dk) / ((1.0 + h) * (1.0 + h))
    # dZ/dk = (k theta_k - theta) / k^2, theta_k = (u Zb + v Xb) / h^2; series for small k:
    # Z = Zb + k Xb Zb + k^2 (Xb^2 Zb - Zb^3 / 3) + O(k^3).
    small = np.abs(k) * np.sqrt(rho2) < 1e-3
    k_safe = np.where(small, 1.0, k)
    direct = (k_safe * (u * Zb + v * Xb) / h2 - theta) / (k_safe * k_safe)
    series = Xb * Zb + 2.0 * k * (Xb * Xb * Zb - Zb * Zb * Zb / 3.0)
    dZ_dk = np.where(small, series, direct)
    return X, Z, (dX_dXb, dX_dZb, dZ_dXb, dZ_dZb), (dX_dk, dZ_dk), k


def residuals_and_gradients(local: np.ndarray, shape: np.ndarray):
    """Residuals (B, N) of canonical points (B, N, 3) for shapes (B, 8) and their analytic
    derivatives: d/d(local) (B, N, 3) and d/d(shape) (B, N, 8).
    """
    col = shape[:, :, None]
    a1, a2, a3, e1, e2, kx, ky, bend = (col[:, column] for column in SHAPE_COLUMNS)
    X, Y, Z = local[..., 0], local[..., 1], local[..., 2]
    count, n = X.shape
    d_shape = np.zeros((count, n, len(SHAPE_COLUMNS)))
    d_local = np.empty((count, n, 3))
    bent = bool(bend.any())
    if bent:
        Xu, Zu, (xx, xz, zx, zz), (xk, zk), k = _unbend_with_gradient(X, Z, a3, bend)
        Yu = Y
    else:
        Xu, Yu, Zu = X, Y, Z
    tapered = bool(kx.any() or ky.any())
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
        d_shape[..., SHAPE_KX] = gx * dx["kx"]
        d_shape[..., SHAPE_KY] = gy * dy["ky"]
    else:
        gXu, gYu, gZu = gx, gy, gz
    # Back through the un-bending: k = bend / (2 a3), dk/dbend = 1 / (2 a3), dk/da3 = -k / a3.
    if bent:
        d_local[..., 0] = gXu * xx + gZu * zx
        d_local[..., 2] = gXu * xz + gZu * zz
        gk = gXu * xk + gZu * zk
        ga3 = ga3 - gk * (k / a3)
        d_shape[..., SHAPE_BEND] = gk / (2.0 * a3)
    else:
        d_local[..., 0] = gXu
        d_local[..., 2] = gZu
    d_local[..., 1] = gYu
    d_shape[..., SHAPE_A1], d_shape[..., SHAPE_A2], d_shape[..., SHAPE_A3] = ga1, ga2, ga3
    d_shape[..., SHAPE_E1], d_shape[..., SHAPE_E2] = ge1, ge2
    return r, d_local, d_shape


def distance_weights(gradient: np.ndarray) -> np.ndarray:
    """1 / |grad r| of point gradients (..., 3): r times it is the Euclidean distance to the
    surface to first order (selection.first_order_distance), capped at 1 / MIN_GRADIENT."""
    return 1.0 / np.maximum(np.sqrt(np.einsum("...i,...i->...", gradient, gradient)), MIN_GRADIENT)


def jacobians(
    params: np.ndarray, base: np.ndarray, points: np.ndarray, free: np.ndarray,
    weighted: bool = False,
):
    """Residuals (B, N) and Jacobians (B, N, 14) at rotation vector r = 0; columns of fixed
    parameters are zero. `points` is (N, 3), shared, or (B, N, 3), one set per candidate.
    With `weighted`, also the distance weights (B, N) (else None), which the residuals and
    Jacobian rows are then multiplied by (the weights' own derivatives are left out).

    Pose columns come from the residual's gradient g in the canonical frame:
    d/dt = -R g and, for R(d) = R Rodrigues(d), d/dd = g x local.
    """
    local = local_points(params, base, points)
    current, g, d_shape = residuals_and_gradients(local, params[:, SHAPE])
    weights = distance_weights(g) if weighted else None
    rot = rotations(params, base)
    jac = np.empty((params.shape[0], local.shape[1], PARAMETER_COUNT))
    jac[:, :, T] = -g @ np.swapaxes(rot, 1, 2)
    lx, ly, lz = local[..., 0], local[..., 1], local[..., 2]
    gx, gy, gz = g[..., 0], g[..., 1], g[..., 2]
    jac[:, :, RX] = gy * lz - gz * ly
    jac[:, :, RY] = gz * lx - gx * lz
    jac[:, :, RZ] = gx * ly - gy * lx
    jac[:, :, SHAPE] = d_shape
    jac *= free[:, None, :]
    if weighted:
        jac *= weights[..., None]
        return current * weights, jac, weights
    return current, jac


def one_sided(current: np.ndarray, jac: np.ndarray | None, start: int | None, weight: float) -> None:
    """In place: points from column `start` on are known to lie outside the solid (seen free
    space); each counts only while inside (negative residual), times `weight`."""
    if start is None:
        return
    tail = current[:, start:]
    outside = tail >= 0.0
    tail[outside] = 0.0
    tail *= weight
    if jac is not None:
        rows = jac[:, start:]
        rows[outside] = 0.0
        rows *= weight


def _rows(points: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The point sets of candidates `index`: shared (N, 3) points or their rows of (B, N, 3)."""
    return points if points.ndim == 2 else points[index]


def levenberg_marquardt(
    params: np.ndarray,
    base: np.ndarray,
    points: np.ndarray,
    free: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    iterations: int,
    weighted: bool = False,
    outside_from: int | None = None,
    outside_weight: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimise the sum of squared residuals for every candidate.

    With `weighted`, the residuals are divided by |grad r| (first-order Euclidean distances,
    less biased by noise than the radial ones, whose weight grows where the ray from the
    centre meets the surface obliquely: at a box's edges); the weights are held fixed
    between Jacobian updates (iteratively reweighted), and the returned cost is the
    weighted one.

    `points` is (N, 3), shared by all candidates, or (B, N, 3), one set per candidate (the
    parts of one object fitted in one batch). Returns (params, base, cost): the rotation
    of candidate b is base[b] (params' r = 0).

    Marquardt scaling (damping proportional to diag J^T J, i.e. x_scale='jac'), lambda
    following the schedule of DAMPING_DECREASE and DAMPING_INCREASE; a candidate stops when
    its cost falls by less than MIN_RELATIVE_GAIN relative or lambda exceeds MAX_DAMPING.
    Fixed parameters have zero Jacobian columns; a unit diagonal keeps their step at 0.

    Points from row `outside_from` on are seen free space (free_space.py): one-sided
    residuals (`one_sided`) that only a solid containing them pays for, times
    `outside_weight`; the returned cost includes them.
    """
    params = project(params.astype(np.float64, copy=True), lower, upper)
    # Start at r = 0 (rotation bounds then bound each step); a copy, the input stays as it is.
    base = np.array(rotations(params, base), dtype=np.float64)
    params[:, R] = 0.0
    free = free.astype(np.float64)
    fixed = 1.0 - free
    count = params.shape[0]
    current = residuals(params, base, points)
    one_sided(current, None, outside_from, outside_weight)
    cost = np.einsum("bn,bn->b", current, current)
    damping = np.full(count, INITIAL_DAMPING)
    active = np.ones(count, dtype=bool)
    need_jac = np.ones(count, dtype=bool)
    normal = np.zeros((count, PARAMETER_COUNT, PARAMETER_COUNT))
    gradient = np.zeros((count, PARAMETER_COUNT))
    diagonal = np.arange(PARAMETER_COUNT)
    weights = np.ones_like(current)
    if weighted and iterations == 0:
        current, _, weights = jacobians(params, base, points, free, weighted=True)
        one_sided(current, None, outside_from, outside_weight)
        cost = np.einsum("bn,bn->b", current, current)
    for _ in range(iterations):
        update = np.flatnonzero(active & need_jac)
        if update.size:
            if weighted:
                # New weights: the current residuals and cost are re-expressed with them.
                residual, jac, weights[update] = jacobians(
                    params[update], base[update], _rows(points, update), free[update], True
                )
                one_sided(residual, jac, outside_from, outside_weight)
                current[update] = residual
                cost[update] = np.einsum("bn,bn->b", current[update], current[update])
            else:
                residual, jac = jacobians(params[update], base[update], _rows(points, update), free[update])
                one_sided(residual, jac, outside_from, outside_weight)
            jac_t = np.swapaxes(jac, 1, 2)
            normal[update] = jac_t @ jac
            gradient[update] = (jac_t @ current[update][..., None])[..., 0]
        run = np.flatnonzero(active)
        if run.size == 0:
            break
        system = normal[run]
        diag = system[:, diagonal, diagonal]
        scale = np.maximum(diag, MIN_SCALE * (1.0 + diag.max(axis=1, keepdims=True)))
        system[:, diagonal, diagonal] = diag + damping[run, None] * scale + fixed[run]
        step = np.linalg.solve(system, -gradient[run][..., None])[..., 0]
        trial = project(params[run] + step, lower, upper)
        trial_base = base[run] @ rodrigues(trial[:, R])
        trial[:, R] = 0.0
        trial_res = residuals(trial, trial_base, _rows(points, run)) * weights[run]
        one_sided(trial_res, None, outside_from, outside_weight)
        trial_cost = np.einsum("bn,bn->b", trial_res, trial_res)
        better = np.isfinite(trial_cost) & (trial_cost < cost[run])
        accepted = run[better]
        gain = (cost[accepted] - trial_cost[better]) / np.maximum(cost[accepted], TINY)
        # The accepted rotation is folded into the base: the Jacobian is always at r = 0.
        params[accepted] = trial[better]
        base[accepted] = trial_base[better]
        current[accepted] = trial_res[better]
        cost[accepted] = trial_cost[better]
        damping[accepted] = np.maximum(damping[accepted] / DAMPING_DECREASE, MIN_DAMPING)
        rejected = run[~better]
        damping[rejected] *= DAMPING_INCREASE
        need_jac[:] = False
        need_jac[accepted] = True
        active[accepted[gain < MIN_RELATIVE_GAIN]] = False
        active[rejected[damping[rejected] > MAX_DAMPING]] = False
    return params, base, cost
