"""Parameters of superquadric fitting (one frozen dataclass, ranges and descriptions)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from gbc_common.params import SEED_MAX, StageParams, param


@dataclass(frozen=True)
class FitParams(StageParams):
    point_count: int = param(
        1000, "area-weighted surface samples drawn per part (fixed budget per part)", 20, 100000
    )
    screen_points: int = param(
        128,
        "points of the small subset on which every restart is screened (a part of the "
        "coarse subset)",
        20,
        100000,
    )
    coarse_points: int = param(
        256,
        "points of the subset on which the best restart of each model family is fitted "
        "and the model is chosen (the chosen model is then refined on all points)",
        20,
        100000,
    )
    plain_iterations: int = param(
        4, "Levenberg-Marquardt iterations of the plain restarts before the deformed ones start "
        "from them", 1, 500
    )
    screen_iterations: int = param(
        3, "Levenberg-Marquardt iterations of every restart on the screen subset", 0, 500
    )
    coarse_iterations: int = param(
        8, "Levenberg-Marquardt iterations of each family's best restart on the coarse subset",
        0, 500
    )
    refine_iterations: int = param(
        4, "Levenberg-Marquardt iterations of the chosen model on all points", 0, 500
    )
    max_bend: float = param(
        1.5 * math.pi,
        "largest bending angle the fit may use (radians, both signs); 3 pi / 2 covers mug "
        "handles (torus segments of 180-270 degrees)",
        0.0,
        2.0 * math.pi,
    )
    max_taper: float = param(
        0.95, "largest |kx|, |ky|; below 1 so the taper factor stays positive on the part", 0.0, 1.0
    )
    deformation_gain: float = param(
        0.07,
        "a deformed model must reduce the RMS residual of the plain one by at least this "
        "fraction (complexity penalty of the extra parameters)",
        0.0,
        1.0,
    )
    noise_floor: float = param(
        0.002,
        "RMS residual, as a fraction of the part's RMS radius, below which a fit counts as "
        "exact and no deformation is added",
        0.0,
        1.0,
    )
    round_exponent: float = param(
        0.6,
        "exponent threshold between square (box-like) and round profiles or sections for "
        "the model class",
        0.1,
        1.9,
    )
    max_parts: int = param(
        64,
        "at most this many parts, the largest by surface area, get a full fit; the others "
        "(floating fragments of a bad scan) get a best-effort box of their vertices, "
        "flagged degenerate (caps the time on pathological part counts; the objects of the "
        "benchmarks have at most 6 parts)",
        1,
        100000,
    )
    min_points: int = param(
        10, "parts with fewer distinct points are flagged degenerate (best-effort box)", 4, 1000
    )
    flatness: float = param(
        1e-4,
        "parts whose smallest inertia axis is below this fraction of the largest are "
        "collinear or coplanar: flagged degenerate (best-effort box)",
        0.0,
        0.5,
    )
    seen_side_free_space: bool = param(
        True,
        "a mesh of the one side a depth camera saw (ObjectMesh viewpoint set) gets fits kept "
        "out of the space that camera saw empty (in front of the seen surface, beside its "
        "silhouette), so that they model the hidden side",
    )
    free_space_margin: float = param(
        0.003,
        "seen free space begins this far (m) from the seen surface (the depth noise); a face "
        "completing the hidden side is kept only this far or more behind the seen surface "
        "along the camera's ray",
        0.0, 0.1,
    )
    free_space_weight: float = param(
        10.0,
        "weight of a seen free-space point inside a fitted solid, against a surface point's "
        "distance (both as residuals)",
        0.0, 1000.0,
    )
    free_space_rounds: int = param(
        2,
        "refits of each seen part with the free space found inside its last fit (a thin "
        "fit's crossing, which points drawn around the part rarely hit)",
        0, 10,
    )
    complete_hidden_side: bool = param(
        True,
        "a one-view mesh's parts' fits also complete its hidden side (SegmentedObject "
        "hidden_side): the grasp stage grasps there when the seen side gives no grasp",
    )
    completion_resolution: int = param(
        16, "latitude rows of each completing superquadric's mesh (about 8 x this^2 faces)", 3, 128,
    )
    max_free_share: float = param(
        0.35,
        "a part's fit with more than this share of its surface area in seen free space (in "
        "front of the seen surface or beside its silhouette) crosses what the camera saw empty: "
        "its part is not completed (a convex part's fit has about half its surface on the seen "
        "side, none in free space)",
        0.0, 1.0,
    )
    seed: int = param(0, "seed of the surface samples and subsets", 0, SEED_MAX)
