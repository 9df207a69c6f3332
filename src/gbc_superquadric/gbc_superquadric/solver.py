"""Batched Levenberg-Marquardt for many superquadric candidates at once.

Parameter vector (14, in the fitter's normalised units, see fit.py):
    0-2 centre t, 3-5 rotation vector r (rotation R = R0 Rodrigues(r), R0 per candidate),
    6-8 a1 a2 a3, 9 e1, 10 e2, 11 kx, 12 ky, 13 bend.
The residual of a point p is the radial distance (EMS) of R^T (p - t) after un-bending and
un-tapering. Every candidate (axis ordering, deformation) is one row of a batch: one numpy
pass evaluates all residuals, and the forward-difference Jacobian of all candidates is one
more pass over a (B * 14, N) batch, so the Python overhead is paid once per iteration, not
once per restart and parameter. Bounds are enforced by projecting each step onto the box.
"""

from __future__ import annotations

import numpy as np

from gbc_superquadric.model import radial_distance, unbend_points, untaper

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


def jacobians(
    params: np.ndarray, base: np.ndarray, points: np.ndarray, free: np.ndarray, current: np.ndarray
) -> np.ndarray:
    """Jacobians (B, N, 14) at rotation vector r = 0; columns of fixed parameters are zero.

    Pose columns come from the residual's gradient g in the canonical frame (3 forward
    differences): d/dt = -R g and, for R(δ) = R Rodrigues(δ), d/dδ = g x local. Shape
    columns are forward differences of the shape residual at fixed canonical points.
    """
    count = params.shape[0]
    local = local_points(params, base, points)
    shape = params[:, 6:]
    used = np.flatnonzero(free[:, 6:].any(axis=0))
    rows = 3 + used.size
    steps = FD_STEP * (1.0 + np.abs(shape[:, used]))
    shifted_shape = np.repeat(shape[:, None, :], rows, axis=1)
    shifted_shape[:, 3 + np.arange(used.size), used] += steps
    shifted_local = np.repeat(local[:, None], rows, axis=1)
    coordinate_step = FD_STEP
    for axis in range(3):
        shifted_local[:, axis, :, axis] += coordinate_step
    flat = shape_residuals(
        shifted_local.reshape(count * rows, -1, 3), shifted_shape.reshape(count * rows, 8)
    ).reshape(count, rows, -1)
    diff = flat - current[:, None, :]
    gradient = np.swapaxes(diff[:, :3] / coordinate_step, 1, 2)  # (B, N, 3)
    rot = rotations(params, base)
    jac = np.zeros((count, points.shape[0], PARAMETER_COUNT))
    jac[:, :, T] = -gradient @ np.swapaxes(rot, 1, 2)
    jac[:, :, R] = np.cross(gradient, local)
    jac[:, :, 6 + used] = np.swapaxes(diff[:, 3:] / steps[:, :, None], 1, 2)
    jac *= free[:, None, :]
    return jac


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
            jac = jacobians(params[update], base[update], points, free[update], current[update])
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
