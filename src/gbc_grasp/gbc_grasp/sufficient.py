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
this to one 5-D test per crossing edge pair without any 6x6 solve). Placements of the two
first fingers are gated by the 5-D analogue of eq. 7, vol5(P) / h_max^5.

(A basis vector or gamma that is a non-negative combination of primitive wrenches rather
than one of them is just as sound: the primitive wrenches' positive span contains every
vector of the certificate, hence their positive span R^6.) Both tests first drop candidates by a
necessary condition that is exact for the whole cone: every coordinate of beta must be
negative for at least one edge, since beta of a combination is the combination of betas.

Numerical soundness: a test vector counts only if max(beta) < -BETA_TOLERANCE max|beta|,
and bases below QUALITY_FLOOR are never used; the planner still verifies every grasp it
reports with the LP test.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

BETA_TOLERANCE = 1e-7
QUALITY_FLOOR = 1e-12
# Elements of one beta block (placements x candidates x combinations x 6) to bound memory.
BLOCK_ELEMENTS = 1_500_000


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
    lengths = np.linalg.norm(bases, axis=-1).max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        quality = np.abs(np.linalg.det(bases)) / lengths**6
    return np.nan_to_num(quality, nan=0.0, posinf=0.0)


def random_subsets(rng: np.random.Generator, shape: tuple[int, ...], pool: int, size: int
                   ) -> np.ndarray:
    """Distinct indices: (*shape, size) random `size`-subsets of range(pool)."""
    return np.argsort(rng.random((*shape, pool)), axis=-1)[..., :size]


def negative_rows(beta: np.ndarray) -> np.ndarray:
    """True where every coefficient of the last axis is strictly (relatively) negative."""
    largest = beta.max(axis=-1)
    result = largest < 0
    if result.any():  # the relative margin only where it can matter (rare)
        result[result] = largest[result] < -BETA_TOLERANCE * np.abs(beta[result]).max(axis=-1)
    return result


@dataclass
class PlacementBases:
    """Bases of S placements of n-1 >= 3 fingers: L per placement, best first."""

    inverse: np.ndarray  # (S, L, 6, 6) B^-1 acting on column wrenches
    quality: np.ndarray  # (S, L) Q of eq. 7; 0 marks an unusable basis

    @property
    def placement_quality(self) -> np.ndarray:
        return self.quality.max(axis=1)


def placement_bases(
    wrenches: np.ndarray, rng: np.random.Generator, keep: int, threshold: float
) -> PlacementBases:
    """Find Basis + quality for S placements: wrenches (S, f, m, 6), f >= 3 fingers.

    Draws 4 * keep random 6-subsets of the f*m primitive wrenches, keeps the `keep` best by
    Q; bases under max(threshold, QUALITY_FLOOR) get quality 0 and are not used.
    """
    count, fingers, edges, _ = wrenches.shape
    flat = wrenches.reshape(count, fingers * edges, 6)
    subsets = random_subsets(rng, (count, 4 * keep), fingers * edges, 6)
    bases = np.take_along_axis(flat[:, None], subsets[..., None], axis=2)  # (S, D, 6, 6)
    quality = basis_quality(bases)
    order = np.argsort(-quality, axis=1)[:, :keep]
    quality = np.take_along_axis(quality, order, axis=1)
    bases = np.take_along_axis(bases, order[..., None, None], axis=1)
    usable = quality >= max(threshold, QUALITY_FLOOR)
    bases = np.where(usable[..., None, None], bases, np.eye(6))
    # Rows are wrenches, so B (columns = wrenches) is bases^T and B^-1 = inv(bases^T).
    inverse = np.linalg.inv(np.swapaxes(bases, -1, -2))
    return PlacementBases(inverse=inverse, quality=np.where(usable, quality, 0.0))


def certify_edge_betas(edge_beta: np.ndarray, combinations: np.ndarray) -> np.ndarray:
    """(N, m, 6) beta of each cone edge -> (N,) True where some combination is all negative.

    Pre-filter, exact for the whole cone: a non-negative combination can only have
    beta_i < 0 if some edge has beta_i < 0, so items failing that for any i are dropped
    before the combinations are formed.
    """
    accepted = np.zeros(edge_beta.shape[0], dtype=bool)
    possible = np.flatnonzero((edge_beta.min(axis=1) < 0).all(axis=1))
    if possible.size:
        combined = np.matmul(combinations, edge_beta[possible])  # (n, C, 6)
        accepted[possible] = negative_rows(combined).any(axis=1)
    return accepted


def certify_candidates(
    bases: PlacementBases, candidate_wrenches: np.ndarray, combinations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Test K nth-finger candidates per placement: (S, K, m, 6) -> accepted (S, K), basis (S, K).

    `basis` is the index of the first (best) basis that certifies the candidate, -1 if none.
    """
    count, candidates, edges, _ = candidate_wrenches.shape
    keep = bases.quality.shape[1]
    flat = candidate_wrenches.reshape(count, 1, candidates * edges, 6)
    # beta = B^-1 w for every edge and basis at once, as rows: w^T B^-T.  (S, L, K*m, 6)
    beta = np.matmul(flat, np.swapaxes(bases.inverse, -1, -2))
    hit = certify_edge_betas(beta.reshape(-1, edges, 6), combinations)
    hit = hit.reshape(count, keep, candidates) & (bases.quality > 0)[:, :, None]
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
    rows = np.take_along_axis(flat[:, None], subsets[..., None], axis=2)  # (S, D, 5, 6)
    gram = np.matmul(rows, np.swapaxes(rows, -1, -2))
    lengths = np.linalg.norm(rows, axis=-1).max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        quality = np.sqrt(np.clip(np.linalg.det(gram), 0.0, None)) / lengths**5
    quality = np.nan_to_num(quality, nan=0.0, posinf=0.0)
    order = np.argsort(-quality, axis=1)[:, :keep]
    quality = np.take_along_axis(quality, order, axis=1)
    rows = np.take_along_axis(rows, order[..., None, None], axis=1)
    gram = np.take_along_axis(gram, order[..., None, None], axis=1)
    usable = quality >= max(threshold, QUALITY_FLOOR)
    safe_rows = np.where(usable[..., None, None], rows, np.eye(5, 6))
    safe_gram = np.where(usable[..., None, None], gram, np.eye(5))
    dual = np.linalg.solve(safe_gram, safe_rows)
    normal = np.linalg.svd(safe_rows)[2][..., 5, :]
    return PairBases(rows=safe_rows, dual=dual, normal=normal,
                     quality=np.where(usable, quality, 0.0))


def certify_third_finger(
    bases: PairBases, candidate_wrenches: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n = 3: candidates (S, K, m, 6) -> accepted (S, K), basis index (S, K), Q6 (S, K).

    With the basis [P, y] (P the 5 pair wrenches, y in the third finger's cone with
    v.y < 0) and a test wrench x of that cone with v.x > 0, beta = B^-1 x < 0 is, after
    scaling x and y to v.x = -v.y = 1, the same as D z < 0 for z = x + y: the third cone
    must hold a wrench z in span(P) that is a strictly negative combination of the pair's
    5 wrenches. Such z lie on the cone's 2-faces that cross the hyperplane v.z = 0; we
    test every crossing z_ij = |v.e_j| e_i + (v.e_i) e_j (v.e_i > 0 > v.e_j) and the sum
    of all of them. Q6 is eq. 7 of the best 6-D basis [P, e] over the candidate's edges e.
    """
    count, candidates, edges, _ = candidate_wrenches.shape
    keep = bases.quality.shape[1]
    row_length = np.linalg.norm(bases.rows, axis=-1).max(axis=-1)  # (S, L)
    edge_length = np.linalg.norm(candidate_wrenches, axis=-1)  # (S, K, m)
    flat = candidate_wrenches.reshape(count, 1, candidates * edges, 6)
    # All L bases at once: v.e (S, L, K, m) and D e (S, L, K, m, 5).
    along = np.matmul(flat, bases.normal[..., None])[..., 0].reshape(count, keep, candidates, edges)
    inside = np.matmul(flat, np.swapaxes(bases.dual, -1, -2)).reshape(
        count, keep, candidates, edges, 5
    )
    items = count * keep * candidates
    along_items, inside_items = along.reshape(items, edges), inside.reshape(items, edges, 5)
    scale = 1e-9 * np.broadcast_to(edge_length[:, None], along.shape).reshape(items, edges)
    positive, negative = along_items > scale, along_items < -scale
    # Necessary for the whole cone: edges on both sides of span(P), and for each of the
    # 5 coordinates some edge with D e < 0 there (D z is a non-negative combination).
    usable = np.broadcast_to((bases.quality > 0)[:, :, None], (count, keep, candidates))
    possible = np.flatnonzero(
        usable.reshape(items)
        & positive.any(axis=1)
        & negative.any(axis=1)
        & (inside_items.min(axis=1) < 0).all(axis=1)
    )
    hit = np.zeros(items, dtype=bool)
    if possible.size:
        s_along, s_inside = along_items[possible], inside_items[possible]
        crossing = positive[possible][:, :, None] & negative[possible][:, None, :]
        # z_ij for i positive, j negative: D z = |v.e_j| D e_i + (v.e_i) D e_j.
        dz = (
            np.abs(s_along)[:, None, :, None] * s_inside[:, :, None, :]
            + s_along[:, :, None, None] * s_inside[:, None, :, :]
        )  # (n, i, j, 5)
        dz = np.where(crossing[..., None], dz, 0.0)
        total = dz.sum(axis=(1, 2))
        hit[possible] = (negative_rows(dz) & crossing).any(axis=(1, 2)) | negative_rows(total)
    hit = hit.reshape(count, keep, candidates)
    certified_by = np.where(hit.any(axis=1), np.argmax(hit, axis=1), -1)  # first = best basis
    # Q6 of eq. 7 for [P, e]: |det| = vol5 |v.e|, h_max over the 6 wrenches.
    vol5 = bases.quality * row_length**5  # (S, L)
    h6 = np.maximum(row_length[:, :, None, None], edge_length[:, None])
    q6 = (vol5[:, :, None, None] * np.abs(along) / h6**6).max(axis=3)  # (S, L, K)
    chosen = np.maximum(certified_by, 0)
    certified_quality = np.take_along_axis(q6, chosen[:, None, :], axis=1)[:, 0]
    certified_quality = np.where(certified_by >= 0, certified_quality, 0.0)
    return certified_by >= 0, certified_by, certified_quality
