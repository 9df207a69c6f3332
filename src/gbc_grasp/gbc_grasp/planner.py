"""Grasp search with the paper's algorithm (the listing of section 6.3), and `plan_grasp`.

The listing, vectorised: draw a batch of random n-1 finger placements (area-weighted, at
least `min_contact_distance` apart), find L bases per placement and their quality Q
(eq. 7), drop placements under the threshold, then test `nmax` random nth-finger
candidates against every kept placement in one matrix product. For each placement the
first candidate (in draw order, i.e. the ntry loop) that the sufficient condition
certifies makes a grasp; a placement with none is abandoned (ntry > nmax: go to step 1).
Batches start small (a first grasp comes fast) and grow (throughput).

The certificate is the robust one of `gbc_grasp.sufficient` (a floating-point proof of
force closure), so a certified grasp counts as found without an LP. Ranking (rank=True):
the search collects `grasps_to_rank` certified grasps, screens each by the Ferrari-Canny
epsilon of an inscribed cone (every other edge: a lower bound of the true epsilon, about
4x cheaper than the full hull and ranked almost identically), computes the exact epsilon
(qhull) of the `grasps_to_refine` best screened ones and returns the best. The grasps it
reports (first and best) are verified with the exact LP test and qhull.

Determinism: every phase stops after a fixed count, so the result is a function of the
candidates, params and seed alone; `time_budget` is only a hard cap (phases stop at
COLLECT_SHARE / SCREEN_SHARE / all of it). A result depends on timing only when a cap
fires (a hard part, or a budget too small for the counts).

`plan_grasp` takes an optional request-wide `deadline`: the search's budget is
min(time_budget, what the deadline leaves); when the deadline is what cut the search short
and nothing was found, the answer is TIMEOUT (stage "grasp"), not NO_FORCE_CLOSURE.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Contact, Grasp, SegmentedObject
from gbc_grasp import sufficient
from gbc_grasp.closure import ferrari_canny_epsilon, lp_force_closure
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import ContactCandidates, handle_faces, sample_candidates

FIRST_BATCH = 1
LARGEST_BATCH = 64
FIRST_TRY_WINDOW = 32
# Shares of time_budget after which collecting certified grasps / screening them stops.
COLLECT_SHARE = 0.15
SCREEN_SHARE = 0.8
REFINE_OVER_SCREEN = 4.0  # a full-cone epsilon's cost, in screenings (twice the edges)
DEFAULT_PARAMS = GraspParams()  # frozen, so one shared default is safe
STAGE = "grasp"  # the stage name a TIMEOUT names
# Smallest search budget GraspParams accepts (its time_budget range starts here).
MIN_SEARCH_BUDGET = 1e-3
# check_graspable first tries the wrenches of about this many candidates (a cheap LP).
QUICK_CLOSURE_CANDIDATES = 25


@dataclass
class FoundGrasp:
    """A grasp as candidate indices, with its certificate and exact checks."""

    indices: np.ndarray  # (n,) into the candidates; the last is the nth finger
    basis_quality: float
    force_closure: bool  # verified by the exact LP test (only reported grasps are)
    epsilon: float  # Ferrari-Canny L1; -1 when not computed or not force-closure
    found_after: float  # seconds since the search started (robust certificate)
    screen_epsilon: float = -1.0  # epsilon of the inscribed cone (every other edge)


@dataclass
class SearchResult:
    first: FoundGrasp | None = None
    best: FoundGrasp | None = None
    grasps: list[FoundGrasp] = field(default_factory=list)  # certified, in search order
    placements_tried: int = 0
    placements_accepted: int = 0
    nth_finger_tests: int = 0  # (placement, candidate) pairs tested, each against L bases
    certified: int = 0
    screened: int = 0  # grasps whose inscribed-cone epsilon was computed
    refined: int = 0  # grasps whose exact epsilon was computed
    verification_failures: int = 0  # certified but rejected by an exact test: must stay 0
    time_to_first_certified: float = float("nan")  # robust certificate of the first grasp
    time_to_first: float = float("nan")  # the same (a certified grasp is force-closure)
    time_to_first_verified: float = float("nan")  # ... plus its exact LP check
    test_seconds: float = 0.0  # time spent in the vectorised nth-finger tests alone
    elapsed: float = 0.0


def pairwise_far(points: np.ndarray, distance: float) -> np.ndarray:
    """(S, f, 3) -> (S,) True where every two of the f points are >= distance apart."""
    difference = points[:, :, None] - points[:, None, :]
    gaps = np.einsum("sijk,sijk->sij", difference, difference)
    off_diagonal = ~np.eye(points.shape[1], dtype=bool)
    gaps = gaps[:, off_diagonal]
    return np.all((gaps >= distance * distance) & (gaps > 0), axis=1)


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
    stop: Callable[[], bool] | None = None,
) -> SearchResult:
    """Run the paper's algorithm on `candidates` within `params.time_budget`.

    rank=False stops at the first certified grasp (no epsilon). verify=False skips the
    exact LP check of the reported grasps (their force_closure stays False). `stop` (a
    cancelled request) ends the listing at its next batch of placements.
    """
    params.validate()
    _check_fingers(params.fingers)
    start = time.perf_counter()
    result = SearchResult()
    budget = params.time_budget
    wanted = params.grasps_to_rank if rank else 1
    _collect(candidates, params, result, start, wanted,
             start + (COLLECT_SHARE * budget if rank else budget), stop)
    if rank:
        _rank(candidates, params, result, start)
    else:
        result.best = result.first
    if verify:
        _verify_reported(candidates, result, start)
    result.elapsed = time.perf_counter() - start
    return result


def _collect(candidates: ContactCandidates, params: GraspParams, result: SearchResult,
             start: float, wanted: int, deadline: float, stop: Callable[[], bool] | None = None) -> None:
    """The listing: certified grasps in search order until `wanted` or the deadline."""
    rng = np.random.default_rng(params.seed)
    fingers, edges = params.fingers, candidates.cone_edges
    combinations = sufficient.cone_combinations(edges)
    per_candidate = edges * (5 if fingers == 3 else 6)  # beta / D e elements
    batch = FIRST_BATCH
    while time.perf_counter() < deadline and len(result.grasps) < wanted and not (stop and stop()):
        placements = rng.integers(0, candidates.count, (batch, fingers - 1))
        result.placements_tried += batch
        batch = min(2 * batch, LARGEST_BATCH)
        tries = rng.integers(0, candidates.count, (placements.shape[0], params.nmax))
        far = pairwise_far(candidates.points[placements], params.min_contact_distance)
        if not far.all():
            placements, tries = placements[far], tries[far]
            if placements.shape[0] == 0:
                continue
        test_start = time.perf_counter()
        wrenches = candidates.wrenches[placements]
        find = sufficient.pair_bases if fingers == 3 else sufficient.placement_bases
        bases = find(wrenches, rng, params.bases_per_placement, params.threshold)
        accepted = bases.placement_quality > 0
        result.placements_accepted += int(accepted.sum())
        found = _test_nth_fingers(candidates, params, placements, tries, bases, accepted,
                                  combinations, per_candidate, result, deadline, stop)
        now = time.perf_counter()
        result.test_seconds += now - test_start
        for indices, quality in found[: wanted - len(result.grasps)]:
            result.certified += 1
            grasp = FoundGrasp(indices, quality, False, -1.0, now - start)
            result.grasps.append(grasp)
            if result.first is None:
                result.first = grasp
                result.time_to_first = result.time_to_first_certified = grasp.found_after


def _rank(candidates: ContactCandidates, params: GraspParams, result: SearchResult,
          start: float) -> None:
    """Screen the certified grasps by the inscribed cone's epsilon, refine the best ones,
    each refinement only if the time it is expected to take fits in the budget."""
    budget = params.time_budget
    edges = candidates.cone_edges
    stride = 2 if edges >= 6 else 1  # every other edge still leaves a cone of >= 3 edges
    screening = time.perf_counter()
    for grasp in result.grasps:
        if result.screened and time.perf_counter() - start > SCREEN_SHARE * budget:
            break
        wrenches = candidates.wrenches[grasp.indices][:, ::stride].reshape(-1, 6)
        grasp.screen_epsilon = ferrari_canny_epsilon(wrenches)
        result.screened += 1
    screened = result.grasps[: result.screened]
    if not screened:
        return
    # qhull's cost grows faster than its point count: the full cone costs a few screenings.
    expected = REFINE_OVER_SCREEN * (time.perf_counter() - screening) / len(screened)
    order = sorted(range(len(screened)), key=lambda k: -screened[k].screen_epsilon)
    for k in order[: params.grasps_to_refine]:
        if time.perf_counter() - start + expected > budget:
            break
        grasp = screened[k]
        refining = time.perf_counter()
        grasp.epsilon = ferrari_canny_epsilon(candidates.wrenches[grasp.indices].reshape(-1, 6))
        expected = time.perf_counter() - refining
        result.refined += 1
        if grasp.epsilon <= 0:  # qhull must agree with the certificate
            result.verification_failures += 1
        elif result.best is None or grasp.epsilon > result.best.epsilon:
            result.best = grasp
    if not result.refined and screened[order[0]].screen_epsilon > 0:
        # No time for the full cone: the best screened grasp, with the inscribed (half-edge)
        # cone's epsilon, a lower bound of its own.
        best = screened[order[0]]
        best.epsilon = best.screen_epsilon
        result.best = best


def _verify_reported(candidates: ContactCandidates, result: SearchResult, start: float
                     ) -> None:
    """Exact LP check of the first and best grasps; a failing best is replaced."""

    def exact(grasp: FoundGrasp) -> bool:
        return lp_force_closure(candidates.wrenches[grasp.indices].reshape(-1, 6))

    first = result.first
    if first is not None:
        first.force_closure = exact(first)
        if first.force_closure:
            result.time_to_first_verified = time.perf_counter() - start
        else:
            result.verification_failures += 1
    if result.best is None:
        return
    ranked = [result.best]
    if result.refined:  # stable: ties keep search order, as in _rank
        ranked = sorted((g for g in result.grasps if g.epsilon > 0), key=lambda g: -g.epsilon)
    result.best = None
    for grasp in ranked:
        if grasp is not first:
            grasp.force_closure = exact(grasp)
            if not grasp.force_closure:
                result.verification_failures += 1
        if grasp.force_closure:
            result.best = grasp
            break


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
    stop: Callable[[], bool] | None = None,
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
    # A try closer than min_contact_distance to a placed finger is not a valid contact.
    points = candidates.points
    difference = points[tries][:, :, None] - points[placements][:, None]
    gaps = np.einsum("swfk,swfk->swf", difference, difference)
    distance = params.min_contact_distance
    valid = ((gaps >= distance * distance) & (gaps > 0)).all(axis=2)  # (S, nmax)
    for begin in range(0, rows.size, chunk):
        if begin and (time.perf_counter() > deadline or (stop is not None and stop())):
            break
        block = rows[begin : begin + chunk]
        open_rows = block
        window_start, window = 0, FIRST_TRY_WINDOW
        while open_rows.size and window_start < params.nmax:
            window_end = min(window_start + window, params.nmax)
            window_tries = tries[open_rows, window_start:window_end]
            hit, quality = _test_window(candidates, params.fingers, bases, open_rows,
                                        window_tries, combinations)
            hit &= valid[open_rows, window_start:window_end]
            result.nth_finger_tests += int(hit.size)
            solved = hit.any(axis=1)
            if solved.any():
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
    fingers: int,
    bases: sufficient.PlacementBases | sufficient.PairBases,
    rows: np.ndarray,
    window_tries: np.ndarray,
    combinations: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """hit (s, w) and basis quality (s, w) of the tries (s, w) for placements `rows`."""
    trial_wrenches = candidates.wrenches[window_tries]  # (s, w, m, 6)
    whole = rows.size == bases.quality.shape[0]  # no copies of the bases then
    if fingers == 3:
        subset = bases if whole else sufficient.PairBases(
            bases.rows[rows], bases.dual[rows], bases.normal[rows], bases.quality[rows]
        )
        hit, _, quality = sufficient.certify_third_finger(subset, trial_wrenches)
        return hit, quality
    subset = bases if whole else sufficient.PlacementBases(bases.inverse_t[rows],
                                                           bases.quality[rows])
    hit, which = sufficient.certify_candidates(subset, trial_wrenches, combinations)
    quality = subset.quality[np.arange(rows.size)[:, None], np.maximum(which, 0)]
    return hit, quality


def plan_grasp(
    segmented: SegmentedObject, params: GraspParams = DEFAULT_PARAMS,
    deadline: Deadline | None = None,
) -> Grasp:
    """The best (by epsilon) verified force-closure grasp on `segmented.handle_part`.

    Raises GbcError: NO_HANDLE (no handle chosen), INVALID_INPUT (empty or unknown part),
    INVALID_PARAMETER (fingers, mu, cone edges out of range), DEGENERATE_GEOMETRY (the
    part cannot hold n separated contacts, or no set of its contacts is force-closure at
    all), NO_FORCE_CLOSURE (none found within params.time_budget), TIMEOUT (stage "grasp":
    `deadline` passed before the search, or cut it short with nothing found).
    """
    grasp, _ = plan_grasp_with_result(segmented, params, deadline)
    return grasp


def plan_grasp_with_result(
    segmented: SegmentedObject, params: GraspParams = DEFAULT_PARAMS,
    deadline: Deadline | None = None,
) -> tuple[Grasp, SearchResult]:
    """`plan_grasp`, also returning the search's first/best grasps, counts and timings."""
    params.validate()
    _check_fingers(params.fingers)
    deadline = as_deadline(deadline)
    deadline.check(STAGE)
    part, candidates = graspable_part(segmented, params, deadline)
    deadline.check(STAGE)
    budget = deadline.capped(params.time_budget)
    if budget < MIN_SEARCH_BUDGET:
        raise _timeout(deadline, "before the grasp search")
    cut_short = budget < params.time_budget
    search_params = dataclasses.replace(params, time_budget=budget) if cut_short else params
    result = search_grasps(candidates, search_params, stop=lambda: deadline.cancelled)
    if deadline.cancelled:  # no grasp from a search the caller stopped
        raise GbcError(ErrorCode.CANCELED, f"{STAGE}: cancelled", stage=STAGE)
    if result.best is None:
        if cut_short:
            raise _timeout(
                deadline,
                f"with no force-closure grasp found on part {part} in the {budget:.3g} s left "
                f"({result.placements_tried} placements, {result.nth_finger_tests} nth-finger "
                "tests)",
            )
        raise GbcError(
            ErrorCode.NO_FORCE_CLOSURE,
            f"no {params.fingers}-finger force-closure grasp with mu = "
            f"{params.friction_coefficient} found on part {part} within "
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
        handle_part=part,
        object_id=segmented.object_id,
    )
    return grasp, result


def _timeout(deadline: Deadline, when: str) -> GbcError:
    return GbcError(
        ErrorCode.TIMEOUT, f"{STAGE}: time budget of {deadline.budget:.3g} s used up {when}",
        stage=STAGE,
    )


def fallback_note(segmented: SegmentedObject, grasp: Grasp) -> str:
    """What to tell the caller when the grasp is not on the chosen handle ('' when it is)."""
    if grasp.handle_part == segmented.handle_part:
        return ""
    return (f"handle part {segmented.handle_part} cannot carry the grasp; grasped part "
            f"{grasp.handle_part}, the next by handle score")


def part_order(segmented: SegmentedObject, params: GraspParams) -> list[int]:
    """The parts to try: the handle, then (params.fallback_to_next_part) the others by
    handle score. NO_HANDLE / an empty handle raise first."""
    handle_faces(segmented)
    order = [segmented.handle_part]
    if params.fallback_to_next_part:
        others = [p for p in segmented.parts if p.label != segmented.handle_part]
        others.sort(key=lambda p: -p.handle_score if np.isfinite(p.handle_score) else np.inf)
        order += [p.label for p in others]
    return order


def graspable_part(
    segmented: SegmentedObject, params: GraspParams = DEFAULT_PARAMS,
    deadline: Deadline | None = None,
) -> tuple[int, ContactCandidates]:
    """The part to grasp and its contact candidates: the handle, or, when it provably
    cannot carry the grasp and params.fallback_to_next_part, the next part by handle score
    that can (a classifier's near-tie on a noisy scan should not cost the robot its grasp).

    Raises the handle's own DEGENERATE_GEOMETRY error when no part qualifies, TIMEOUT when
    `deadline` passes while looking (checked before every part).
    """
    deadline = as_deadline(deadline)
    handle_error = None
    for label in part_order(segmented, params):
        deadline.check(STAGE)
        faces = segmented.part_faces(label)
        try:
            candidates = sample_candidates(
                segmented.mesh, faces, params.candidate_count, params.friction_coefficient,
                params.cone_edges, params.seed,
            )
            check_graspable(candidates, params)
        except GbcError as error:
            # Only a proof that the handle cannot carry a grasp lets another part stand in,
            # and the handle's own failure is the one reported.
            if label == segmented.handle_part and error.code != ErrorCode.DEGENERATE_GEOMETRY:
                raise
            handle_error = handle_error or error
            continue
        return label, candidates
    raise handle_error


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
    # A subset's force closure proves the whole set's: a small one usually settles it,
    # and only when it does not is the LP over the whole subsample solved.
    quick = max(step, candidates.count // QUICK_CLOSURE_CANDIDATES)
    if lp_force_closure(candidates.wrenches[::quick].reshape(-1, 6)):
        return
    if not lp_force_closure(candidates.wrenches[::step].reshape(-1, 6)):
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY,
            f"the handle part is too flat or one-sided: even all its contacts together are "
            f"not force-closure with mu = {params.friction_coefficient}",
        )
