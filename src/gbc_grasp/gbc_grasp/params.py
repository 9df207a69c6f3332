"""Parameters of grasp synthesis (one frozen dataclass, ranges drive validation and ROS)."""

from __future__ import annotations

from dataclasses import dataclass

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.params import SEED_MAX, StageParams, param

NO_HAND = "none"  # gbc_hands.NO_HAND, named here so that params need not load the hand library


@dataclass(frozen=True)
class GraspParams(StageParams):
    fingers: int = param(4, "number of fingers (hard point contacts with friction)", 3, 10)
    friction_coefficient: float = param(
        0.5, "Coulomb friction coefficient mu between fingertip and object (> 0)", 0.0, 10.0
    )
    cone_edges: int = param(8, "edges of the linearised friction cone", 3, 64)
    hidden_side_friction_share: float = param(
        0.7,
        "a one-view object whose seen side gives no grasp is grasped with its hidden side "
        "completed by its parts' fits (SegmentedObject hidden_side), planned with the friction "
        "coefficient times this: the margin for the hidden surface's unknown normals",
        0.05, 1.0,
    )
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
    hand: str = param(
        "none",
        "hand to place (a name of `gbc hands`, or a hand.yaml path); 'none': free-floating "
        "point contacts (fingers of them)",
    )
    hand_grasps: int = param(
        8, "hand grasps returned, ranked by grasp_quality (the search stops once it has them)",
        1, 256,
    )
    hand_poses: int = param(
        600, "wrist poses tried at most per part by the hand search", 1, 1000000
    )
    first_grasp_share: float = param(
        0.75,
        "share of the hand search's remaining time budget a part may search before its "
        "first grasp: a part with none by then gives way to the next part by handle score "
        "(with fallback_to_next_part; the last part searches to the end of the budget)",
        0.01,
        1.0,
    )
    clearance: float = param(
        0.002, "smallest distance (m) every link but the fingertip pads keeps from the object",
        0.0, 0.1,
    )
    max_penetration: float = param(
        0.001, "deepest a fingertip link may sink into the object (m)", 0.0, 0.01
    )
    pad_alignment: float = param(
        1.3,
        "largest angle (rad) between a pad's normal and the surface's inward normal (a "
        "fingertip's rounded end touches up to about 75 degrees off its pad's centre)",
        0.0, 1.57,
    )
    payload_mass: float = param(
        0.0,
        "mass (kg) a hand grasp must hold against gravity along any of the object frame's six "
        "axis directions, with a safety factor of 2: sets each hand grasp's max_contact_force "
        "(capped by the hand), and grasps whose hand cannot hold it rank last; 0: the "
        "object's volume times payload_density",
        0.0, 1000.0,
    )
    payload_density: float = param(
        1000.0,
        "density (kg/m^3) that weighs the object when payload_mass is 0 (a closed mesh's "
        "volume, an open one's convex hull); water by default, like the physics check",
        1.0, 100000.0,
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


def check_hand(name: str, load: bool = True) -> None:
    """Raise GbcError(INVALID_PARAMETER) naming `name` and the known hands when it names no
    hand (or its description is broken). `load` builds the hand now, so the first grasp
    does not pay for it (gbc_hands caches it per process); False only resolves the name."""
    if name in ("", NO_HAND):
        return
    from gbc_hands import load_hand, resolve_hand

    try:
        load_hand(name) if load else resolve_hand(name)
    except GbcError:
        raise
    except Exception as error:  # a broken URDF or mesh: the hand is unusable, say why
        raise GbcError(
            ErrorCode.INVALID_PARAMETER, f"hand {name!r} cannot be loaded: {type(error).__name__}: {error}"
        ) from error
