import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_grasp.wrench import (
    cone_edge_forces,
    friction_cone_edges,
    inside_cone_margin,
    primitive_wrenches,
    tangent_frames,
)


def _normals(count: int, seed: int = 0) -> np.ndarray:
    normals = np.random.default_rng(seed).normal(size=(count, 3))
    normals[0] = (0, 0, 1)  # an axis-aligned normal too
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def test_tangent_frames_are_right_handed_orthonormal():
    normals = _normals(200)
    t1, t2 = tangent_frames(normals)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t1, normals), 0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.cross(t1, t2), normals, atol=1e-12)


@pytest.mark.parametrize("mu", [0.2, 0.5, 1.3])
def test_cone_edges_push_inward_on_the_friction_cone(mu):
    normals = _normals(50, seed=1)
    forces = cone_edge_forces(normals, mu, 8)
    normal_part = -np.einsum("kmj,kj->km", forces, normals)
    np.testing.assert_allclose(normal_part, 1.0, atol=1e-12)  # unit inward normal force
    tangential = forces + normal_part[..., None] * normals[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), mu, atol=1e-12)
    # Edges spread evenly around the cone: their sum is m times the inward normal.
    np.testing.assert_allclose(forces.sum(axis=1), -8 * normals, atol=1e-12)


def test_friction_cone_edges_are_unit_at_the_half_angle():
    normal = np.array([0.3, -0.2, 0.9])
    edges = friction_cone_edges(normal, 0.5, 6)
    assert edges.shape == (6, 3)
    np.testing.assert_allclose(np.linalg.norm(edges, axis=1), 1, atol=1e-12)
    cosine = -edges @ (normal / np.linalg.norm(normal))
    np.testing.assert_allclose(np.arccos(cosine), np.arctan(0.5), atol=1e-12)


def test_primitive_wrench_torque_is_arm_cross_force_over_length():
    rng = np.random.default_rng(2)
    points, normals = rng.normal(size=(10, 3)), _normals(10, seed=3)
    center, length = np.array([0.1, -0.2, 0.3]), 2.5
    wrenches = primitive_wrenches(points, normals, 0.4, 5, center, length)
    forces = cone_edge_forces(normals, 0.4, 5)
    for k in range(10):
        for j in range(5):
            expected = np.cross(points[k] - center, forces[k, j]) / length
            np.testing.assert_allclose(wrenches[k, j, 3:], expected, atol=1e-12)
            np.testing.assert_allclose(wrenches[k, j, :3], forces[k, j], atol=1e-15)


def test_wrenches_do_not_depend_on_units():
    rng = np.random.default_rng(4)
    points, normals = rng.normal(size=(7, 3)), _normals(7, seed=5)
    metres = primitive_wrenches(points, normals, 0.5, 8, np.zeros(3), 1.7)
    millimetres = primitive_wrenches(points * 1000, normals, 0.5, 8, np.zeros(3), 1700.0)
    np.testing.assert_allclose(metres, millimetres, atol=1e-12)


@pytest.mark.parametrize(
    ("mu", "edges", "length"), [(0.0, 8, 1.0), (-0.5, 8, 1.0), (0.5, 2, 1.0), (0.5, 8, 0.0)]
)
def test_bad_contact_model_parameters_raise(mu, edges, length):
    with pytest.raises(GbcError) as error:
        primitive_wrenches(np.zeros((1, 3)), np.array([[0, 0, 1.0]]), mu, edges, np.ones(3),
                           length)
    assert error.value.code in (ErrorCode.INVALID_PARAMETER, ErrorCode.DEGENERATE_GEOMETRY)


def test_zero_normal_is_rejected():
    with pytest.raises(GbcError) as error:
        cone_edge_forces(np.zeros((1, 3)), 0.5, 8)
    assert error.value.code == ErrorCode.INVALID_INPUT


def test_a_direction_inside_the_linearised_cone_has_a_positive_margin():
    normal = np.array([[0.0, 0.0, 1.0]])
    mu = 0.5
    inward = np.array([[0.0, 0.0, -1.0]])
    # On the axis: the margin is the distance to a facet plane, cos of the facet's half-angle.
    assert inside_cone_margin(normal, inward, mu, 8)[0] > 0.3
    # Just inside and just outside an edge of the inscribed pyramid (an edge lies on it).
    edge = cone_edge_forces(normal, mu, 8)[0, 0]
    edge /= np.linalg.norm(edge)
    inner = 0.99 * edge + 0.01 * inward[0]
    outer = 1.01 * edge - 0.01 * inward[0]
    assert inside_cone_margin(normal, inner / np.linalg.norm(inner), mu, 8)[0] > 0
    assert inside_cone_margin(normal, outer / np.linalg.norm(outer), mu, 8)[0] < 0
    # Pulling, not pushing: far outside.
    assert inside_cone_margin(normal, -inward, mu, 8)[0] < -0.3


@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0])
def test_two_soft_pads_are_force_closure_exactly_when_their_segment_is_inside_both_cones(mu):
    # The independent reference: qhull's Ferrari-Canny epsilon of the pads' soft wrenches.
    from gbc_grasp.closure import ferrari_canny_epsilon
    from gbc_grasp.soft_contact import soft_wrenches

    rng = np.random.default_rng(7)
    agree = 0
    for _ in range(300):
        points = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]]) + rng.normal(scale=0.002, size=(2, 3))
        closing = (points[1] - points[0]) / np.linalg.norm(points[1] - points[0])
        # Outward normals tilted about the antipodal ones by up to 1.5 cone half-angles.
        tilt = 1.5 * np.arctan(mu)
        normals = []
        for outward in (-closing, closing):
            across = np.cross(outward, rng.normal(size=3))
            across /= np.linalg.norm(across)
            angle = rng.uniform(0, tilt)
            normals.append(np.cos(angle) * outward + np.sin(angle) * across)
        normals = np.array(normals)
        margin = inside_cone_margin(normals, np.array([closing, -closing]), mu, 8).min()
        wrenches = soft_wrenches(points, normals, mu, 8, points.mean(axis=0), 0.03, 0.002)
        epsilon = ferrari_canny_epsilon(wrenches.reshape(-1, 6))
        if abs(margin) > 1e-9:
            assert (margin > 0) == (epsilon > 0)
            agree += 1
    assert agree > 250
