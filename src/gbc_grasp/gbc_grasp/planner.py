"""Grasp search with the paper's algorithm (the listing of section 6.3), and `plan_grasp`.

The listing, vectorised: draw a batch of random n-1 finger placements (area-weighted, at
least `min_contact_distance` apart), find L bases per placement and their quality Q
(eq. 7), drop placements under the threshold, then test `nmax` random nth-finger
candidates against every kept placement in one matrix product. For each placement the
first candidate (in draw order, i.e. the ntry loop) that the sufficient condition
certifies makes a grasp; a placement with none is abandoned (ntry > nmax: go to step 1).
Batches start small (a first grasp comes fast) and grow (throughput).

Every certified grasp is verified with the exact LP test before it counts; its epsilon
(Ferrari-Canny L1, qhull) ranks it. The search stops at the time budget or once
`grasps_to_rank` verified grasps were ranked. The sequence of grasps is a function of
the seed alone; which of them are reached before the time budget depends on the machine.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Contact, Grasp, SegmentedObject
from gbc_grasp import sufficient
from gbc_grasp.closure import ferrari_canny_epsilon, lp_force_closure
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import ContactCandidates, handle_faces, sample_candidates

FIRST_BATCH = 1
LARGEST_BATCH = 64
FIRST_TRY_WINDOW = 16
DEFAULT_PARAMS = GraspParams()  # frozen, so one shared default is safe


@dataclass
class FoundGrasp:
    """A grasp as candidate indices, with its certificate and exact checks."""

    indices: np.ndarray  # (n,) into the candidates; the last is the nth finger
    basis_quality: float
    force_closure: bool  # verified by the LP test
    epsilon: float  # Ferrari-Canny L1; -1 when not computed or not force-closure
    found_after: float  # seconds since the search started


@dataclass
class SearchResult:
    first: FoundGrasp | None = None
    best: FoundGrasp | None = None
    grasps: list[FoundGrasp] = field(default_factory=list)
    placements_tried: int = 0
    placements_accepted: int = 0
    nth_finger_tests: int = 0  # (placement, candidate) pairs tested, each against L bases
    certified: int = 0
    verification_failures: int = 0  # certified but rejected by the LP: must stay 0
    time_to_first_certified: float = float("nan")
    time_to_first: float = float("nan")
    test_seconds: float = 0.0  # time spent in the vectorised nth-finger tests alone
    elapsed: float = 0.0


def pairwise_far(points: np.ndarray, distance: float) -> np.ndarray:
    """(S, f, 3) -> (S,) True where every two of the f points are >= distance apart."""
    gaps = np.linalg.norm(points[:, :, None] - points[:, None, :], axis=-1)
    off_diagonal = ~np.eye(points.shape[1], dtype=bool)
    return np.all(gaps[:, off_diagonal] >= distance, axis=1) & np.all(
        gaps[:, off_diagonal] > 0, axis=1
    )


def _check_fingers(fingers: int) -> None:
    if not 3 <= fingers <= 10:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            f"fingers must be in [3, 10] (two hard contacts never reach force closure), "
            f"got {fingers}",
        )


def search_grasps(
    candidates: ContactCandidates,
    params: GraspParams,
    rank: bool = True,
    verify: bool = True,
) -> SearchResult:
    """Run the paper's algorithm on `candidates` within `params.time_budget`.

    rank=False stops at the first verified grasp (no epsilon); verify=False skips the LP
    (only for measuring the condition alone: such grasps have force_closure False).
    """
    params.validate()
    _check_fingers(params.fingers)
    start = time.perf_counter()
    rng = np.random.default_rng(params.seed)
    result = SearchResult()
    fingers, edges = params.fingers, candidates.cone_edges
    first_count = fingers - 1
    combinations = sufficient.cone_combinations(edges)
    per_candidate = (edges * edges * 5) if fingers == 3 else edges * 6
    batch = FIRST_BATCH
    wanted = params.grasps_to_rank if rank else 1

    def remaining() -> float:
        return params.time_budget - (time.perf_counter() - start)

    while remaining() > 0 and len(result.grasps) < wanted:
        placements = rng.integers(0, candidates.count, (batch, first_count))
        result.placements_tried += batch
        batch = min(2 * batch, LARGEST_BATCH)
        tries = rng.integers(0, candidates.count, (placements.shape[0], params.nmax))
        far = pairwise_far(candidates.points[placements], params.min_contact_distance)
        placements, tries = placements[far], tries[far]
        if placements.shape[0] == 0:
            continue
        test_start = time.perf_counter()
        wrenches = candidates.wrenches[placements]
        if fingers == 3:
            bases = sufficient.pair_bases(
                wrenches, rng, params.bases_per_placement, params.threshold
            )
        else:
            bases = sufficient.placement_bases(
                wrenches, rng, params.bases_per_placement, params.threshold
            )
        accepted = bases.placement_quality > 0
        result.placements_accepted += int(accepted.sum())
        found = _test_nth_fingers(candidates, params, placements, tries, bases, accepted,
                                  combinations, per_candidate, result,
                                  deadline=start + params.time_budget)
        result.test_seconds += time.perf_counter() - test_start
        for indices, quality in found:
            result.certified += 1
            if np.isnan(result.time_to_first_certified):
                result.time_to_first_certified = time.perf_counter() - start
            grasp_wrenches = candidates.wrenches[indices].reshape(-1, 6)
            closure = lp_force_closure(grasp_wrenches) if verify else False
            if verify and not closure:
                result.verification_failures += 1
                continue
            found_after = time.perf_counter() - start
            epsilon = ferrari_canny_epsilon(grasp_wrenches) if rank else -1.0
            if rank and verify and epsilon <= 0:  # the hull must agree with the LP too
                result.verification_failures += 1
                continue
            grasp = FoundGrasp(indices, quality, closure, epsilon, found_after)
            result.grasps.append(grasp)
            if result.first is None:
                result.first = grasp
                result.time_to_first = grasp.found_after
            if result.best is None or grasp.epsilon > result.best.epsilon:
                result.best = grasp
            if len(result.grasps) >= wanted or remaining() <= 0:
                break
    result.elapsed = time.perf_counter() - start
    return result


def _test_nth_fingers(
    candidates: ContactCandidates,
    params: GraspParams,
    placements: np.ndarray,
    tries: np.ndarray,
    bases: sufficient.PlacementBases | sufficient.PairBases,
    accepted: np.ndarray,
    combinations: np.ndarray,
    per_candidate: int,
    result: SearchResult,
    deadline: float,
) -> list[tuple[np.ndarray, float]]:
    """The ntry loop for every accepted placement at once; first certified try of each.

    Placements are processed in blocks (bounded memory), and the tries of a block in
    windows of doubling size (FIRST_TRY_WINDOW, then 2x, ...), each window only for the
    placements still without a hit: the order of the ntry loop is kept while a placement
    that succeeds early costs only its first window. Blocks after the deadline are dropped
    so that the search keeps to its time budget.
    """
    found: list[tuple[int, np.ndarray, float]] = []  # (placement row, indices, quality)
    rows = np.flatnonzero(accepted)
    keep = bases.quality.shape[1]
    chunk = max(1, sufficient.BLOCK_ELEMENTS // (per_candidate * params.nmax * keep))
    for begin in range(0, rows.size, chunk):
        if begin and time.perf_counter() > deadline:
            break
        block = rows[begin : begin + chunk]
        open_rows = block
        window_start, window = 0, FIRST_TRY_WINDOW
        while open_rows.size and window_start < params.nmax:
            window_end = min(window_start + window, params.nmax)
            hit, quality, window_tries = _test_window(
                candidates, params, placements, tries[:, window_start:window_end], bases,
                open_rows, combinations,
            )
            result.nth_finger_tests += int(hit.size)
            solved = hit.any(axis=1)
            for local in np.flatnonzero(solved):
                try_index = int(np.argmax(hit[local]))
                row = open_rows[local]
                indices = np.append(placements[row], window_tries[local, try_index])
                found.append((int(row), indices, float(quality[local, try_index])))
            open_rows = open_rows[~solved]
            window_start, window = window_end, 2 * window
    # Report grasps in placement order, as the sequential listing would find them.
    found.sort(key=lambda item: item[0])
    return [(indices, quality) for _, indices, quality in found]


def _test_window(
    candidates: ContactCandidates,
    params: GraspParams,
    placements: np.ndarray,
    tries: np.ndarray,
    bases: sufficient.PlacementBases | sufficient.PairBases,
    rows: np.ndarray,
    combinations: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """hit (s, w), basis quality (s, w) and the tries (s, w) for placements `rows`."""
    block_tries = tries[rows]
    # A try closer than min_contact_distance to a placed finger is not a valid contact.
    gaps = np.linalg.norm(
        candidates.points[block_tries][:, :, None] - candidates.points[placements[rows]][:, None],
        axis=-1,
    )
    valid = np.all(gaps >= params.min_contact_distance, axis=2) & np.all(gaps > 0, axis=2)
    trial_wrenches = candidates.wrenches[block_tries]  # (s, w, m, 6)
    if params.fingers == 3:
        subset = sufficient.PairBases(
            bases.rows[rows], bases.dual[rows], bases.normal[rows], bases.quality[rows]
        )
        hit, _, quality = sufficient.certify_third_finger(subset, trial_wrenches)
    else:
        subset = sufficient.PlacementBases(bases.inverse[rows], bases.quality[rows])
        hit, which = sufficient.certify_candidates(subset, trial_wrenches, combinations)
        quality = np.take_along_axis(bases.quality[rows], np.maximum(which, 0), axis=1)
    return hit & valid, quality, block_tries


def plan_grasp(segmented: SegmentedObject, params: GraspParams = DEFAULT_PARAMS) -> Grasp:
    """The best (by epsilon) verified force-closure grasp on `segmented.handle_part`.

    Raises GbcError: NO_HANDLE (no handle chosen), INVALID_INPUT (empty or unknown part),
    INVALID_PARAMETER (fingers, mu, cone edges out of range), DEGENERATE_GEOMETRY (the
    part cannot hold n separated contacts, or no set of its contacts is force-closure at
    all), NO_FORCE_CLOSURE (none found within params.time_budget).
    """
    grasp, _ = plan_grasp_with_result(segmented, params)
    return grasp


def plan_grasp_with_result(
    segmented: SegmentedObject, params: GraspParams = DEFAULT_PARAMS
) -> tuple[Grasp, SearchResult]:
    """`plan_grasp`, also returning the search's first/best grasps, counts and timings."""
    params.validate()
    _check_fingers(params.fingers)
    faces = handle_faces(segmented)
    candidates = sample_candidates(
        segmented.mesh, faces, params.candidate_count, params.friction_coefficient,
        params.cone_edges, params.seed,
    )
    check_graspable(candidates, params)
    result = search_grasps(candidates, params)
    if result.best is None:
        raise GbcError(
            ErrorCode.NO_FORCE_CLOSURE,
            f"no {params.fingers}-finger force-closure grasp with mu = "
            f"{params.friction_coefficient} found on part {segmented.handle_part} within "
            f"{params.time_budget} s ({result.placements_tried} placements, "
            f"{result.nth_finger_tests} nth-finger tests)",
        )
    best = result.best
    contacts = [
        Contact(
            position=candidates.points[index],
            normal=candidates.normals[index],
            finger=finger,
            face=int(candidates.faces[index]),
        )
        for finger, index in enumerate(best.indices)
    ]
    grasp = Grasp(
        contacts=contacts,
        friction_coefficient=params.friction_coefficient,
        cone_edges=params.cone_edges,
        force_closure=best.force_closure,
        basis_quality=best.basis_quality,
        epsilon=best.epsilon,
        grasp_quality=best.epsilon,
        handle_part=segmented.handle_part,
        object_id=segmented.object_id,
    )
    return grasp, result


def check_graspable(candidates: ContactCandidates, params: GraspParams) -> None:
    """DEGENERATE_GEOMETRY when the part cannot carry any n-finger force-closure grasp.

    Two necessary conditions, both cheap: n candidates pairwise min_contact_distance apart
    can exist (a greedy farthest-point pick reaches at least half the best possible
    spacing, so spacing under half the minimum proves it impossible), and the wrenches of
    all candidates together (a subsample) are force-closure (a flat or one-sided patch
    never is).
    """
    points = candidates.points
    chosen = [0]
    distance = np.linalg.norm(points - points[0], axis=1)
    for _ in range(params.fingers - 1):
        far = int(np.argmax(distance))
        if distance[far] < max(0.5 * params.min_contact_distance, 1e-12 * candidates.length):
            raise GbcError(
                ErrorCode.DEGENERATE_GEOMETRY,
                f"the handle part is too small for {params.fingers} contacts "
                f"{params.min_contact_distance} apart (characteristic length "
                f"{candidates.length:.4g})",
            )
        chosen.append(far)
        distance = np.minimum(distance, np.linalg.norm(points - points[far], axis=1))
    spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-9 * spread[0]:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY,
                       "the handle part's points are aligned: no 3 non-aligned contacts")
    step = max(1, candidates.count // 200)
    if not lp_force_closure(candidates.wrenches[::step].reshape(-1, 6)):
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY,
            f"the handle part is too flat or one-sided: even all its contacts together are "
            f"not force-closure with mu = {params.friction_coefficient}",
        )
