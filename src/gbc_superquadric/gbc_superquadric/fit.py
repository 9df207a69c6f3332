"""Fitting one tapered/bent superquadric per part (paper section 4.2).

Steps for one part (`fit_superquadric`):
1. Centre on the centroid and divide by the RMS radius (so 10 km offsets and millimetre
   parts are the same problem and all parameters are O(1)); inertia (PCA) axes. Two
   nested random subsets: `coarse_points` and its first `screen_points`.
2. Plain superellipsoids (11 parameters) from one start per inertia axis that becomes z
   (the axis orderings; x/y order and the signs are continuous in the fit), plus z along
   the diagonals of an inertia plane whose two spreads are nearly equal (there the axes
   are arbitrary, `_diagonal_frames`); exponents of each start from a 4 x 4 grid by one
   residual pass (`_exponent_grid_starts`); `plain_iterations` on the screen subset.
3. Deformed starts for each ordering: a tapered start from its plain fit (kx, ky from a
   regression of the section width on z) and two mild-bend starts from the data
   (`_bend_starts`: bending plane through x or through y, side and angle from a parabola
   through the slice mid-ranges; exponents from the plain fit along that axis). Strong
   bends (handles: torus segments of 180-270 degrees) start from a circle fitted to the
   points projected on the planes of the two largest inertia axes (`_arc_start`).
4. Screening: every start runs `screen_iterations` on the screen subset in one batch;
   each family keeps its lowest residual (plain, taper (and the runner-up), mild bend);
   tapers and mild bends with HOPELESS times the best residual are dropped. Strong
   bends: the screen's best circle, and the circle of the two largest inertia axes'
   plane unscreened (the radial residual can drag it to a blob through a ring).
   The survivors run `coarse_iterations` together on the coarse subset.
5. Model choice by surface distances (selection.py), not by the radial residual (biased
   by |p| / size on thin parts, blind to surface without data): a deformed model wins if
   it brings the surface closer to the points (mean first-order distance) by
   `deformation_gain` without leaving more than COVERAGE_SLACK more of its surface away
   from all the points, or if the sum of both is lower by `deformation_gain`; nothing is
   added when the plain fit is below `noise_floor`. A deformation below MIN_DEFORMATION
   counts as none; a bent fit's arc is trimmed to the points' extent along it
   (`_trim_arc`).
6. The chosen model is refined on all points with first-order (gradient-weighted)
   residuals, together with its square-section equivalent when the section exponent is
   near 2 (switching, `_switched_section`), and named (classes.py).

One side of an object seen by a depth camera (its mesh's `viewpoint` set): every LM
step also carries points of the space the camera saw empty as one-sided residuals (a point
counts only while inside the solid), so the fit cannot bulge into it
(`fit_out_of_free_space`, free_space.py).

`fit_parts` fits the `max_parts` largest parts (by area) this way, the solver calls of
the parts of a complete mesh batched together (`fit_together`; a seen side's parts are
fitted one at a time, each with its own free space); the rest of a pathological object
(hundreds of floating fragments, a soup of random triangles) get the cheap best-effort box
of their vertices, flagged degenerate. A `deadline` is checked before every part's sampling,
before every solver batch and between the steps of one fit.

Bounds (normalised units, s = RMS radius of the centred points):
- centre: within 3 s of the centroid in every coordinate (surface samples of a part
  surround its centre; a partial part's centre still lies close);
- rotation: free (SO(3)); each step's rotation vector components within [-1, 1] rad;
- a1, a2, a3: [1e-3 s, 4 s] (thin plates up to parts seen from one side);
- e1, e2: [0.1, 1.9] (below 0.1 the surface is numerically a box, above 2 it is concave);
- kx, ky: [-max_taper, max_taper] (|k| < 1 keeps the taper factor positive on |z| <= a3);
- bend: [-max_bend, max_bend] (default 3 pi / 2: mug handles are 180-270 degree arcs),
  and |bend| <= 2 a3 / a1 (solver.BEND_RADIUS_LIMIT: the centre of curvature outside
  the section, where un-bending is one-to-one);
- parameters that a model does not use are fixed at 0.
"""

from __future__ import annotations

import copy
import dataclasses
import enum
import time
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_areas, sample_surface
from gbc_common.model import ModelClass, SegmentedObject, Superquadric, matrix_to_quaternion
from gbc_superquadric import solver
from gbc_superquadric.classes import Deformation, class_of
from gbc_superquadric.completion import hidden_side
from gbc_superquadric.free_space import PartHull, SeenFreeSpace
from gbc_superquadric.model import unbend_points
from gbc_superquadric.params import FitParams
from gbc_superquadric.selection import coverage_distances, first_order_distance

DEFAULT_PARAMS = FitParams()
STAGE = "superquadric"  # the stage name a TIMEOUT names
CENTRE_BOUND = 3.0
ROTATION_STEP = 1.0
SIZE_BOUNDS = (1e-3, 4.0)
EXPONENT_BOUNDS = (0.1, 1.9)
START_EXPONENT = 1.0
# Floor of a start's half-sizes (normalised units, RMS radius 1), so a nearly flat extent
# still starts the fit well inside the size bounds.
MIN_START_SIZE = 0.05
# Floor of a bent start's section half-sizes a1, a2 (normalised units), for the same reason.
MIN_START_SECTION = 0.02
# Robust extents of the points: nearest-rank quantiles, so a few stray samples do not count.
EXTENT_QUANTILES = (0.01, 0.99)
# The same for an arc's angular extent and its trimmed length (_arc_start, _trim_arc), a
# little tighter: there the extent is itself the bend or the length being measured.
ARC_QUANTILES = (0.005, 0.995)
# Exponents tried for e1 and e2 of the plain starts (_exponent_grid_starts).
EXPONENT_GRID = np.array([0.2, 0.5, 1.0, 1.5])
ARC_PROFILE_EXPONENT = 0.3
# Smallest bend of a bent start (radians): a start at 0 would be a plain fit.
MIN_START_BEND = 0.1
# Mild-bend starts: the bend stays below this fraction of its limits (max_bend and the arc
# radius limit), inside the box and short of the limit where un-bending turns singular.
START_BEND_MARGIN = 0.9
# Strong-bend (arc) starts: sections below this fraction of the arc radius, the bend below this
# fraction of the arc radius limit (solver.BEND_RADIUS_LIMIT), for the same reason.
ARC_SECTION_MARGIN = 0.9
ARC_BEND_MARGIN = 0.95
# Mild-bend starts read the centre line from slices of the inner +-BEND_SLICE_EXTENT of the
# length (z scaled by the half-length; the tilted end caps left out), BEND_SLICES of them;
# a slice with fewer than MIN_SLICE_POINTS points has no mid-range worth fitting.
BEND_SLICE_EXTENT = 0.7
BEND_SLICES = 7
MIN_SLICE_POINTS = 3
# Coefficients of the centre-line parabola c0 + c1 z + c2 z^2 (so as many slices at least).
PARABOLA_TERMS = 3
# Tapered starts: the regression's taper clipped to +-TAPER_START_LIMIT, then scaled by
# TAPER_START_SHRINK: a cautious start well inside the bounds (max_taper 0.95 by default).
TAPER_START_LIMIT = 0.8
TAPER_START_SHRINK = 0.8
# Floor of the regression's width at z = 0 in the taper start (no division by 0).
MIN_TAPER_WIDTH = 1e-9
# Plain starts, one per inertia axis as z; the tapers and mild bends start from each of them.
AXIS_ORDERINGS = 3
# Plain fits within this cost ratio of the best are ties (the longest z among them wins).
TIE = 1.02
# Tapers and mild bends whose screen residual exceeds this times the best are dropped.
HOPELESS = 4.0
# Inertia spreads within this ratio make their plane's axes ill-defined (_diagonal_frames).
ISOTROPIC_SPREAD = 1.25
# A deformed model may leave this much more of its surface away from the data (mean
# distance ratio) and still win on closeness alone.
COVERAGE_SLACK = 1.1
# Deformations smaller than this are no deformation (the class says plain): |k| for tapers,
# radians for bends.
MIN_DEFORMATION = {Deformation.TAPER: 0.1, Deformation.BEND: 0.1}
# Section exponents above this get a square-section restart (_switched_section), when the
# section is near enough square (a1 / a2 within SWITCH_ASPECT) for the switch to be close.
SWITCH_EXPONENT = 1.4
SWITCH_ASPECT = (0.7, 1.43)
# The square-section refinement wins unless its cost exceeds the other's by this ratio: near
# equal costs are the same solid, and the square section is its canonical description.
SWITCH_PREFERENCE = 1.05
# A bent fit whose points cover more than TRIM_COVERED a3 of its arc (length 2 a3) keeps it.
TRIM_COVERED = 1.9
# Degenerate boxes: the squarest exponent the fit allows; half-sizes at least BOX_FLATNESS of
# the largest and BOX_MIN_SIZE, so a flat part still gives a solid; EMPTY_BOX_SIZE for no points.
BOX_EXPONENT = EXPONENT_BOUNDS[0]
BOX_FLATNESS = 1e-3
BOX_MIN_SIZE = 1e-9
EMPTY_BOX_SIZE = 1e-6
# A fit with fewer seen free-space points found inside it is left as it is.
MIN_CROSSING_POINTS = 10


def _free_except(*fixed: int | slice) -> np.ndarray:
    """Mask of the free parameters: all but the `fixed` slots of the parameter vector."""
    free = np.ones(solver.PARAMETER_COUNT, dtype=bool)
    for slot in fixed:
        free[slot] = False
    return free


PLAIN_FREE = _free_except(solver.DEFORMATION)
TAPER_FREE = _free_except(solver.BEND)
BEND_FREE = _free_except(solver.TAPER)
FREE = {Deformation.NONE: PLAIN_FREE, Deformation.TAPER: TAPER_FREE, Deformation.BEND: BEND_FREE}


class RestartFamily(enum.Enum):
    """The families of restarts, each keeping its best after the screen (_candidates)."""

    PLAIN = "plain"  # superellipsoids, one per inertia-axis ordering (and diagonals)
    TAPER = "taper"  # from the plain fits, kx and ky by regression
    MILD_BEND = "mild_bend"  # parabola through the slice mid-ranges
    STRONG_BEND = "strong_bend"  # circles in the planes of the two largest inertia axes


def _deformation_size(vector: np.ndarray, deformation: Deformation) -> float:
    if deformation == Deformation.TAPER:
        return float(max(abs(vector[solver.KX]), abs(vector[solver.KY])))
    if deformation == Deformation.BEND:
        return float(abs(vector[solver.BEND]))
    return 0.0


def _switched_section(
    vector: np.ndarray, frame: np.ndarray, deformation: Deformation
) -> tuple[np.ndarray, np.ndarray] | None:
    """The square-section equivalent of a diamond-section fit (EMS-style switching).

    A section exponent near 2 is a square turned by 45 degrees: e2' = 2 - e2, the frame
    turned 45 degrees about z, half-sides a' = sqrt(a1 a2) / sqrt(2). Exact at e2 = 2 and
    a1 = a2; elsewhere a start that the refinement polishes. None when it does not apply.
    """
    a1, a2 = vector[solver.A1], vector[solver.A2]
    if (deformation == Deformation.BEND or vector[solver.E2] <= SWITCH_EXPONENT
            or not SWITCH_ASPECT[0] < a1 / a2 < SWITCH_ASPECT[1]):
        return None
    switched = vector.copy()
    switched[solver.A1] = switched[solver.A2] = np.sqrt(a1 * a2 / 2.0)
    switched[solver.E2] = max(2.0 - vector[solver.E2], EXPONENT_BOUNDS[0])
    switched[solver.KX] = switched[solver.KY] = 0.5 * (vector[solver.KX] + vector[solver.KY])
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
    # Chamfer distance of each deformation's best fit on the subset, input units (empty
    # when the plain fit was exact and no model choice was made).
    chamfer: dict[Deformation, float] = field(default_factory=dict)


def _bounds(params: FitParams) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of the parameter vector (see the module docstring)."""
    lower = np.full(solver.PARAMETER_COUNT, np.nan)
    upper = np.full(solver.PARAMETER_COUNT, np.nan)
    for slot, (low, high) in (
        (solver.T, (-CENTRE_BOUND, CENTRE_BOUND)),
        (solver.R, (-ROTATION_STEP, ROTATION_STEP)),
        (solver.A, SIZE_BOUNDS),
        (solver.EXPONENTS, EXPONENT_BOUNDS),
        (solver.TAPER, (-params.max_taper, params.max_taper)),
        (solver.BEND, (-params.max_bend, params.max_bend)),
    ):
        lower[slot], upper[slot] = low, high
    return lower, upper


def _frame(axes: np.ndarray, z_index: int) -> np.ndarray:
    """Right-handed rotation whose z column is inertia axis `z_index`."""
    others = [i for i in range(3) if i != z_index]
    frame = np.column_stack([axes[:, others[0]], axes[:, others[1]], axes[:, z_index]])
    if np.linalg.det(frame) < 0:
        frame[:, 0] = -frame[:, 0]
    return frame


def _rank(values: np.ndarray, fractions, axis: int = 0) -> np.ndarray:
    """Nearest-rank quantiles of `values` along `axis` (np.percentile without the
    interpolation, which costs more than the starts need); fractions in [0, 1]."""
    values = np.asarray(values)
    count = values.shape[axis]
    ranks = np.rint(np.asarray(fractions, dtype=np.float64) * (count - 1)).astype(int)
    return np.take(np.partition(values, np.unique(ranks), axis=axis), ranks, axis=axis)


def _slice_mid_ranges(
    values: np.ndarray, slice_of: np.ndarray, count: int, fraction: float = 0.05
) -> tuple[np.ndarray, np.ndarray]:
    """Per slice 0..count-1: the mid-point of the `fraction` and 1 - `fraction` nearest-rank
    quantiles of every column of `values` (N, C), and the number of points in the slice
    (points with a slice outside the range are ignored)."""
    inside = (slice_of >= 0) & (slice_of < count)
    slices, values = slice_of[inside], values[inside]
    counts = np.bincount(slices, minlength=count)
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    last = np.maximum(counts - 1, 0)
    low = np.minimum(offsets + np.rint(fraction * last).astype(int), max(slices.size - 1, 0))
    high = np.minimum(offsets + np.rint((1.0 - fraction) * last).astype(int), max(slices.size - 1, 0))
    mids = np.zeros((count, values.shape[1]))
    if slices.size:
        for column in range(values.shape[1]):
            ordered = values[np.lexsort((values[:, column], slices)), column]
            mids[:, column] = 0.5 * (ordered[low] + ordered[high])
    return mids, counts


def _diagonal_frames(axes: np.ndarray, spreads: np.ndarray) -> np.ndarray:
    """Extra plain-start frames, (K, 3, 3), for inertia axes that are ill-defined.

    When two inertia spreads are within ISOTROPIC_SPREAD of each other, every direction in
    their plane is (nearly) an inertia axis, and the part's own axis may lie anywhere in
    it (a cylinder as long as it is wide): z along the two diagonals of that plane is
    tried as well, so no start is more than 22.5 degrees from it.
    """
    frames = []
    for i, j in ((0, 1), (0, 2), (1, 2)):
        low, high = sorted((spreads[i], spreads[j]))
        if high <= 0.0 or low < high / ISOTROPIC_SPREAD:
            continue
        k = 3 - i - j
        for sign in (1.0, -1.0):
            z = (axes[:, i] + sign * axes[:, j]) / np.sqrt(2.0)
            x = (axes[:, i] - sign * axes[:, j]) / np.sqrt(2.0)
            frame = np.column_stack([x, np.cross(z, x), z])
            if abs(frame[:, 1] @ axes[:, k]) < 0.5:  # keep the third axis where it was
                frame[:, 0], frame[:, 1] = frame[:, 1].copy(), -frame[:, 0]
            frames.append(frame)
    return np.array(frames).reshape(-1, 3, 3)


def _plain_start(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Centre and half-sizes from robust extents of the points in `frame`."""
    local = points @ frame
    low, high = _rank(local, EXTENT_QUANTILES)
    start = np.zeros(solver.PARAMETER_COUNT)
    start[solver.T] = frame @ (0.5 * (low + high))
    start[solver.A] = np.clip(0.5 * (high - low), MIN_START_SIZE, SIZE_BOUNDS[1])
    start[solver.E1] = start[solver.E2] = START_EXPONENT
    return start


def _exponent_grid_starts(
    starts: np.ndarray, frames: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """The plain starts with (e1, e2) set to the best of a small grid (EXPONENT_GRID^2).

    The extents fix the sizes whatever the exponents (a box and an ellipsoid through the
    same extremes have the same half-sizes), so one residual pass over the grid picks
    exponents near the right basin: from e1 = e2 = 1, Levenberg-Marquardt takes 10 or more
    iterations to square the profile of a cylinder, and sometimes settles on a round one.
    """
    e1, e2 = (grid.ravel() for grid in np.meshgrid(EXPONENT_GRID, EXPONENT_GRID, indexing="ij"))
    size = e1.size
    grid = np.repeat(starts, size, axis=0)
    grid[:, solver.E1] = np.tile(e1, starts.shape[0])
    grid[:, solver.E2] = np.tile(e2, starts.shape[0])
    residual = solver.residuals(grid, np.repeat(frames, size, axis=0), points)
    best = np.einsum("bn,bn->b", residual, residual).reshape(starts.shape[0], size).argmin(axis=1)
    chosen = starts.copy()
    chosen[:, solver.E1], chosen[:, solver.E2] = e1[best], e2[best]
    return chosen


def _taper_start(points: np.ndarray, fitted: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """A tapered start from a plain fit: |x| ~ w (1 + kx z / a3), so kx = slope / intercept."""
    local = (points - fitted[solver.T]) @ frame
    z = local[:, 2] / fitted[solver.A3]
    design = np.column_stack([np.ones_like(z), z])
    taper = fitted.copy()
    for axis, index in ((0, solver.KX), (1, solver.KY)):
        coef = np.linalg.lstsq(design, np.abs(local[:, axis]), rcond=None)[0]
        ratio = coef[1] / max(coef[0], MIN_TAPER_WIDTH)
        taper[index] = TAPER_START_SHRINK * np.clip(ratio, -TAPER_START_LIMIT, TAPER_START_LIMIT)
    return taper


def _bend_starts(
    points: np.ndarray, frame: np.ndarray, params: FitParams
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Two bent starts (params, frame) with z along `frame`'s z, from the data alone: the
    bending plane through the frame's x axis, and through its y axis.

    The centre line is the mid-range (5 % and 95 % quantiles) of x and y in slices along
    z (the inner 70 % of the length, so the tilted end caps do not count), not their mean:
    the convex side of a bent surface has more area, so more samples, and pulls the mean
    outwards. A parabola c0 + c2 z^2 through it (z scaled by the half-length h) gives, per
    plane, the side the part curves to (x of the start turned towards it, so bend >= 0),
    the angle bend = 2 a3 * curvature ~ 4 |c2| / h, the arc's middle as centre, and the
    section sizes from the spread about the centre line. The planes are not turned to the
    parabola's curvature direction: with a few hundred points that direction is off by
    tens of degrees on thick or flat sections, while a bent part is symmetric about its
    bending plane and the one normal to it, so these are inertia planes (the frame's).
    """
    local = points @ frame
    low, high = _rank(local, EXTENT_QUANTILES)
    middle = 0.5 * (low + high)
    half = np.maximum(0.5 * (high - low), MIN_START_SIZE)
    z = (local[:, 2] - middle[2]) / half[2]
    edges = np.linspace(-BEND_SLICE_EXTENT, BEND_SLICE_EXTENT, BEND_SLICES + 1)
    slice_of = np.digitize(z, edges) - 1
    mids, counts = _slice_mid_ranges(local[:, :2], slice_of, BEND_SLICES)
    used = counts >= MIN_SLICE_POINTS
    inner = (slice_of >= 0) & (slice_of < BEND_SLICES)
    heights = np.bincount(slice_of[inner], z[inner], BEND_SLICES)[used] / counts[used]
    coef = np.zeros((PARABOLA_TERMS, 2))
    coef[0] = middle[:2]
    if heights.size >= PARABOLA_TERMS:
        design = np.column_stack([np.ones_like(heights), heights, heights**2])
        coef = np.linalg.lstsq(design, mids[used], rcond=None)[0]  # (3, 2)
    full = np.column_stack([np.ones_like(z), z, z * z])
    starts = []
    for axis in (0, 1):
        sign = 1.0 if coef[2, axis] >= 0.0 else -1.0
        # New x = sign * (old x or y), new y = z cross new x: a turn about z.
        if axis == 0:
            turn = np.diag([sign, sign, 1.0])
        else:
            turn = np.array([[0.0, -sign, 0.0], [sign, 0.0, 0.0], [0.0, 0.0, 1.0]])
        turned = coef @ turn[:2, :2]
        turned_local = local[:, :2] @ turn[:2, :2]
        start = np.zeros(solver.PARAMETER_COUNT)
        start[solver.T] = frame @ np.array([coef[0, 0], coef[0, 1], middle[2]])
        # Section half-sizes: the spread about the centre line along each section axis.
        for axis, slot in ((0, solver.A1), (1, solver.A2)):
            spread = np.abs(turned_local[:, axis] - full @ turned[:, axis])
            start[slot] = max(_rank(spread, EXTENT_QUANTILES[1]), MIN_START_SECTION)
        start[solver.A3] = half[2]
        start[solver.E1] = start[solver.E2] = START_EXPONENT
        # bend = 2 a3 * curvature, the parabola's curvature being 2 c2 / h^2 (z in units of h).
        bend = 4.0 * turned[2, 0] / half[2]
        limit = START_BEND_MARGIN * min(params.max_bend, 2.0 * start[solver.A3] / start[solver.A1])
        start[solver.BEND] = float(np.clip(bend, MIN_START_BEND, max(limit, MIN_START_BEND)))
        starts.append((start, frame @ turn))
    return starts


def _arc_start(
    points: np.ndarray, axes: np.ndarray, normal_index: int, params: FitParams
) -> tuple[np.ndarray, np.ndarray] | None:
    """A strongly bent start (params, frame) from a circle through the part (handles).

    The points are projected on the plane normal to inertia axis `normal_index`, and a
    circle (algebraic least squares) is fitted there: its radius R is the arc's radius, the
    angular extent of the points about its centre is the bend (end sections of the model
    are planes through the centre of curvature, so the surface spans exactly the bend),
    and the arc length R bend is 2 a3. The frame puts z along the tangent at the arc's
    middle and x towards the centre (bend > 0), so the start is exact for a torus segment
    and its spread about the circle gives a1 (in the plane) and a2 (across it). None when
    the circle is degenerate (collinear projection) or shorter than a small bend.
    """
    normal = axes[:, normal_index]
    in_plane = axes[:, [i for i in range(3) if i != normal_index]]
    flat = points @ in_plane
    design = np.column_stack([2.0 * flat, np.ones(flat.shape[0])])
    solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", flat, flat), rcond=None)
    centre = solution[:2]
    radius_sq = solution[2] + centre @ centre
    if not np.isfinite(radius_sq) or radius_sq <= 0.0:
        return None
    radius = float(np.sqrt(radius_sq))
    offset = flat - centre
    angle = np.arctan2(offset[:, 1], offset[:, 0])
    ordered = np.sort(angle)
    gaps = np.diff(np.concatenate([ordered, [ordered[0] + 2.0 * np.pi]]))
    widest = int(np.argmax(gaps))
    middle = ordered[widest] + 0.5 * gaps[widest] + np.pi  # opposite the widest gap
    relative = np.mod(angle - middle + np.pi, 2.0 * np.pi) - np.pi
    low, high = _rank(relative, ARC_QUANTILES)
    middle += 0.5 * (low + high)
    bend = float(high - low)
    if bend < MIN_DEFORMATION[Deformation.BEND] or radius > SIZE_BOUNDS[1]:
        return None
    outward = np.array([np.cos(middle), np.sin(middle)])
    tangent = np.array([-outward[1], outward[0]])
    across = points @ normal
    across_mid = 0.5 * np.sum(_rank(across, EXTENT_QUANTILES))
    x_axis = -(in_plane @ outward)
    z_axis = in_plane @ tangent
    frame = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    start = np.zeros(solver.PARAMETER_COUNT)
    start[solver.T] = in_plane @ (centre + radius * outward) + across_mid * normal
    start[solver.A1] = _rank(np.abs(np.linalg.norm(offset, axis=1) - radius), EXTENT_QUANTILES[1])
    start[solver.A2] = _rank(np.abs(across - across_mid), EXTENT_QUANTILES[1])
    start[solver.SECTION] = np.clip(start[solver.SECTION], MIN_START_SECTION, ARC_SECTION_MARGIN * radius)
    start[solver.A3] = np.clip(0.5 * radius * bend, MIN_START_SIZE, SIZE_BOUNDS[1])
    # A tube is long and straight-ended along its arc: a square profile (small e1) fits it
    # far better than the round one of START_EXPONENT.
    start[solver.E1], start[solver.E2] = ARC_PROFILE_EXPONENT, START_EXPONENT
    start[solver.BEND] = min(
        bend, params.max_bend, ARC_BEND_MARGIN * 2.0 * start[solver.A3] / start[solver.A1]
    )
    return start, frame


def _unit_superquadric(vector: np.ndarray, rotation: np.ndarray) -> Superquadric:
    """The superquadric of a solver vector in the normalised, centred frame of the fit."""
    return Superquadric(
        *(float(value) for value in vector[solver.SHAPE]),
        position=vector[solver.T],
        orientation=matrix_to_quaternion(rotation),
    )


def _trim_arc(
    vector: np.ndarray, frame: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Shorten a bent fit's arc to the points' extent along it (same curvature).

    The radial residual does not see surface beyond the data, so the arc of a handle whose
    ends merge into the body drifts longer for free. The arc coordinates Z of the points
    (after un-bending) give the covered stretch [z0, z1]; the centre moves along the arc to
    its middle (a turn by k (z0 + z1) / 2 about y), a3 and the bend shrink together.
    """
    a3, bend = vector[solver.A3], vector[solver.BEND]
    if bend == 0.0:
        return vector, frame
    local = (points - vector[solver.T]) @ frame
    _, _, arc = unbend_points(local[:, 0], local[:, 1], local[:, 2], a3, bend)
    low, high = _rank(arc, ARC_QUANTILES)
    low, high = max(low, -a3), min(high, a3)
    if high - low >= TRIM_COVERED * a3 or high <= low:
        return vector, frame
    curvature = bend / (2.0 * a3)
    middle = 0.5 * (low + high)
    turn = curvature * middle
    c, s = np.cos(turn), np.sin(turn)
    trimmed = vector.copy()
    trimmed[solver.T] = vector[solver.T] + frame @ (
        np.array([0.5 * curvature * middle**2 * np.sinc(turn / (2 * np.pi)) ** 2, 0.0,
                  middle * np.sinc(turn / np.pi)])
    )
    trimmed[solver.A3] = 0.5 * (high - low)
    trimmed[solver.BEND] = curvature * 2.0 * trimmed[solver.A3]
    return trimmed, frame @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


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
            a1=EMPTY_BOX_SIZE, a2=EMPTY_BOX_SIZE, a3=EMPTY_BOX_SIZE, e1=BOX_EXPONENT, e2=BOX_EXPONENT,
            model_class=ModelClass.BOX, degenerate=True,
        )
    centroid = points.mean(axis=0)
    centred = points - centroid
    # Full matrices only below three points (vt must be 3 x 3): above, U would be N x N.
    vt = (
        np.linalg.svd(centred, full_matrices=points.shape[0] < 3)[2]
        if points.shape[0] > 1 else np.eye(3)
    )
    frame = vt[::-1].T.copy()  # columns: smallest inertia axis as x ... largest as z
    if np.linalg.det(frame) < 0:
        frame[:, 0] = -frame[:, 0]
    local = centred @ frame
    low, high = local.min(axis=0), local.max(axis=0)
    half = 0.5 * (high - low)
    floor = max(BOX_FLATNESS * float(half.max()), flat_size, BOX_MIN_SIZE)
    half = np.maximum(half, floor)
    return Superquadric(
        a1=float(half[0]), a2=float(half[1]), a3=float(half[2]), e1=BOX_EXPONENT, e2=BOX_EXPONENT,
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


def _stack(rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]]):
    """(params, frames, free) arrays of a list of (start, frame, free mask) rows."""
    return tuple(np.stack([row[i] for row in rows]) for i in range(3))


def _candidates(
    coarse: np.ndarray, screen: np.ndarray, axes: np.ndarray, spreads: np.ndarray,
    params: FitParams, lower: np.ndarray, upper: np.ndarray, outside: Outside | None = None,
) -> Steps[list[tuple[Deformation, np.ndarray, np.ndarray]]]:
    """The restarts, screened on the small subset: the best (deformation, params, frame)
    of each family (plain, taper, mild bend, strong bend), in that order (a generator of
    the solves it needs, see `Solve`).

    Plain fits run first on their own (tapers start from them, bends take their
    exponents); then every family's starts run together for `screen_iterations` and each
    family keeps its lowest residual. Near-ties between plain fits (equivalent boxes) go to
    z along the longest size, a stable convention.
    """
    frames = np.concatenate([np.stack([_frame(axes, z) for z in range(AXIS_ORDERINGS)]),
                             _diagonal_frames(axes, spreads)])
    count = frames.shape[0]
    starts = _exponent_grid_starts(
        np.stack([_plain_start(coarse, frame) for frame in frames]), frames, screen
    )
    outside = outside or Outside.none()
    screened_points, screened_from = outside.joined(screen)
    plain, frames, _ = yield Solve(
        starts, frames, screened_points, np.repeat(PLAIN_FREE[None], count, axis=0), lower, upper,
        params.plain_iterations, outside_from=screened_from, outside_weight=outside.weight,
    )
    families = [Deformation.NONE] * count + [Deformation.TAPER] * AXIS_ORDERINGS
    rows = [(plain[i], frames[i], PLAIN_FREE) for i in range(count)]
    rows += [
        (_taper_start(coarse, plain[i], frames[i]), frames[i], TAPER_FREE) for i in range(AXIS_ORDERINGS)
    ]
    mild = []
    for ordering in range(AXIS_ORDERINGS):
        for bent, bent_frame in _bend_starts(coarse, _frame(axes, ordering), params):
            # The plain fit along the same axis already knows the profile and section shapes.
            bent[solver.EXPONENTS] = plain[ordering, solver.EXPONENTS]
            mild.append(len(rows))
            rows.append((bent, bent_frame, BEND_FREE))
            families.append(Deformation.BEND)
    # Strong bends (handles: half a turn or more) start from circles in the two planes of
    # the largest inertia axes; the parabola starts above only see mild bends.
    arcs = [_arc_start(coarse, axes, normal_index, params) for normal_index in (0, 1)]
    strong = []
    for arc in arcs:
        if arc is not None:
            strong.append(len(rows))
            rows.append((arc[0], arc[1], BEND_FREE))
            families.append(Deformation.BEND)
    vectors, frames, free = _stack(rows)
    vectors, frames, cost = yield Solve(
        vectors, frames, screened_points, free, lower, upper, params.screen_iterations,
        outside_from=screened_from, outside_weight=outside.weight,
    )
    families_rows = {
        RestartFamily.PLAIN: np.arange(count),
        RestartFamily.TAPER: np.arange(count, count + AXIS_ORDERINGS),
        RestartFamily.MILD_BEND: np.asarray(mild, dtype=int),
        RestartFamily.STRONG_BEND: np.asarray(strong, dtype=int),
    }
    chosen = []
    for family, group in families_rows.items():
        if group.size == 0:
            continue
        best = int(group[np.argmin(cost[group])])
        if family == RestartFamily.PLAIN:
            ties = group[cost[group] <= cost[best] * TIE + 1e-12]
            best = int(ties[np.argmax(vectors[ties, solver.A3] / vectors[ties, solver.A].max(axis=1))])
        picks = [best]
        if family == RestartFamily.TAPER:
            # Tapers converge slowly from the short screen: the runner-up goes on too.
            picks.append(int(group[np.argsort(cost[group])[1]]))
        for pick in picks:
            # A taper or mild bend far worse than the best of all cannot win the model
            # choice. Not so a strong bend: on a thin ring (a handle) the radial residual
            # favours a blob through the points (selection.py), the surface distances do not.
            kept = family in (RestartFamily.PLAIN, RestartFamily.STRONG_BEND)
            if kept or cost[pick] <= HOPELESS * cost.min():
                chosen.append((families[pick], vectors[pick], frames[pick]))
    # The circle in the plane of the two largest inertia axes (a ring's own plane) also goes
    # on unscreened: the screen's radial residual can drag it towards a blob through the
    # ring, or prefer the other plane's circle, while the surface distances of the model
    # choice tell the ring.
    if arcs[0] is not None:
        chosen.append((Deformation.BEND, *arcs[0]))
    return chosen


def _surface_scores(
    candidates: list[tuple[Deformation, np.ndarray, np.ndarray]], points: np.ndarray,
    tree: cKDTree,
) -> list[tuple[float, float]]:
    """(first-order distance to `points`, coverage distance to the data in `tree`) of every
    candidate."""
    vectors = np.stack([vector for _, vector, _ in candidates])
    frames = np.stack([frame for _, _, frame in candidates])
    residual, gradient, _ = solver.residuals_and_gradients(
        solver.local_points(vectors, frames, points), vectors[:, solver.SHAPE]
    )
    fitted = first_order_distance(residual, gradient).mean(axis=1)
    covered = coverage_distances(
        [_unit_superquadric(vectors[i], frames[i]) for i in range(len(candidates))], tree)
    return [(float(fitted[i]), float(covered[i])) for i in range(len(candidates))]


@dataclass(frozen=True)
class Solve:
    """One `solver.levenberg_marquardt` call that a fit asks for (its arguments); the fit
    receives what the call returns, (params, base, cost)."""

    params: np.ndarray
    base: np.ndarray
    points: np.ndarray  # (N, 3), shared by the rows
    free: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    iterations: int
    weighted: bool = False
    outside_from: int | None = None
    outside_weight: float = 1.0

    def batch_key(self) -> tuple:
        """Solves with equal keys run as one batch. The rows are independent, but not every
        operation is the same in every batch: the solver un-bends a whole batch when any row
        is bent (an unbent row then sees a near-identity), so solves with and without a bent
        row stay apart, and numpy's vectorised exp and log round their last bits differently
        with the batch size, so a batched fit agrees with the fit alone closely (within 1e-5
        relative on the development parts), not bit for bit."""
        return (self.points.shape[0], self.iterations, self.weighted, self.outside_from,
                self.outside_weight, self.lower.tobytes(), self.upper.tobytes(),
                bool(self.params[:, solver.BEND].any()))


FitResult = TypeVar("FitResult")
# A fit written as a generator: it yields the solver calls it needs and receives each
# call's (params, base, cost); its return value is the fit's result.
Steps = Generator[Solve, tuple[np.ndarray, np.ndarray, np.ndarray], FitResult]


def _solve_batch(solves: list[Solve]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Run solves of one batch key as one solver call (one row set per solve's points)."""
    first = solves[0]
    if len(solves) == 1:
        points = first.points
    else:
        points = np.concatenate([np.broadcast_to(s.points, (s.params.shape[0], *s.points.shape))
                                 for s in solves])
    params, base, cost = solver.levenberg_marquardt(
        np.concatenate([s.params for s in solves]), np.concatenate([s.base for s in solves]), points,
        np.concatenate([s.free for s in solves]), first.lower, first.upper, first.iterations,
        weighted=first.weighted, outside_from=first.outside_from, outside_weight=first.outside_weight,
    )
    ends = np.cumsum([s.params.shape[0] for s in solves])
    return [(p, b, c) for p, b, c in zip(np.split(params, ends[:-1]), np.split(base, ends[:-1]),
                                          np.split(cost, ends[:-1]), strict=True)]


def fit_together(fits: list[Steps[FitReport]], deadline: Deadline | None = None) -> list[FitReport]:
    """Run several fits (`fit_steps`), their solver calls at each step batched across the
    fits: one call's fixed overhead instead of one per part (about 17 % less fitting time on
    the development library). Each report's time_s is its own steps' time plus its share (by
    rows) of the batches it was in. Raises GbcError(TIMEOUT, stage="superquadric") once
    `deadline` has passed (checked before every batch, and inside the fits)."""
    deadline = as_deadline(deadline)
    reports: list[FitReport | None] = [None] * len(fits)
    seconds = [0.0] * len(fits)
    waiting: dict[int, Solve] = {}

    def advance(index: int, answer) -> None:
        started = time.perf_counter()
        try:
            waiting[index] = fits[index].send(answer)
        except StopIteration as done:
            reports[index] = done.value
            waiting.pop(index, None)
        seconds[index] += time.perf_counter() - started

    for index in range(len(fits)):
        advance(index, None)
    while waiting:
        batches: dict[tuple, list[int]] = {}
        for index, solve in waiting.items():
            batches.setdefault(solve.batch_key(), []).append(index)
        for members in batches.values():
            deadline.check(STAGE)
            started = time.perf_counter()
            answers = _solve_batch([waiting[index] for index in members])
            elapsed = time.perf_counter() - started
            rows = sum(waiting[index].params.shape[0] for index in members)
            for index, answer in zip(members, answers, strict=True):
                seconds[index] += elapsed * waiting[index].params.shape[0] / rows
                advance(index, answer)
    return [dataclasses.replace(report, time_s=spent) for report, spent in zip(reports, seconds, strict=True)]


@dataclass(frozen=True)
class Outside:
    """Points known to lie outside the part (seen free space, free_space.py), normalised
    like the data, shuffled; every fit step takes as many of them as it has data points,
    as one-sided residuals times `weight`."""

    points: np.ndarray
    weight: float = 1.0

    @classmethod
    def none(cls) -> Outside:
        return cls(np.zeros((0, 3)))

    def joined(self, data: np.ndarray) -> tuple[np.ndarray, int | None]:
        """`data` followed by its share of outside points, and the row they start at."""
        if self.points.shape[0] == 0:
            return data, None
        return np.concatenate([data, self.points[: data.shape[0]]]), data.shape[0]


def fit_report(
    points: np.ndarray, params: FitParams = DEFAULT_PARAMS, deadline: Deadline | None = None,
    outside: np.ndarray | None = None, outside_weight: float = 1.0,
) -> FitReport:
    """Fit one superquadric to surface points (N, 3); see the module docstring. Raises
    GbcError(TIMEOUT, stage="superquadric") once `deadline` has passed (checked between
    the screening, the coarse fits, the model choice and the refinement).

    `outside` (K, 3): points the solid may not contain (seen free space, free_space.py),
    in every step one-sided residuals of weight `outside_weight` (solver.one_sided)."""
    return fit_together([fit_steps(points, params, deadline, outside, outside_weight)], deadline)[0]


def fit_steps(
    points: np.ndarray, params: FitParams, deadline: Deadline | None,
    outside: np.ndarray | None, outside_weight: float,
) -> Steps[FitReport]:
    """`fit_report` as a generator of the solves it needs (`Steps`; `fit_together` runs
    several of them together)."""
    params.validate()
    deadline = as_deadline(deadline)
    points = _check_points(points)
    reason = _degeneracy(points, params) if points.shape[0] else "no points"
    if reason is not None:
        return FitReport(degenerate_box(points), Deformation.NONE, {}, 0.0)

    centroid = points.mean(axis=0)
    centred = points - centroid
    scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", centred, centred))))
    unit = centred / scale
    rng = np.random.default_rng(params.seed)
    # Nested random subsets: the screen is the first part of the (shuffled) coarse subset.
    coarse = unit
    if unit.shape[0] > params.coarse_points:
        coarse = unit[rng.choice(unit.shape[0], params.coarse_points, replace=False)]
    screen = coarse[: params.screen_points]
    lower, upper = _bounds(params)
    moments, axes = np.linalg.eigh(unit.T @ unit)
    spreads = np.sqrt(np.maximum(moments, 0.0))

    free_space = Outside.none()
    if outside is not None and len(outside):
        normalised = (np.asarray(outside, dtype=np.float64).reshape(-1, 3) - centroid) / scale
        free_space = Outside(normalised[rng.permutation(normalised.shape[0])], outside_weight)
    screened = yield from _candidates(coarse, screen, axes, spreads, params, lower, upper, free_space)
    deadline.check(STAGE)
    vectors, frames, free = _stack([(v, f, FREE[d]) for d, v, f in screened])
    coarse_points, coarse_from = free_space.joined(coarse)
    vectors, frames, costs = yield Solve(
        vectors, frames, coarse_points, free, lower, upper, params.coarse_iterations,
        outside_from=coarse_from, outside_weight=free_space.weight,
    )
    candidates = [
        (deformation, vectors[i], frames[i]) for i, (deformation, _, _) in enumerate(screened)
    ]
    deadline.check(STAGE)
    count = coarse.shape[0]
    rms, chamfer = {}, {}
    for (deformation, _, _), cost in zip(candidates, costs, strict=True):
        rms[deformation] = min(rms.get(deformation, np.inf), float(np.sqrt(cost / count)))
    choice, pick = Deformation.NONE, 0
    if rms[Deformation.NONE] > params.noise_floor and len(candidates) > 1:
        scores = _surface_scores(candidates, coarse, cKDTree(unit))
        for (deformation, *_), score in zip(candidates, scores, strict=True):
            chamfer[deformation] = min(chamfer.get(deformation, np.inf), sum(score) / 2.0)
        totals = [fitted + covered for fitted, covered in scores]
        best_deformed = 1 + int(np.argmin(totals[1:]))
        (fitted, covered), (plain_fitted, plain_covered) = scores[best_deformed], scores[0]
        keep_factor = 1.0 - params.deformation_gain
        # Deformed if it brings the surface closer to the points without adding surface far
        # from them, or if it is better on both counts together (a ring against a sphere).
        closer = fitted < keep_factor * plain_fitted and covered <= COVERAGE_SLACK * plain_covered
        if closer or totals[best_deformed] < keep_factor * totals[0]:
            choice, pick = candidates[best_deformed][0], best_deformed
    chosen, chosen_frame = candidates[pick][1].copy(), candidates[pick][2]
    if choice != Deformation.NONE and _deformation_size(chosen, choice) < MIN_DEFORMATION[choice]:
        # The deformed fit found a better plain shape (a local minimum escaped).
        chosen[solver.DEFORMATION] = 0.0
        choice = Deformation.NONE
    if choice == Deformation.BEND:
        chosen, chosen_frame = _trim_arc(chosen, chosen_frame, coarse)

    deadline.check(STAGE)
    rows = [(chosen, chosen_frame, FREE[choice])]
    switched = _switched_section(chosen, chosen_frame, choice)
    if switched is not None:
        rows.append((switched[0], switched[1], FREE[choice]))
    all_points, all_from = free_space.joined(unit)
    final, final_frame, final_cost = yield Solve(
        *_stack(rows)[:2], all_points, _stack(rows)[2], lower, upper, params.refine_iterations,
        weighted=True, outside_from=all_from, outside_weight=free_space.weight,
    )
    pick = 1 if len(rows) == 2 and final_cost[1] <= SWITCH_PREFERENCE * final_cost[0] else 0
    vector, rotation, final_cost = final[pick], final_frame[pick], final_cost[pick:pick + 1]
    if all_from is not None:  # the residual reported is the data's alone
        data_residual = solver.jacobians(final[pick:pick + 1], final_frame[pick:pick + 1], unit,
                                         _stack(rows)[2][pick:pick + 1], weighted=True)[0]
        final_cost = np.einsum("bn,bn->b", data_residual, data_residual)
    sq = Superquadric(
        a1=float(vector[solver.A1] * scale), a2=float(vector[solver.A2] * scale),
        a3=float(vector[solver.A3] * scale),
        e1=float(vector[solver.E1]), e2=float(vector[solver.E2]),
        kx=float(vector[solver.KX]), ky=float(vector[solver.KY]), bend=float(vector[solver.BEND]),
        position=centroid + scale * vector[solver.T],
        orientation=matrix_to_quaternion(rotation),
        model_class=class_of(vector[solver.E1], vector[solver.E2], choice, params.round_exponent),
        residual=float(np.sqrt(final_cost[0] / unit.shape[0]) * scale),
    )
    rms = {key: value * scale for key, value in rms.items()}
    chamfer = {key: value * scale for key, value in chamfer.items()}
    values = np.concatenate([sq.shape_parameters(), sq.position, sq.orientation, [sq.residual]])
    if not np.isfinite(values).all():  # defensive: never hand NaN or inf downstream
        return FitReport(degenerate_box(points), Deformation.NONE, {}, 0.0)
    return FitReport(sq, choice, rms, 0.0, chamfer)


def fit_superquadric(points: np.ndarray, params: FitParams = DEFAULT_PARAMS) -> Superquadric:
    """The superquadric fitted to surface points (N, 3); `residual` is the RMS distance of
    the points to its surface (first order: radial residual / its gradient's length) in the
    points' units. Degenerate inputs give a flagged best-effort box."""
    return fit_report(points, params).superquadric


def part_points(segmented: SegmentedObject, label: int, params: FitParams) -> np.ndarray:
    """The fixed budget of area-weighted surface samples of one part (empty if no area)."""
    return _sampled_points(segmented, segmented.part_faces(label), label, params)


def _sampled_points(
    segmented: SegmentedObject, faces: np.ndarray, label: int, params: FitParams
) -> np.ndarray:
    if faces.size == 0:
        return np.zeros((0, 3))
    try:
        return sample_surface(segmented.mesh, params.point_count, params.seed + label, faces).points
    except GbcError as error:
        if error.code != ErrorCode.DEGENERATE_GEOMETRY:
            raise
        used = np.unique(segmented.mesh.faces[faces])
        return segmented.mesh.vertices[used]


def _faces_by_part(segmented: SegmentedObject) -> list[np.ndarray]:
    """The face indices of every part (in `segmented.parts` order), in one sort."""
    labels = np.asarray(segmented.face_labels)
    order = np.argsort(labels, kind="stable")
    present, starts = np.unique(labels[order], return_index=True)
    ends = np.append(starts[1:], order.size)
    where = {int(label): (int(b), int(e)) for label, b, e in zip(present, starts, ends, strict=True)}
    empty = np.zeros(0, dtype=np.int64)
    return [order[slice(*where[part.label])] if part.label in where else empty
            for part in segmented.parts]


def fitted_parts(
    segmented: SegmentedObject, max_parts: int, faces_of: list[np.ndarray] | None = None
) -> np.ndarray:
    """Indices (into `segmented.parts`) of the parts that get a full fit: the `max_parts`
    largest by surface area (ties: earlier part), in part order. `faces_of`: the parts'
    faces (`_faces_by_part`), when the caller has them."""
    count = len(segmented.parts)
    if count <= max_parts:
        return np.arange(count)
    areas = face_areas(segmented.mesh)
    faces_of = _faces_by_part(segmented) if faces_of is None else faces_of
    area = np.array([areas[faces].sum() for faces in faces_of])
    largest = np.lexsort((np.arange(count), -area))[:max_parts]
    return np.sort(largest)


def fit_out_of_free_space(points: np.ndarray, params: FitParams, deadline: Deadline,
                           free_space: SeenFreeSpace, seed: int) -> Superquadric:
    """The fit of one part of a seen side, kept out of the seen free space around it; then
    `free_space.rounds` refits, each with the free space found inside the last fit in
    place of part of the ball's points (a thin fit that the ball's draws missed)."""
    count = points.shape[0]
    part = PartHull(points)
    outside = free_space.near_part(part, count, seed)
    fitted = fit_report(points, params, deadline, outside, free_space.weight).superquadric
    for _ in range(free_space.rounds):
        crossing = free_space.inside_fit(fitted, count // 2, seed, part)
        if crossing.shape[0] < MIN_CROSSING_POINTS:
            break
        outside = np.concatenate([crossing, outside])[:count]
        fitted = fit_report(points, params, deadline, outside, free_space.weight).superquadric
    return fitted


def fit_parts_timed(
    segmented: SegmentedObject, params: FitParams = DEFAULT_PARAMS, deadline: Deadline | None = None
) -> tuple[SegmentedObject, list[float]]:
    """`fit_parts` plus the time (s) of each part's sampling and fit, in part order (a
    batched fit's: its own steps and its share of the batches, `fit_together`)."""
    params.validate()
    deadline = as_deadline(deadline)
    deadline.check(STAGE)
    result = copy.deepcopy(segmented)
    # One seen side: its free space (one ray scene) serves the fits and the completion.
    seen = None
    if result.mesh.viewpoint is not None:
        seen = SeenFreeSpace(result.mesh, result.mesh.viewpoint, params.free_space_margin,
                             params.free_space_weight, params.free_space_rounds)
    free_space = seen if params.seen_side_free_space else None
    faces_of = _faces_by_part(result)
    fitted = np.zeros(len(result.parts), dtype=bool)
    fitted[fitted_parts(result, params.max_parts, faces_of)] = True
    times = [0.0] * len(result.parts)
    together: dict[int, Steps[FitReport]] = {}  # part index -> its fit, batched
    for index, part in enumerate(result.parts):
        if fitted[index] or index % 64 == 0:
            deadline.check(STAGE)
        started = time.perf_counter()
        if fitted[index]:
            points = _sampled_points(result, faces_of[index], part.label, params)
            if free_space is not None and points.shape[0]:
                part.superquadric = fit_out_of_free_space(points, params, deadline, free_space,
                                                           params.seed + part.label)
            else:
                together[index] = fit_steps(points, params, deadline, None, 1.0)
        else:
            # Beyond max_parts: the cheap box of its vertices, so later stages see every part.
            used = np.unique(result.mesh.faces[faces_of[index]])
            part.superquadric = degenerate_box(result.mesh.vertices[used])
        times[index] = time.perf_counter() - started
    for index, report in zip(together, fit_together(list(together.values()), deadline), strict=True):
        result.parts[index].superquadric = report.superquadric
        times[index] += report.time_s
    if seen is not None and params.complete_hidden_side:
        result.hidden_side = hidden_side(result, seen, params.completion_resolution, params.max_free_share)
    return result, times


def fit_parts(
    segmented: SegmentedObject, params: FitParams = DEFAULT_PARAMS, deadline: Deadline | None = None
) -> SegmentedObject:
    """A copy of the segmented object with every part's superquadric fitted.

    A mesh of one seen side (`mesh.viewpoint` set): with `params.seen_side_free_space`
    every fitted solid is kept out of the space that camera saw empty near its part
    (free_space.py, `fit_out_of_free_space`), and with `params.complete_hidden_side` the
    copy's `hidden_side` holds the faces the fits add where the camera could not see
    (completion.py).

    Parts with no area, fewer than `min_points` distinct points, or collinear/coplanar
    points get a best-effort box flagged `degenerate`; so do all but the `max_parts`
    largest parts (by area) of an object with more. Raises GbcError(TIMEOUT,
    stage="superquadric") once `deadline` has passed (checked before every fitted part's
    sampling, before every solver batch and between the steps of each fit).
    """
    return fit_parts_timed(segmented, params, deadline)[0]
