import numpy as np
import pytest

from gbc_grasp import sufficient
from gbc_grasp.closure import hull_force_closure, lp_force_closure
from gbc_grasp.wrench import primitive_wrenches

EDGES = 8


def _contact_wrenches(rng, sphere_contacts, count, mu):
    axes = tuple(rng.uniform(0.2, 1.0, size=3))
    points, normals = sphere_contacts(rng, count, axes)
    return primitive_wrenches(points, normals, mu, EDGES, np.zeros(3), max(axes))


def _certify(wrenches, fingers, rng):
    """Placements (S, n-1) + one nth candidate each (S, 1) -> certified (S,) and Q."""
    first, candidate = wrenches[:, : fingers - 1], wrenches[:, fingers - 1 :]
    combinations = sufficient.cone_combinations(EDGES)
    if fingers == 3:
        bases = sufficient.pair_bases(first, rng, keep=8, threshold=0.0)
        hit, _, quality = sufficient.certify_third_finger(bases, candidate)
        return hit[:, 0], quality[:, 0]
    bases = sufficient.placement_bases(first, rng, keep=8, threshold=0.0)
    hit, which = sufficient.certify_candidates(bases, candidate, combinations)
    return hit[:, 0], bases.quality[np.arange(len(which)), which[:, 0]]


def test_sufficient_condition_has_no_false_positives(sphere_contacts):
    """>= 10,000 random (placement, nth finger) cases; every certified one is force-closure
    by the LP test (and by qhull, checked on every 4th). Bases are not quality-gated here
    (threshold 0), which also puts badly conditioned bases through the test."""
    rng = np.random.default_rng(12345)
    cases = positives = 0
    for batch in range(30):
        fingers = 3 + batch % 3
        mu = float(rng.choice([0.2, 0.3, 0.5, 1.0]))
        count = 350
        contacts = _contact_wrenches(rng, sphere_contacts, count * fingers, mu)
        wrenches = contacts.reshape(count, fingers, EDGES, 6)
        certified, quality = _certify(wrenches, fingers, rng)
        cases += count
        for index in np.flatnonzero(certified):
            grasp = wrenches[index].reshape(-1, 6)
            assert lp_force_closure(grasp), f"false positive: batch {batch}, case {index}"
            if positives % 4 == 0:  # qhull is 2-3x slower than the LP: a quarter of them
                assert hull_force_closure(grasp), f"false positive: batch {batch}, case {index}"
            assert 0 < quality[index] <= 1 + 1e-12
            positives += 1
    assert cases >= 10_000
    print(f"{cases} cases, {positives} certified, 0 false positives")
    assert positives >= 200  # the condition is not vacuous on this sample


def test_condition_finds_force_closure_grasps_it_should():
    # Tetrahedral 4-finger grasp of a sphere with mu 0.5: force-closure, and the first three
    # fingers' bases certify the fourth for some basis among many draws.
    points = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    wrenches = primitive_wrenches(points, points, 0.5, EDGES, np.zeros(3), 1.0)
    rng = np.random.default_rng(0)
    bases = sufficient.placement_bases(wrenches[None, :3], rng, keep=64, threshold=0.0)
    hit, _ = sufficient.certify_candidates(
        bases, wrenches[None, 3:], sufficient.cone_combinations(EDGES)
    )
    assert hit[0, 0]


def test_one_sided_grasps_are_never_certified(sphere_contacts):
    # All contacts on the upper half of a sphere pushing down-ish: not force-closure when
    # mu is small, so nothing may be certified.
    rng = np.random.default_rng(3)
    points, normals = sphere_contacts(rng, 4000, (1.0, 1.0, 1.0))
    upper = points[:, 2] > 0.5
    points, normals = points[upper], normals[upper]
    count = points.shape[0] // 4
    wrenches = primitive_wrenches(points[: 4 * count], normals[: 4 * count], 0.1, EDGES,
                                  np.zeros(3), 1.0).reshape(count, 4, EDGES, 6)
    assert not lp_force_closure(wrenches[:50].reshape(-1, 6))
    certified, _ = _certify(wrenches, 4, rng)
    assert not certified.any()


def test_basis_quality_is_hadamard_normalised():
    rng = np.random.default_rng(4)
    assert sufficient.basis_quality(np.eye(6)) == pytest.approx(1.0)
    bases = rng.normal(size=(500, 6, 6))
    quality = sufficient.basis_quality(bases)
    assert np.all((quality >= 0) & (quality <= 1))
    # Invariant to scaling the whole basis, zero for a singular one.
    np.testing.assert_allclose(sufficient.basis_quality(7.5 * bases), quality, rtol=1e-9)
    singular = bases[0].copy()
    singular[5] = singular[0] + singular[1]
    assert sufficient.basis_quality(singular) == pytest.approx(0.0, abs=1e-12)


def test_cone_combinations_are_edges_pairs_and_the_sum():
    weights = sufficient.cone_combinations(5)
    assert weights.shape == (5 + 10 + 1, 5)
    np.testing.assert_array_equal(weights[:5], np.eye(5))
    assert np.all(weights[5:15].sum(axis=1) == 2)
    np.testing.assert_array_equal(weights[-1], np.ones(5))


def test_pair_dual_rows_and_normal(sphere_contacts):
    rng = np.random.default_rng(5)
    wrenches = _contact_wrenches(rng, sphere_contacts, 2 * 20, 0.5).reshape(20, 2, EDGES, 6)
    bases = sufficient.pair_bases(wrenches, rng, keep=4, threshold=0.0)
    usable = bases.quality > 0
    assert usable.all()
    # D P^T = I, D v = 0, P v = 0, |v| = 1: the decomposition certify_third_finger relies on.
    product = np.matmul(bases.dual, np.swapaxes(bases.rows, -1, -2))
    np.testing.assert_allclose(product, np.broadcast_to(np.eye(5), product.shape), atol=1e-8)
    np.testing.assert_allclose(np.einsum("slij,slj->sli", bases.dual, bases.normal), 0,
                               atol=1e-8)
    np.testing.assert_allclose(np.einsum("slij,slj->sli", bases.rows, bases.normal), 0,
                               atol=1e-8)
    # Two contacts' wrenches have rank 5: every pair wrench lies in the 5-D span.
    flat = wrenches.reshape(20, -1, 6)
    np.testing.assert_allclose(np.einsum("skj,sj->sk", flat, bases.normal[:, 0]), 0,
                               atol=1e-8)


def _well_conditioned_rows(rng, count):
    rows = rng.normal(size=(count, 6, 6))
    return rows + 3.0 * np.eye(6)  # diagonally heavy: cond ~ 10


def test_residual_bound_holds_against_extended_precision():
    # eta must bound ||R X - I|| computed without rounding (long double as the reference),
    # for well and badly conditioned bases alike.
    rng = np.random.default_rng(21)
    rows = rng.normal(size=(300, 6, 6))
    rows[:100, 5] = rows[:100, 4] + 10.0 ** -rng.uniform(3, 12, size=(100, 1)) * rng.normal(
        size=(100, 6))  # nearly dependent rows: cond up to ~1e12
    inverse = np.linalg.inv(rows)
    eta = sufficient.inverse_residual_bound(rows, inverse)
    exact = np.matmul(rows.astype(np.longdouble), inverse.astype(np.longdouble)) - np.eye(6)
    true_norm = np.sqrt((exact**2).sum(axis=(1, 2))).astype(np.float64)
    assert np.all(true_norm <= eta)
    assert np.all(eta >= sufficient.RESIDUAL_ROUNDING * np.linalg.cond(rows, "fro") / 2)


def test_gate_rejects_ill_conditioned_and_singular_bases():
    rng = np.random.default_rng(22)
    good = _well_conditioned_rows(rng, 50)
    _, usable = sufficient.safe_inverse(good)
    assert usable.all()
    bad = good.copy()
    bad[:, 5] = bad[:, 4] * (1 + 1e-11)  # cond ~ 1e11: the rounding term alone exceeds it
    singular = good.copy()
    singular[:, 5] = singular[:, 4]
    for rows in (bad, singular):
        _, usable = sufficient.safe_inverse(rows)
        assert not usable.any()


def test_margin_accepts_clear_and_rejects_boundary_certificates():
    rng = np.random.default_rng(23)
    rows = _well_conditioned_rows(rng, 200)
    beta = -rng.uniform(0.1, 1.0, size=(200, 6))
    clear = np.einsum("ni,nij->nj", beta, rows)  # gamma = beta R: beta is its certificate
    assert sufficient.robust_single_certificate(rows, clear).all()
    on_boundary = beta.copy()
    on_boundary[:, 2] = 0.0  # gamma in a facet of the cone of the basis: not strictly inside
    assert not sufficient.robust_single_certificate(
        rows, np.einsum("ni,nij->nj", on_boundary, rows)).any()
    barely = beta.copy()
    barely[:, 2] = -1e-10  # inside in exact arithmetic, but below the margin: rejected
    assert not sufficient.robust_single_certificate(
        rows, np.einsum("ni,nij->nj", barely, rows)).any()


def test_combination_margin_is_relative_to_its_terms_not_to_the_cancelled_sum():
    # Two edges e1 = g + t d and e2 = g - t d: their sum 2g has a clean negative beta, but
    # the terms are 1e9 times larger, so the cancellation may hide an error of their size.
    rng = np.random.default_rng(24)
    rows = _well_conditioned_rows(rng, 1)
    inverse_t = np.swapaxes(np.linalg.inv(rows), -1, -2)[None]  # (1, 1, 6, 6)
    bases = sufficient.PlacementBases(inverse_t=inverse_t, quality=np.ones((1, 1)))
    g = np.full(6, -1.0) @ rows[0]  # beta(g) = -1
    d = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]) @ rows[0]  # each edge has mixed signs
    combos = sufficient.cone_combinations(2)

    def certified(stretch: float) -> bool:
        cone = np.stack([g + stretch * d, g - stretch * d])[None, None]  # (1, 1, 2, 6)
        hit, _ = sufficient.certify_candidates(bases, cone, combos)
        return bool(hit[0, 0])

    assert certified(10.0)
    assert not certified(1e9)


def test_robust_certificate_has_no_false_positives_near_degenerate_grasps(sphere_contacts):
    """Nearly coincident first fingers (badly conditioned bases) and tiny friction (a cone
    close to its normal): every certificate that passes the production gate and margin is
    force-closure by the LP test."""
    rng = np.random.default_rng(99)
    certified_total = 0
    for batch in range(8):
        fingers = 4 + batch % 2
        mu = float(rng.choice([0.02, 0.1, 0.5]))
        count = 300
        points, normals = sphere_contacts(rng, count * fingers)
        points = points.reshape(count, fingers, 3)
        normals = normals.reshape(count, fingers, 3)
        jitter = 10.0 ** rng.uniform(-9, -3, size=(count, 1))
        points[:, 1] = points[:, 0] + jitter * rng.normal(size=(count, 3))
        normals[:, 1] = normals[:, 0]
        wrenches = primitive_wrenches(points.reshape(-1, 3), normals.reshape(-1, 3), mu,
                                      EDGES, np.zeros(3), 1.0).reshape(count, fingers, EDGES, 6)
        certified, _ = _certify(wrenches, fingers, rng)
        for index in np.flatnonzero(certified):
            assert lp_force_closure(wrenches[index].reshape(-1, 6))
        certified_total += int(certified.sum())
    assert certified_total > 0  # some of these are still certified (and correct)
