"""Parameters of grasp synthesis (one frozen dataclass, ranges drive validation and ROS)."""

from __future__ import annotations

from dataclasses import dataclass

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.params import SEED_MAX, StageParams, param


@dataclass(frozen=True)
class GraspParams(StageParams):
    fingers: int = param(4, "number of fingers (hard point contacts with friction)", 3, 10)
    friction_coefficient: float = param(
        0.5, "Coulomb friction coefficient mu between fingertip and object (> 0)", 0.0, 10.0
    )
    cone_edges: int = param(8, "edges of the linearised friction cone", 3, 64)
    threshold: float = param(
        1e-4,
        "minimum basis quality Q (eq. 7: |det B| / h_max^6, in [0, 1]) of the n-1 first "
        "fingers (n = 3: vol5 / h_max^5 of the 2 first); placements below it are redrawn",
        0.0,
        1.0,
    )
    nmax: int = param(200, "nth-finger candidates tried per accepted n-1 finger placement", 1,
                      100000)
    bases_per_placement: int = param(
        8, "6-D bases kept (the best by Q) per n-1 finger placement", 1, 256
    )
    candidate_count: int = param(
        2000, "area-weighted contact candidates sampled on the handle part", 50, 200000
    )
    min_contact_distance: float = param(
        0.005,
        "minimum distance between two contacts, in mesh units (a fingertip's width); "
        "0 allows coincident contacts",
        0.0,
        1e6,
    )
    time_budget: float = param(
        2.0, "seconds to search; the best grasp found so far is returned", 1e-3, 3600.0
    )
    grasps_to_rank: int = param(
        32,
        "certified grasps collected and screened by the epsilon of their inscribed cone "
        "(every other edge) before the search stops; the time budget is only a cap",
        1,
        1000000,
    )
    grasps_to_refine: int = param(
        4, "best screened grasps whose exact Ferrari-Canny epsilon is computed", 1, 1000000
    )
    fallback_to_next_part: bool = param(
        True,
        "when the handle part provably cannot carry the grasp (flat, one-sided, too small "
        "for n separated contacts), grasp the next part by handle score instead of failing",
    )
    seed: int = param(
        0, "seed of every random choice (contact sampling and search)", 0, SEED_MAX
    )

    def validate(self) -> GraspParams:
        super().validate()
        if not self.friction_coefficient > 0:
            raise GbcError(
                ErrorCode.INVALID_PARAMETER,
                f"friction_coefficient must be > 0, got {self.friction_coefficient}",
            )
        return self
