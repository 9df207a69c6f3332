"""Fitting one tapered/bent superquadric per part (paper section 4.2).

Steps for one part (`fit_superquadric`):
1. Centre on the centroid and divide by the RMS radius (so 10 km offsets and millimetre
   parts are the same problem and all parameters are O(1)); inertia (PCA) axes.
2. Plain superellipsoids (11 parameters) from 3 starts, one per choice of the inertia axis
   that becomes z (the axis orderings; x/y order and the signs are continuous in the fit),
   on a random subset of `coarse_points`.
3. For each ordering: a tapered start from its plain fit (kx, ky from a regression of the
   section width on z) and a bent start from the data (bending plane and angle from a
   parabola fitted to the centre line; the plane picks x or y, i.e. the equivalent
   parameterisation with a1, a2 swapped); the 6 run as one batch.
   All 6 run 4 iterations, then only the best taper and the best bend go on.
4. Model choice: a deformed model wins only if it lowers the RMS residual by
   `deformation_gain` and the plain fit is above `noise_floor` (complexity penalty); a
   deformation below MIN_DEFORMATION counts as none (its fit restarts the plain model).
5. The chosen model is refined on all points, together with its square-section
   equivalent when the section exponent is near 2 (switching, `_switched_section`), and
   named (classes.py).

Bounds (normalised units, s = RMS radius of the centred points):
- centre: within 3 s of the centroid in every coordinate (surface samples of a part
  surround its centre; a partial part's centre still lies close);
- rotation: free (SO(3)); each step's rotation vector components within [-1, 1] rad;
- a1, a2, a3: [1e-3 s, 4 s] (thin plates up to parts seen from one side);
- e1, e2: [0.1, 1.9] (below 0.1 the surface is numerically a box, above 2 it is concave);
- kx, ky: [-max_taper, max_taper] (|k| < 1 keeps the taper factor positive on |z| <= a3);
- bend: [-max_bend, max_bend] (default pi: a half circle, e.g. a mug handle);
- parameters that a model does not use are fixed at 0.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import sample_surface
from gbc_common.model import ModelClass, SegmentedObject, Superquadric, matrix_to_quaternion
from gbc_superquadric import solver
from gbc_superquadric.classes import Deformation, class_of
from gbc_superquadric.params import FitParams

DEFAULT_PARAMS = FitParams()
CENTRE_BOUND = 3.0
ROTATION_STEP = 1.0
SIZE_BOUNDS = (1e-3, 4.0)
EXPONENT_BOUNDS = (0.1, 1.9)
START_EXPONENT = 1.0
SCREEN_ITERATIONS = 3
# Deformations smaller than this are no deformation (the class says plain): |k| for tapers,
# radians for bends.
MIN_DEFORMATION = {Deformation.TAPER: 0.1, Deformation.BEND: 0.1}
# Section exponents above this get a square-section restart (_switched_section).
SWITCH_EXPONENT = 1.4
PLAIN_FREE = np.array([1] * 11 + [0, 0, 0], dtype=bool)
TAPER_FREE = np.array([1] * 13 + [0], dtype=bool)
BEND_FREE = np.array([1] * 11 + [0, 0, 1], dtype=bool)
FREE = {Deformation.NONE: PLAIN_FREE, Deformation.TAPER: TAPER_FREE, Deformation.BEND: BEND_FREE}


def _deformation_size(vector: np.ndarray, deformation: Deformation) -> float:
    if deformation == Deformation.TAPER:
        return float(max(abs(vector[11]), abs(vector[12])))
    if deformation == Deformation.BEND:
        return float(abs(vector[13]))
    return 0.0


def _switched_section(
    vector: np.ndarray, frame: np.ndarray, deformation: Deformation
) -> tuple[np.ndarray, np.ndarray] | None:
    """The square-section equivalent of a diamond-section fit (EMS-style switching).

    A section exponent near 2 is a square turned by 45 degrees: e2' = 2 - e2, the frame
    turned 45 degrees about z, half-sides a' = sqrt(a1 a2) / sqrt(2). Exact at e2 = 2 and
    a1 = a2; elsewhere a start that the refinement polishes. None when it does not apply.
    """
    a1, a2 = vector[6], vector[7]
    if deformation == Deformation.BEND or vector[10] <= SWITCH_EXPONENT or not 0.7 < a1 / a2 < 1.43:
        return None
    switched = vector.copy()
    switched[6] = switched[7] = np.sqrt(a1 * a2 / 2.0)
    switched[10] = max(2.0 - vector[10], EXPONENT_BOUNDS[0])
    switched[11] = switched[12] = 0.5 * (vector[11] + vector[12])
    c = np.sqrt(0.5)
    turn = np.array([[c, -c, 0.0], [c, c, 0.0], [0.0, 0.0, 1.0]])
    return switched, frame @ turn


@dataclass
class FitReport:
    """A fitted superquadric plus what the model choice saw (for benchmarks and tests)."""

    superquadric: Superquadric
    deformation: Deformation
    rms: dict[Deformation, float]  # RMS radial residual on the subset, in input units
    time_s: float


def _bounds(params: FitParams) -> tuple[np.ndarray, np.ndarray]:
    lower = np.array(
        [-CENTRE_BOUND] * 3 + [-ROTATION_STEP] * 3 + [SIZE_BOUNDS[0]] * 3 + [EXPONENT_BOUNDS[0]] * 2
        + [-params.max_taper] * 2 + [-params.max_bend]
    )
    upper = np.array(
        [CENTRE_BOUND] * 3 + [ROTATION_STEP] * 3 + [SIZE_BOUNDS[1]] * 3 + [EXPONENT_BOUNDS[1]] * 2
        + [params.max_taper] * 2 + [params.max_bend]
    )
    return lower, upper


def _frame(axes: np.ndarray, z_index: int) -> np.ndarray:
    """Right-handed rotation whose z column is inertia axis `z_index`."""
    others = [i for i in range(3) if i != z_index]
    frame = np.column_stack([axes[:, others[0]], axes[:, others[1]], axes[:, z_index]])
    if np.linalg.det(frame) < 0:
        frame[:, 0] = -frame[:, 0]
    return frame


def _plain_start(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Centre and half-sizes from robust extents of the points in `frame`."""
    local = points @ frame
    low, high = np.percentile(local, [1.0, 99.0], axis=0)
    start = np.zeros(solver.PARAMETER_COUNT)
    start[solver.T] = frame @ (0.5 * (low + high))
    start[solver.A] = np.clip(0.5 * (high - low), 0.05, SIZE_BOUNDS[1])
    start[solver.E1] = start[solver.E2] = START_EXPONENT
    return start


def _taper_start(points: np.ndarray, fitted: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """A tapered start from a plain fit: |x| ~ w (1 + kx z / a3), so kx = slope / intercept."""
    local = (points - fitted[solver.T]) @ frame
    z = local[:, 2] / fitted[8]
    design = np.column_stack([np.ones_like(z), z])
    taper = fitted.copy()
    for axis, index in ((0, solver.KX), (1, solver.KY)):
        coef = np.linalg.lstsq(design, np.abs(local[:, axis]), rcond=None)[0]
        taper[index] = 0.8 * np.clip(coef[1] / max(coef[0], 1e-9), -0.8, 0.8)
    return taper


def _bend_start(
    points: np.ndarray, frame: np.ndarray, params: FitParams
) -> tuple[np.ndarray, np.ndarray]:
    """A bent start (params, frame) with z along `frame`'s z, from the data alone.

    The centre line is the mid-range of x and y in slices along z (the inner 70 % of the
    length, so the tilted end caps do not count); a parabola c0 + c2 z^2 through it (z
    scaled by the half-length h) gives the bending direction (x turned towards the
    curvature vector about z: the equivalent parameterisations with the bending plane
    anywhere around the axis), the angle bend = 2 a3 * curvature ~ 4 |c2| / h, the arc's
    middle as centre, and the section sizes from the spread about the centre line.
    """
    local = points @ frame
    low, high = np.percentile(local, [1.0, 99.0], axis=0)
    middle = 0.5 * (low + high)
    half = np.maximum(0.5 * (high - low), 0.05)
    z = (local[:, 2] - middle[2]) / half[2]
    edges = np.linspace(-0.7, 0.7, 8)
    slice_of = np.digitize(z, edges) - 1
    centres, heights = [], []
    for index in range(edges.size - 1):
        inside = slice_of == index
        if inside.sum() >= 3:
            chunk = local[inside, :2]
            centres.append(0.5 * (chunk.min(axis=0) + chunk.max(axis=0)))
            heights.append(z[inside].mean())
    start = np.zeros(solver.PARAMETER_COUNT)
    coef = np.zeros((3, 2))
    coef[0] = middle[:2]
    if len(heights) >= 3:
        heights = np.asarray(heights)
        design = np.column_stack([np.ones_like(heights), heights, heights**2])
        coef = np.linalg.lstsq(design, np.asarray(centres), rcond=None)[0]  # (3, 2)
    direction = coef[2] / max(np.linalg.norm(coef[2]), 1e-12)
    if not np.any(coef[2]):
        direction = np.array([1.0, 0.0])
    # Turn the frame about z so that x points along the curvature vector (bend >= 0 then).
    cx, cy = direction
    turn = np.array([[cx, -cy, 0.0], [cy, cx, 0.0], [0.0, 0.0, 1.0]])
    frame = frame @ turn
    local = local @ turn
    full = np.column_stack([np.ones_like(z), z, z * z])
    centre_line = full @ (coef @ direction)
    across = full @ (coef @ np.array([-cy, cx]))
    start[solver.T] = frame @ (turn.T @ np.array([coef[0, 0], coef[0, 1], middle[2]]))
    start[6] = max(np.percentile(np.abs(local[:, 0] - centre_line), 99.0), 0.02)
    start[7] = max(np.percentile(np.abs(local[:, 1] - across), 99.0), 0.02)
    start[8] = half[2]
    start[solver.E1] = start[solver.E2] = START_EXPONENT
    bend = 4.0 * np.linalg.norm(coef[2]) / half[2]
    limit = 0.9 * min(params.max_bend, 2.0 * start[8] / start[6])
    start[solver.BEND] = float(np.clip(bend, 0.05, max(limit, 0.05)))
    return start, frame


def _check_points(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise GbcError(ErrorCode.INVALID_INPUT, f"points must have shape (N, 3), got {points.shape}")
    if not np.isfinite(points).all():
        raise GbcError(ErrorCode.INVALID_INPUT, "points contain NaN or inf")
    return points


def degenerate_box(points: np.ndarray, flat_size: float = 0.0) -> Superquadric:
    """Best-effort box around the points (inertia frame), flagged degenerate; never NaN."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)]
    if points.shape[0] == 0:
        return Superquadric(
            a1=1e-6, a2=1e-6, a3=1e-6, e1=0.1, e2=0.1, model_class=ModelClass.BOX, degenerate=True
        )
    centroid = points.mean(axis=0)
    centred = points - centroid
    vt = np.linalg.svd(centred, full_matrices=True)[2] if points.shape[0] > 1 else np.eye(3)
    frame = vt[::-1].T.copy()  # columns: smallest inertia axis as x ... largest as z
    if np.linalg.det(frame) < 0:
        frame[:, 0] = -frame[:, 0]
    local = centred @ frame
    low, high = local.min(axis=0), local.max(axis=0)
    half = 0.5 * (high - low)
    floor = max(1e-3 * float(half.max()), flat_size, 1e-9)
    half = np.maximum(half, floor)
    return Superquadric(
        a1=float(half[0]), a2=float(half[1]), a3=float(half[2]), e1=0.1, e2=0.1,
        position=centroid + frame @ (0.5 * (low + high)),
        orientation=matrix_to_quaternion(frame),
        model_class=ModelClass.BOX,
        residual=0.0,
        degenerate=True,
    )


def _degeneracy(points: np.ndarray, params: FitParams) -> str | None:
    """Why the points cannot carry a superquadric fit, or None."""
    distinct = np.unique(points, axis=0).shape[0]
    if distinct < params.min_points:
        return f"{distinct} distinct points (< {params.min_points})"
    centred = points - points.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    if singular[0] <= 0 or singular[2] <= params.flatness * singular[0]:
        return "points are collinear or coplanar"
    return None


def fit_report(points: np.ndarray, params: FitParams = DEFAULT_PARAMS) -> FitReport:
    """Fit one superquadric to surface points (N, 3); see the module docstring."""
    started = time.perf_counter()
    params.validate()
    points = _check_points(points)
    reason = _degeneracy(points, params) if points.shape[0] else "no points"
    if reason is not None:
        return FitReport(degenerate_box(points), Deformation.NONE, {}, time.perf_counter() - started)

    centroid = points.mean(axis=0)
    centred = points - centroid
    scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", centred, centred))))
    unit = centred / scale
    rng = np.random.default_rng(params.seed)
    coarse = unit
    if unit.shape[0] > params.coarse_points:
        coarse = unit[rng.choice(unit.shape[0], params.coarse_points, replace=False)]
    lower, upper = _bounds(params)

    _, axes = np.linalg.eigh(unit.T @ unit)
    frames = np.stack([_frame(axes, z) for z in range(3)])
    starts = np.stack([_plain_start(coarse, frame) for frame in frames])
    free = np.repeat(PLAIN_FREE[None], 3, axis=0)
    plain, frames, plain_cost = solver.levenberg_marquardt(
        starts, frames, coarse, free, lower, upper, params.coarse_iterations
    )
    # Near-ties (equivalent boxes): prefer z along the longest size, a stable convention.
    best_cost = plain_cost.min()
    ties = np.flatnonzero(plain_cost <= best_cost * 1.02 + 1e-12)
    best = int(ties[np.argmax(plain[ties, 8] / plain[ties, 6:9].max(axis=1))])

    # Deformed starts for every ordering: a bend or taper runs along the part's true axis,
    # which the plain fit of a box-like part need not have chosen as z. Tapers start from
    # the plain fits, bends from the data (a plain fit of a bent part can be far off).
    batch, base = [], []
    for ordering in range(3):
        batch.append(_taper_start(coarse, plain[ordering], frames[ordering]))
        base.append(frames[ordering])
        bent, bent_frame = _bend_start(coarse, _frame(axes, ordering), params)
        batch.append(bent)
        base.append(bent_frame)
    free = np.stack([TAPER_FREE, BEND_FREE] * 3)
    # Screen all 6 for a few iterations, then continue only the best taper and best bend.
    deformed, base, deformed_cost = solver.levenberg_marquardt(
        np.stack(batch), np.stack(base), coarse, free, lower, upper, SCREEN_ITERATIONS
    )
    keep = [2 * int(np.argmin(deformed_cost[0::2])), 2 * int(np.argmin(deformed_cost[1::2])) + 1]
    deformed, base, deformed_cost = solver.levenberg_marquardt(
        deformed[keep], base[keep], coarse, free[keep], lower, upper,
        max(params.coarse_iterations - SCREEN_ITERATIONS, 0),
    )
    count = coarse.shape[0]
    rms = {
        Deformation.NONE: float(np.sqrt(plain_cost[best] / count)),
        Deformation.TAPER: float(np.sqrt(deformed_cost[0] / count)),
        Deformation.BEND: float(np.sqrt(deformed_cost[1] / count)),
    }
    choice = Deformation.NONE
    chosen, chosen_frame = plain[best], frames[best]
    if rms[Deformation.NONE] > params.noise_floor:
        candidate = min((Deformation.TAPER, Deformation.BEND), key=rms.__getitem__)
        if rms[candidate] < (1.0 - params.deformation_gain) * rms[Deformation.NONE]:
            index = 0 if candidate == Deformation.TAPER else 1
            chosen, chosen_frame = deformed[index].copy(), base[index]
            choice = candidate
            if _deformation_size(chosen, candidate) < MIN_DEFORMATION[candidate]:
                # The deformed fit found a better plain shape (a local minimum escaped).
                chosen[11:] = 0.0
                choice = Deformation.NONE

    starts, start_frames, free = [chosen], [chosen_frame], [FREE[choice]]
    switched = _switched_section(chosen, chosen_frame, choice)
    if switched is not None:
        starts.append(switched[0])
        start_frames.append(switched[1])
        free.append(FREE[choice])
    final, final_frame, final_cost = solver.levenberg_marquardt(
        np.stack(starts), np.stack(start_frames), unit, np.stack(free), lower, upper,
        params.refine_iterations,
    )
    pick = 1 if len(starts) == 2 and final_cost[1] <= 1.05 * final_cost[0] else 0
    vector, rotation, final_cost = final[pick], final_frame[pick], final_cost[pick:pick + 1]
    sq = Superquadric(
        a1=float(vector[6] * scale), a2=float(vector[7] * scale), a3=float(vector[8] * scale),
        e1=float(vector[9]), e2=float(vector[10]),
        kx=float(vector[11]), ky=float(vector[12]), bend=float(vector[13]),
        position=centroid + scale * vector[solver.T],
        orientation=matrix_to_quaternion(rotation),
        model_class=class_of(vector[9], vector[10], choice, params.round_exponent),
        residual=float(np.sqrt(final_cost[0] / unit.shape[0]) * scale),
    )
    rms = {key: value * scale for key, value in rms.items()}
    values = np.concatenate([sq.shape_parameters(), sq.position, sq.orientation, [sq.residual]])
    if not np.isfinite(values).all():  # defensive: never hand NaN or inf downstream
        return FitReport(degenerate_box(points), Deformation.NONE, {}, time.perf_counter() - started)
    return FitReport(sq, choice, rms, time.perf_counter() - started)


def fit_superquadric(points: np.ndarray, params: FitParams = DEFAULT_PARAMS) -> Superquadric:
    """The superquadric fitted to surface points (N, 3); `residual` is the RMS radial
    distance in the points' units. Degenerate inputs give a flagged best-effort box."""
    return fit_report(points, params).superquadric


def part_points(segmented: SegmentedObject, label: int, params: FitParams) -> np.ndarray:
    """The fixed budget of area-weighted surface samples of one part (empty if no area)."""
    faces = segmented.part_faces(label)
    if faces.size == 0:
        return np.zeros((0, 3))
    try:
        return sample_surface(segmented.mesh, params.point_count, params.seed + label, faces).points
    except GbcError as error:
        if error.code != ErrorCode.DEGENERATE_GEOMETRY:
            raise
        used = np.unique(segmented.mesh.faces[faces])
        return segmented.mesh.vertices[used]


def fit_parts_timed(
    segmented: SegmentedObject, params: FitParams = DEFAULT_PARAMS
) -> tuple[SegmentedObject, list[float]]:
    """`fit_parts` plus the wall time (s) of each part's sampling and fit, in part order."""
    params.validate()
    result = copy.deepcopy(segmented)
    times = []
    for part in result.parts:
        started = time.perf_counter()
        part.superquadric = fit_superquadric(part_points(result, part.label, params), params)
        times.append(time.perf_counter() - started)
    return result, times


def fit_parts(segmented: SegmentedObject, params: FitParams = DEFAULT_PARAMS) -> SegmentedObject:
    """A copy of the segmented object with every part's superquadric fitted.

    Parts with no area, fewer than `min_points` distinct points, or collinear/coplanar
    points get a best-effort box flagged `degenerate`.
    """
    return fit_parts_timed(segmented, params)[0]
