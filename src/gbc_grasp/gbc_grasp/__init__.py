"""Force-closure grasp synthesis on the handle part (paper section 6).

Public API:
- `plan_grasp(segmented, params) -> Grasp`: the best verified grasp on the handle part
  (or, when the handle provably cannot carry one, on the next part by handle score;
  `fallback_note` says so); `plan_grasp_with_result` also returns the search's first/best
  grasps and counts.
- `GraspParams`: fingers, friction_coefficient, cone_edges, threshold, nmax, time_budget,
  seed, ...
- `friction_cone_edges(normal, mu, edges)`: unit edge directions of one contact's cone
  (for markers and pictures).
- exact tests: `hull_force_closure`, `lp_force_closure`, `ferrari_canny_epsilon`.
"""

from gbc_grasp.closure import ferrari_canny_epsilon, hull_force_closure, lp_force_closure
from gbc_grasp.params import GraspParams
from gbc_grasp.planner import (
    FoundGrasp,
    SearchResult,
    fallback_note,
    graspable_part,
    plan_grasp,
    plan_grasp_with_result,
    search_grasps,
)
from gbc_grasp.sampler import ContactCandidates, sample_candidates
from gbc_grasp.wrench import friction_cone_edges, primitive_wrenches

__all__ = [
    "ContactCandidates",
    "FoundGrasp",
    "GraspParams",
    "SearchResult",
    "fallback_note",
    "ferrari_canny_epsilon",
    "friction_cone_edges",
    "graspable_part",
    "hull_force_closure",
    "lp_force_closure",
    "plan_grasp",
    "plan_grasp_with_result",
    "primitive_wrenches",
    "sample_candidates",
    "search_grasps",
]
