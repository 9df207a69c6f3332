"""The classic baseline: random n-contact grasps, each checked by an exact test.

Draws n candidates (the same `ContactCandidates` the paper's method uses), skips sets
closer than `min_contact_distance`, and tests the grasp with qhull (whose facets also give
epsilon) or with the LP (then epsilon by qhull for the force-closure ones only). For the
benchmark's comparison (b) and (c); the results use the planner's SearchResult, where
`nth_finger_tests` counts whole grasps tested.
"""

from __future__ import annotations

import time

import numpy as np

from gbc_grasp.closure import ferrari_canny_epsilon, lp_force_closure
from gbc_grasp.planner import FoundGrasp, SearchResult, pairwise_far
from gbc_grasp.sampler import ContactCandidates

TESTS = ("hull", "lp")


def random_search(
    candidates: ContactCandidates,
    fingers: int,
    test: str,
    time_budget: float,
    seed: int,
    min_contact_distance: float = 0.0,
    rank: bool = True,
    grasps_to_rank: int = 1_000_000,
) -> SearchResult:
    """Random grasps tested by `test` ("hull" or "lp") until the budget or enough grasps."""
    if test not in TESTS:
        raise ValueError(f"test must be one of {TESTS}, got {test!r}")
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    result = SearchResult()
    wanted = grasps_to_rank if rank else 1
    while time.perf_counter() - start < time_budget and len(result.grasps) < wanted:
        indices = rng.integers(0, candidates.count, fingers)
        result.placements_tried += 1
        if not pairwise_far(candidates.points[indices][None], min_contact_distance)[0]:
            continue
        wrenches = candidates.wrenches[indices].reshape(-1, 6)
        result.nth_finger_tests += 1
        if test == "hull":  # one hull gives both the test and epsilon
            epsilon = ferrari_canny_epsilon(wrenches)
            closure = epsilon > 0
            found_after = time.perf_counter() - start
        else:
            closure = lp_force_closure(wrenches)
            found_after = time.perf_counter() - start
            epsilon = ferrari_canny_epsilon(wrenches) if closure and rank else -1.0
        if not closure:
            continue
        grasp = FoundGrasp(indices, 0.0, True, epsilon, found_after)
        result.grasps.append(grasp)
        result.certified += 1
        if result.first is None:
            result.first = grasp
            result.time_to_first = result.time_to_first_certified = found_after
        if result.best is None or grasp.epsilon > result.best.epsilon:
            result.best = grasp
    result.elapsed = time.perf_counter() - start
    return result
