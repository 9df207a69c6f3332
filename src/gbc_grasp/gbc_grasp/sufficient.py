"""The paper's sufficient condition for n-finger force closure (section 6.2-6.3), vectorised.

Proposition 6: let B = [b1..b6] be a basis of R^6 made of primitive wrenches of the
n-1 first fingers. If some wrench gamma in the nth finger's (linearised) friction cone has
beta = B^-1 gamma < 0 strictly, then {b1..b6, gamma} positively span R^6 and the grasp is
force-closure. Any non-negative combination of the nth cone's edges is such a gamma; we
test the m edges, the m(m-1)/2 sums of two edges and the sum of all edges (the pure normal
force), which is cheap because beta is linear in gamma. This is a sound subset of the exact
question "does the cone {B^-1 G lambda, lambda >= 0} meet the open negative orthant".

Eq. 7 rates a basis by Q = |det B| / h_max^6 (h_max the longest wrench of the basis); Q is
in [0, 1] by Hadamard's inequality, 1 for orthogonal wrenches of equal length. A
placement of n-1 fingers is kept when its best basis reaches the threshold.

n = 3: two contacts' wrenches have rank 5 only (all their lines meet the line through
the two points), so proposition 5 needs all three contacts. The basis is then 5 wrenches
P of the two first fingers plus one wrench y of the third finger's cone, and the test
vectors are the other wrenches of that cone (see `certify_third_finger`, which reduces
this to one 5-D test per crossing edge pair without any 6x6 solve, then re-checks each
hit with the robust 6-D certificate on the basis [P, y]). Placements of the two first
fingers are gated by the 5-D analogue of eq. 7, vol5(P) / h_max^5.

(A basis vector or gamma that is a non-negative combination of primitive wrenches rather
than one of them is just as sound: the primitive wrenches' positive span contains every
vector of the certificate, hence their positive span R^6.) Both tests first drop candidates by a
necessary condition that is exact for the whole cone: every coordinate of beta must be
negative for at least one edge, since beta of a combination is the combination of betas.

Robust certificate (why a certified grasp IS force-closure in floating point, so the
search needs no LP per grasp). Let R be a basis (rows = wrenches, B = R^T), X its computed
inverse (beta as a row is w R^-1, computed as fl(w X)), u = 2^-53, g_k = k u / (1 - k u).

1. Basis gate, a posteriori: eta = ||fl(R X) - I||_F + 2 g_7 ||X||_F ||R||_F. The second
   term bounds the rounding of the computed residual, so ||R X - I||_2 <= eta exactly.
   Bases with eta > ETA_MAX = BETA_TOLERANCE / 10 are never used (this also rejects
   ill-conditioned ones: eta >= g_7 cond_F(R)).
2. For a test vector gamma = sum_k c_k e_k (c_k in {0, 1}, e_k edge wrenches), the exact
   beta_k = e_k R^-1 and the computed b_k = fl(e_k X) differ by
   e_k X - beta_k = beta_k (R X - I) plus rounding <= g_6 |e_k| ||X||_F, and
   |e_k| <= ||R||_F |beta_k|, so |b_k - beta_k|_2 <= eta |beta_k|_2, hence
   |b_k - beta_k|_inf <= sqrt(6) eta / (1 - eta) |b_k|_inf. Summing the combination adds
   at most g_m M, where M = sum_k c_k |b_k|_inf (NOT the magnitude of the sum, which may
   cancel). So max_i sum_k c_k b_k,i < -BETA_TOLERANCE M implies every exact coordinate
   of beta(gamma) is < -(BETA_TOLERANCE - sqrt(6) eta / (1 - eta) - g_m) M < 0, as
   eta <= BETA_TOLERANCE / 10 and g_m << BETA_TOLERANCE. R X - I of norm < 1 also proves
   R invertible.
So a grasp passing the gate and the margin is force-closure by Prop. 6 with the exact
beta; the planner still checks the grasp it reports with the exact LP and qhull tests.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

BETA_TOLERANCE = 1e-7
ETA_MAX = BETA_TOLERANCE / 10  # basis gate: a posteriori inverse residual bound
QUALITY_FLOOR = 1e-12
TINY = np.finfo(np.float64).tiny
UNIT_ROUNDOFF = 2.0**-53
# Elements of one beta block (placements x candidates x combinations x 6) to bound memory.
BLOCK_ELEMENTS = 1_500_000
PAIR_ITEMS = 8192  # n = 3 items whose m x m crossing pairs are formed at once
_EYE6 = np.eye(6)
_EYE6.flags.writeable = False


def rounding_gamma(k: int) -> float:
    """g_k = k u / (1 - k u): the classic bound on the relative rounding of a k-term sum."""
    return k * UNIT_ROUNDOFF / (1.0 - k * UNIT_ROUNDOFF)


RESIDUAL_ROUNDING = 2.0 * rounding_gamma(7)


@functools.lru_cache(maxsize=16)
def cone_combinations(edges: int) -> np.ndarray:
    """0/1 weights (C, m): each edge, each sum of two edges, the sum of all edges.

    Cached (read-only): building it costs more than testing a placement's candidates.
    """
    first, second = np.triu_indices(edges, k=1)
    pairs = np.zeros((first.size, edges))
    pairs[np.arange(first.size), first] = 1.0
    pairs[np.arange(first.size), second] = 1.0
    weights = np.vstack([np.eye(edges), pairs, np.ones((1, edges))])
    weights.flags.writeable = False
    return weights


def basis_quality(bases: np.ndarray) -> np.ndarray:
    """Eq. 7 per basis: |det| / h_max^6 for (..., 6, 6) bases whose rows are wrenches."""
    squared = np.einsum("...ij,...ij->...i", bases, bases).max(axis=-1)
    # det <= h_max^6 (Hadamard), so the floor only turns 0 / 0 into 0.
    return np.abs(np.linalg.det(bases)) / np.maximum(squared**3, TINY)


def inverse_residual_bound(rows: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    """eta of the basis gate (module doc, 1.) for (..., 6, 6) rows R and computed X ~ R^-1.

    NaN (from a non-finite input) compares False with ETA_MAX, so such bases are unusable.
    """
    residual = np.matmul(rows, inverse) - _EYE6
    squares = np.einsum("...ij,...ij->...", residual, residual)
    size = np.einsum("...ij,...ij->...", inverse, inverse) * np.einsum(
        "...ij,...ij->...", rows, rows)
    return np.sqrt(squares) + RESIDUAL_ROUNDING * np.sqrt(size)


def safe_inverse(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of (..., 6, 6) rows and a usable mask (gate eta <= ETA_MAX).

    Singular matrices (LAPACK refuses) are replaced by the identity and marked unusable.
    """
    try:
        inverse = np.linalg.inv(rows)
    except np.linalg.LinAlgError:
        singular = np.abs(np.linalg.det(rows)) == 0
        inverse = np.linalg.inv(np.where(singular[..., None, None], _EYE6, rows))
        return inverse, (inverse_residual_bound(rows, inverse) <= ETA_MAX) & ~singular
    return inverse, inverse_residual_bound(rows, inverse) <= ETA_MAX


def robust_single_certificate(rows: np.ndarray, tests: np.ndarray) -> np.ndarray:
    """(N, 6, 6) bases R (rows = wrenches) and (N, 6) test wrenches -> (N,) certified.

    The one-vector case of the module doc's certificate: the gate on R and
    max(beta) < -BETA_TOLERANCE |beta|_inf for beta = fl(gamma X).
    """
    inverse, usable = safe_inverse(rows)
    beta = np.einsum("ni,nij->nj", tests, inverse)
    return usable & (beta.max(axis=1) < -BETA_TOLERANCE * np.abs(beta).max(axis=1))


def random_subsets(rng: np.random.Generator, shape: tuple[int, ...], pool: int, size: int
                   ) -> np.ndarray:
    """Distinct indices: (*shape, size) random `size`-subsets of range(pool)."""
    return np.argsort(rng.random((*shape, pool)), axis=-1)[..., :size]


def _best_subsets(flat: np.ndarray, subsets: np.ndarray, quality: np.ndarray, keep: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The `keep` best subsets by quality (best first): rows (S, keep, r, 6) and quality."""
    order = np.argsort(-quality, axis=1, kind="stable")[:, :keep]
    rows_index = np.arange(flat.shape[0])[:, None]
    chosen = subsets[rows_index, order]  # (S, keep, r)
    return flat[rows_index[..., None], chosen], quality[rows_index, order]


def coordinate_major(candidate_wrenches: np.ndarray) -> np.ndarray:
    """(S, K, m, 6) -> (S, 1, 6, m*K): coordinates and edges leading, candidates last.

    numpy reduces short trailing axes slowly; with this layout every reduction of the
    tests runs over a leading axis with the K candidates contiguous inside.
    """
    count, candidates, edges, _ = candidate_wrenches.shape
    return candidate_wrenches.transpose(0, 3, 2, 1).reshape(count, 1, 6, edges * candidates)


@dataclass
class PlacementBases:
    """Bases of S placements of n-1 >= 3 fingers: L per placement, best first."""

    inverse_t: np.ndarray  # (S, L, 6, 6) X^T, X ~ R^-1 of the row bases: beta = X^T w
    quality: np.ndarray  # (S, L) Q of eq. 7; 0 marks an unusable basis

    @property
    def placement_quality(self) -> np.ndarray:
        return self.quality.max(axis=1)


def placement_bases(
    wrenches: np.ndarray, rng: np.random.Generator, keep: int, threshold: float
) -> PlacementBases:
    """Find Basis + quality for S placements: wrenches (S, f, m, 6), f >= 3 fingers.

    Draws 4 * keep random 6-subsets of the f*m primitive wrenches, keeps the `keep` best by
    Q; bases under max(threshold, QUALITY_FLOOR) or failing the robust gate (eta, module
    doc) get quality 0 and are not used.
    """
    count, fingers, edges, _ = wrenches.shape
    flat = wrenches.reshape(count, fingers * edges, 6)
    subsets = random_subsets(rng, (count, 4 * keep), fingers * edges, 6)
    all_rows = flat[np.arange(count)[:, None, None], subsets]  # (S, D, 6, 6)
    rows, quality = _best_subsets(flat, subsets, basis_quality(all_rows), keep)
    usable = quality >= max(threshold, QUALITY_FLOOR)
    rows = np.where(usable[..., None, None], rows, _EYE6)
    inverse, well_conditioned = safe_inverse(rows)
    usable &= well_conditioned
    return PlacementBases(inverse_t=np.ascontiguousarray(np.swapaxes(inverse, -1, -2)),
                          quality=np.where(usable, quality, 0.0))


def certify_candidates(
    bases: PlacementBases, candidate_wrenches: np.ndarray, combinations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Test K nth-finger candidates per placement: (S, K, m, 6) -> accepted (S, K), basis (S, K).

    `basis` is the index of the first (best) basis that certifies the candidate, -1 if none.
    Pre-filter, exact for the whole cone: a non-negative combination can only have
    beta_i < 0 if some edge has beta_i < 0, so (basis, candidate) items failing that for
    any i are dropped before the combinations are formed. The margin is the robust one
    (module doc, 2.): max_i sum_k c_k b_k,i < -BETA_TOLERANCE * sum_k c_k |b_k|_inf,
    relative to the terms and not to the sum, so it stays sound when the sum cancels.
    """
    count, candidates, edges, _ = candidate_wrenches.shape
    keep = bases.quality.shape[1]
    beta = np.matmul(bases.inverse_t, coordinate_major(candidate_wrenches)).reshape(
        count, keep, 6, edges, candidates
    )  # beta rows w X, coordinates and edges leading
    possible = (beta < 0).any(axis=3).all(axis=2) & (bases.quality > 0)[:, :, None]
    hit = np.zeros((count, keep, candidates), dtype=bool)
    found_s, found_l, found_k = np.nonzero(possible)
    if found_s.size:
        items = beta[found_s, found_l, :, :, found_k]  # (N, 6, m)
        weights = combinations.T
        combined = np.matmul(items, weights).max(axis=1)  # (N, C)
        scale = np.abs(items).max(axis=1) @ weights  # (N, C)
        hit[found_s, found_l, found_k] = (combined < -BETA_TOLERANCE * scale).any(axis=1)
    # The first (best) basis that certifies each candidate.
    certified_by = np.where(hit.any(axis=1), np.argmax(hit, axis=1), -1)
    return certified_by >= 0, certified_by


@dataclass
class PairBases:
    """Bases of S placements of 2 fingers (n = 3): L 5-subsets of their 2m wrenches each."""

    rows: np.ndarray  # (S, L, 5, 6) the 5 pair wrenches
    dual: np.ndarray  # (S, L, 5, 6) D with D rows^T = I and D normal = 0
    normal: np.ndarray  # (S, L, 6) unit normal of the 5-D span
    quality: np.ndarray  # (S, L) vol5 / h_max^5; 0 marks an unusable basis

    @property
    def placement_quality(self) -> np.ndarray:
        return self.quality.max(axis=1)


def pair_bases(
    wrenches: np.ndarray, rng: np.random.Generator, keep: int, threshold: float
) -> PairBases:
    """Find Basis for S placements of two fingers: wrenches (S, 2, m, 6)."""
    count, fingers, edges, _ = wrenches.shape
    flat = wrenches.reshape(count, fingers * edges, 6)
    subsets = random_subsets(rng, (count, 4 * keep), fingers * edges, 5)
    all_rows = flat[np.arange(count)[:, None, None], subsets]  # (S, D, 5, 6)
    gram = np.matmul(all_rows, np.swapaxes(all_rows, -1, -2))
    squared = np.einsum("...ij,...ij->...i", all_rows, all_rows).max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        quality = np.sqrt(np.clip(np.linalg.det(gram), 0.0, None)) / squared**2.5
    quality = np.nan_to_num(quality, nan=0.0, posinf=0.0)
    rows, quality = _best_subsets(flat, subsets, quality, keep)
    usable = quality >= max(threshold, QUALITY_FLOOR)
    safe_rows = np.where(usable[..., None, None], rows, np.eye(5, 6))
    safe_gram = np.matmul(safe_rows, np.swapaxes(safe_rows, -1, -2))
    dual = np.linalg.solve(safe_gram, safe_rows)
    normal = np.linalg.svd(safe_rows)[2][..., 5, :]
    return PairBases(rows=safe_rows, dual=dual, normal=normal,
                     quality=np.where(usable, quality, 0.0))


def certify_third_finger(
    bases: PairBases, candidate_wrenches: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n = 3: candidates (S, K, m, 6) -> accepted (S, K), basis index (S, K), Q6 (S, K).

    With the basis [P, y] (P the 5 pair wrenches, y = e_j in the third finger's cone with
    v.y < 0) and a test wrench x = e_i of that cone with v.x > 0, beta = B^-1 x < 0 is,
    after scaling x and y to v.x = -v.y = 1, the same as D z < 0 for z = x + y: the third
    cone must hold a wrench z in span(P) that is a strictly negative combination of the
    pair's 5 wrenches. We screen every crossing z_ij = |v.e_j| e_i + (v.e_i) e_j
    (v.e_i > 0 > v.e_j) in 5-D; the first passing (basis, i, j) of a candidate is then
    re-checked with the robust 6-D certificate on R = [P; e_j], gamma = e_i
    (`robust_single_certificate`), and only that makes it certified. Q6 is eq. 7 of the
    best 6-D basis [P, e] over the candidate's edges e.
    """
    count, candidates, edges, _ = candidate_wrenches.shape
    keep = bases.quality.shape[1]
    row_length = np.sqrt(np.einsum("slij,slij->sli", bases.rows, bases.rows).max(axis=-1))
    columns = coordinate_major(candidate_wrenches)  # (S, 1, 6, m*K)
    edge_length = np.sqrt((columns * columns).sum(axis=2)).reshape(count, 1, edges, candidates)
    # All L bases at once: v.e (S, L, m, K) and D e (S, L, 5, m, K).
    along = np.matmul(bases.normal[:, :, None, :], columns).reshape(count, keep, edges,
                                                                      candidates)
    inside = np.matmul(bases.dual, columns).reshape(count, keep, 5, edges, candidates)
    scale = 1e-9 * edge_length
    positive, negative = along > scale, along < -scale
    # Necessary for the whole cone: edges on both sides of span(P), and for each of the
    # 5 coordinates some edge with D e < 0 there (D z is a non-negative combination).
    possible = ((bases.quality > 0)[:, :, None] & positive.any(axis=2) & negative.any(axis=2)
                & (inside.min(axis=3) < 0).all(axis=2))  # (S, L, K)
    certified_by = np.full((count, candidates), -1)
    found_s, found_l, found_k = np.nonzero(possible)
    if found_s.size:
        side = along[found_s, found_l, :, found_k]  # (N, m)
        dual = inside[found_s, found_l, :, :, found_k]  # (N, 5, m)
        passing = (positive[found_s, found_l, :, found_k][:, :, None]
                   & negative[found_s, found_l, :, found_k][:, None, :])  # (N, i, j)
        for begin in range(0, found_s.size, PAIR_ITEMS):  # bounded memory
            part = slice(begin, begin + PAIR_ITEMS)
            # z_ij for i positive, j negative: D z = |v.e_j| D e_i + (v.e_i) D e_j.
            dz = (np.abs(side[part])[:, None, None, :] * dual[part, :, :, None]
                  + side[part, None, :, None] * dual[part, :, None, :])  # (n, 5, i, j)
            passing[part] &= dz.max(axis=1) < 0
        screened = np.zeros((count, keep, candidates), dtype=bool)
        item_of = np.zeros((count, keep, candidates), dtype=np.intp)
        screened[found_s, found_l, found_k] = passing.any(axis=(1, 2))
        item_of[found_s, found_l, found_k] = np.arange(found_s.size)
        placement, candidate = np.nonzero(screened.any(axis=1))
        if placement.size:
            basis = np.argmax(screened[placement, :, candidate], axis=1)
            chosen = item_of[placement, basis, candidate]
            pair = np.argmax(passing[chosen].reshape(-1, edges * edges), axis=1)
            edge_i, edge_j = np.divmod(pair, edges)
            cone = candidate_wrenches[placement, candidate]  # (N, m, 6)
            item = np.arange(placement.size)
            rows = np.concatenate([bases.rows[placement, basis], cone[item, edge_j][:, None]],
                                  axis=1)
            robust = robust_single_certificate(rows, cone[item, edge_i])
            certified_by[placement[robust], candidate[robust]] = basis[robust]
    # Q6 of eq. 7 for [P, e]: |det| = vol5 |v.e|, h_max over the 6 wrenches.
    vol5 = bases.quality * row_length**5  # (S, L)
    h6 = np.maximum(row_length[:, :, None, None], edge_length)
    q6 = (vol5[:, :, None, None] * np.abs(along) / h6**6).max(axis=2)  # (S, L, K)
    chosen = np.maximum(certified_by, 0)
    certified_quality = q6[np.arange(count)[:, None], chosen, np.arange(candidates)]
    certified_quality = np.where(certified_by >= 0, certified_quality, 0.0)
    return certified_by >= 0, certified_by, certified_quality
