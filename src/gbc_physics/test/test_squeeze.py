"""The balanced squeeze: internal forces of a grasp, checked against their definition."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_physics.squeeze import FRICTION_SHARE, MIN_FORCE_SHARE, balanced_forces

MU = 0.5
LIMIT = 6.0


def _net_wrench(points: np.ndarray, forces: np.ndarray) -> np.ndarray:
    torques = np.cross(points - points.mean(axis=0), forces)
    return np.concatenate([forces.sum(axis=0), torques.sum(axis=0)])


def _check_internal(points: np.ndarray, normals: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Normal components; asserts zero net wrench, forces pressing inside their cones."""
    np.testing.assert_allclose(_net_wrench(points, forces), 0.0, atol=1e-7)
    pressing = -np.einsum("ij,ij->i", forces, normals)
    tangential = np.linalg.norm(forces + pressing[:, None] * normals, axis=1)
    assert np.all(pressing > 0)
    # The linearised cone's edges lie on the circular cone of FRICTION_SHARE * mu: inside it.
    assert np.all(tangential <= FRICTION_SHARE * MU * pressing + 1e-9)
    assert np.all(pressing <= LIMIT + 1e-9)
    return pressing


def test_two_opposite_pads_squeeze_each_other_at_the_limit() -> None:
    points = np.array([[0.0, -0.01, 0.0], [0.0, 0.01, 0.0]])
    normals = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    forces = balanced_forces(points, normals, MU, LIMIT)
    pressing = _check_internal(points, normals, forces)
    np.testing.assert_allclose(pressing, LIMIT, atol=1e-9)


def test_three_fingers_against_a_thumb_on_a_thin_bar_push_what_balances() -> None:
    """A spoon-handle layout: three pads on one face spread along the bar, the thumb on the
    other face near the middle. Equal pushes would drive the bar toward the thumb (3 against 1)."""
    points = np.array([[0.05, -0.004, 0.0], [0.08, -0.004, 0.0], [0.11, -0.004, 0.0], [0.08, 0.004, 0.0]])
    normals = np.array([[0.0, -1.0, 0.0]] * 3 + [[0.0, 1.0, 0.0]])
    forces = balanced_forces(points, normals, MU, LIMIT)
    pressing = _check_internal(points, normals, forces)
    assert pressing[3] == pytest.approx(pressing[:3].sum(), rel=1e-6)  # the thumb opposes all three
    assert pressing.min() >= MIN_FORCE_SHARE * LIMIT
    # A thumb at the limit against three fingers at a third of it each: the largest t.
    np.testing.assert_allclose(pressing, [2.0, 2.0, 2.0, 6.0], atol=1e-6)


def test_pads_that_cannot_oppose_each_other_give_no_squeeze() -> None:
    points = np.array([[0.0, 0.0, 0.0], [0.02, 0.0, 0.0], [0.0, 0.02, 0.0]])
    normals = np.array([[0.0, 0.0, 1.0]] * 3)  # all on one face: they can only push it away
    assert balanced_forces(points, normals, MU, LIMIT) is None
    assert balanced_forces(points[:1], normals[:1], MU, LIMIT) is None


def test_three_pads_round_a_cylinder_balance() -> None:
    angles = np.array([0.0, 2.0, 4.2])
    normals = np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    points = 0.015 * normals
    forces = balanced_forces(points, normals, MU, LIMIT)
    pressing = _check_internal(points, normals, forces)
    assert pressing.max() == pytest.approx(LIMIT, rel=1e-6)
