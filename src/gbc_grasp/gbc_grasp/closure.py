"""Exact force-closure tests on a set of primitive wrenches (N, 6), the references.

A grasp is force-closure iff its primitive wrenches positively span R^6, i.e. the origin
lies strictly inside their convex hull (Salisbury & Roth; the paper's proposition 1).

- `hull_force_closure`: qhull (scipy) hull of the wrenches, origin strictly inside every
  facet, after a rank-6 check (qhull cannot build a hull of a flat point set).
- `lp_force_closure`: Liu-style LP with HiGHS: maximise t subject to
  sum_i lambda_i w_i = 0, sum_i lambda_i = 1, lambda_i >= t. The origin is a strictly
  positive convex combination of all wrenches iff t* > 0, which together with rank 6 puts
  it in the interior of the hull.
- `ferrari_canny_epsilon`: the L1 quality: the distance from the origin to the nearest
  hull facet (the radius of the largest wrench ball inside the hull), -1 when not
  force-closure.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

# Relative tolerances: facet offsets and LP margins below these (times the wrench scale)
# count as "on the boundary", i.e. not force-closure.
RANK_TOLERANCE = 1e-9
INTERIOR_TOLERANCE = 1e-9
JOGGLED = "QJ"


def _as_wrenches(wrenches: np.ndarray) -> np.ndarray:
    return np.asarray(wrenches, dtype=np.float64).reshape(-1, 6)


def wrench_rank(wrenches: np.ndarray) -> int:
    """Numerical rank of the wrench set (relative tolerance on the singular values)."""
    w = _as_wrenches(wrenches)
    if w.shape[0] == 0:
        return 0
    singular = np.linalg.svd(w, compute_uv=False)
    return int(np.sum(singular > RANK_TOLERANCE * max(singular[0], 1e-300)))


def _hull_offsets(wrenches: np.ndarray, options: str | None = None) -> np.ndarray | None:
    """Signed distances of the origin from the hull facets (negative inside), or None."""
    w = _as_wrenches(wrenches)
    if w.shape[0] < 7 or wrench_rank(w) < 6:
        return None
    try:
        hull = ConvexHull(w, qhull_options=options)
    except QhullError:
        return None
    # equations: unit outward normal a and offset b with a.x + b <= 0 inside; at x = 0: b.
    return hull.equations[:, -1]


def hull_force_closure(wrenches: np.ndarray) -> bool:
    """Force closure by qhull: rank 6 and the origin strictly inside the hull."""
    offsets = _hull_offsets(wrenches)
    if offsets is None:
        return False
    scale = float(np.abs(_as_wrenches(wrenches)).max())
    return bool(np.all(offsets < -INTERIOR_TOLERANCE * scale))


def ferrari_canny_epsilon(wrenches: np.ndarray) -> float:
    """Ferrari-Canny L1 epsilon: min distance from the origin to a hull facet; -1 if not FC.

    The hull is qhull's of joggled input (QJ: simplicial facets, no merging, about twice
    as fast in 6-D; deterministic): it moves the facets by about 1e-10 of the wrench scale,
    far below INTERIOR_TOLERANCE, so only the epsilon's last digits change.
    """
    offsets = _hull_offsets(wrenches, JOGGLED)
    if offsets is None:
        return -1.0
    scale = float(np.abs(_as_wrenches(wrenches)).max())
    if not np.all(offsets < -INTERIOR_TOLERANCE * scale):
        return -1.0
    return float(-offsets.max())


def lp_margin(wrenches: np.ndarray) -> float:
    """Optimal t of the Liu-style LP (the smallest weight of a convex combination = 0).

    Positive iff the origin is a strictly positive convex combination of all wrenches;
    0 when it is only on the boundary or outside (t is bounded below by 0 here).
    """
    w = _as_wrenches(wrenches)
    count = w.shape[0]
    if count == 0:
        return 0.0
    # Variables mu_i = lambda_i - t >= 0 and t in [0, 1/N]; minimise -t subject to
    # sum_i mu_i w_i + t sum_i w_i = 0 and sum_i mu_i + N t = 1 (7 rows, no inequalities).
    cost = np.zeros(count + 1)
    cost[-1] = -1.0
    a_eq = np.zeros((7, count + 1))
    a_eq[:6, :count] = w.T
    a_eq[:6, count] = w.sum(axis=0)
    a_eq[6, :count] = 1.0
    a_eq[6, count] = count
    b_eq = np.zeros(7)
    b_eq[6] = 1.0
    bounds = [(0.0, None)] * count + [(0.0, 1.0 / count)]
    result = linprog(cost, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if result.status != 0:
        return 0.0
    return float(result.x[-1])


def lp_force_closure(wrenches: np.ndarray) -> bool:
    """Force closure by the LP: rank 6 and a strictly positive convex combination = 0."""
    w = _as_wrenches(wrenches)
    if w.shape[0] < 7 or wrench_rank(w) < 6:
        return False
    # t* <= 1/N; demand it clearly above the solver's feasibility tolerance (1e-7).
    return lp_margin(w) > 1e-6 / w.shape[0]
