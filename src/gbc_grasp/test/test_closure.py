import numpy as np
import pytest

from gbc_grasp.closure import (
    ferrari_canny_epsilon,
    hull_force_closure,
    lp_force_closure,
    lp_margin,
    wrench_rank,
)
from gbc_grasp.wrench import primitive_wrenches


def _grasp(points, normals, mu=0.5, edges=8):
    points, normals = np.asarray(points, float), np.asarray(normals, float)
    length = float(np.linalg.norm(points, axis=1).max())
    return primitive_wrenches(points, normals, mu, edges, np.zeros(3), length).reshape(-1, 6)


def _tetrahedron():
    points = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    return points, points.copy()  # on the unit sphere: outward normal = position


def test_tetrahedral_grasp_of_a_sphere_is_force_closure():
    points, normals = _tetrahedron()
    wrenches = _grasp(points, normals)
    assert hull_force_closure(wrenches)
    assert lp_force_closure(wrenches)
    assert ferrari_canny_epsilon(wrenches) > 0


def test_frictionless_like_and_antipodal_two_finger_grasps_are_not():
    # Two antipodal contacts: rotation about their axis is never resisted (rank < 6).
    wrenches = _grasp([[1, 0, 0], [-1, 0, 0]], [[1, 0, 0], [-1, 0, 0]], mu=1.0)
    assert wrench_rank(wrenches) < 6
    assert not hull_force_closure(wrenches)
    assert not lp_force_closure(wrenches)
    assert ferrari_canny_epsilon(wrenches) == -1.0


def test_contacts_on_one_side_are_not_force_closure():
    # Four contacts all pushing down (normals up): nothing resists an upward pull.
    points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    wrenches = _grasp(points, [[0, 0, 1]] * 4, mu=0.8)
    assert wrench_rank(wrenches) == 6
    assert not hull_force_closure(wrenches)
    assert not lp_force_closure(wrenches)
    assert lp_margin(wrenches) == pytest.approx(0.0, abs=1e-9)


def test_hull_and_lp_agree_on_random_grasps(sphere_contacts):
    rng = np.random.default_rng(0)
    agree, positives = 0, 0
    cases = 150
    for case in range(cases):
        fingers = 3 + case % 3
        points, normals = sphere_contacts(rng, fingers)
        wrenches = _grasp(points, normals, mu=float(rng.choice([0.3, 0.5, 1.0])))
        hull, lp = hull_force_closure(wrenches), lp_force_closure(wrenches)
        agree += hull == lp
        positives += hull
    assert agree == cases
    assert 0 < positives < cases  # the sample holds both kinds


def test_epsilon_is_the_radius_of_the_largest_ball_in_the_hull(sphere_contacts):
    rng = np.random.default_rng(1)
    checked = 0
    while checked < 5:
        points, normals = sphere_contacts(rng, 4)
        wrenches = _grasp(points, normals, mu=0.8)
        epsilon = ferrari_canny_epsilon(wrenches)
        if epsilon <= 0:
            continue
        checked += 1
        # Support function h(u) = max_i u.w_i >= epsilon for every unit direction u ...
        directions = rng.normal(size=(2000, 6))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        support = (directions @ wrenches.T).max(axis=1)
        assert support.min() >= epsilon - 1e-12
        # ... so the origin stays inside after moving the hull by 0.99 epsilon anywhere
        # (checked with the independent LP test), and leaves it when moved by 1.01 epsilon
        # towards the nearest facet, the direction where h(u) is smallest.
        for u in directions[:20]:
            assert lp_force_closure(wrenches - 0.99 * epsilon * u)
        from scipy.spatial import ConvexHull

        equations = ConvexHull(wrenches).equations
        nearest = equations[np.argmax(equations[:, -1]), :6]
        assert not lp_force_closure(wrenches - 1.01 * epsilon * nearest)
        assert lp_force_closure(wrenches - 0.99 * epsilon * nearest)


def test_too_few_wrenches_are_never_force_closure():
    wrenches = np.eye(6)
    assert not hull_force_closure(wrenches)
    assert not lp_force_closure(wrenches)
    # The 6 unit vectors and their negated sum positively span R^6.
    closed = np.vstack([np.eye(6), -np.ones((1, 6))])
    assert hull_force_closure(closed)
    assert lp_force_closure(closed)
    # Nearest facets: through -1 and five of the e_j, normal (1, .., -6, .., 1).
    assert ferrari_canny_epsilon(closed) == pytest.approx(1 / np.sqrt(41), rel=1e-9)
