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
