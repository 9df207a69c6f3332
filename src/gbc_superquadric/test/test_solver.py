"""Solver pieces against independent references: rotations, the un-bending Jacobian near
zero bend, batches with their own point sets, weighted residuals; start helpers."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gbc_common.model import ModelClass, Superquadric
from gbc_superquadric import fit_superquadric, solver, surface_points
from gbc_superquadric.fit import (
    PLAIN_FREE,
    _bend_starts,
    _bounds,
    _rank,
    _slice_mid_ranges,
)
from gbc_superquadric.params import FitParams
from gbc_superquadric.selection import first_order_distance


def random_frames(rng, count):
    return Rotation.random(count, random_state=rng).as_matrix()


def test_named_slots_cover_the_parameter_vector_once_and_match_the_shape_order():
    slots = [solver.T, solver.R, solver.A, solver.E1, solver.E2, solver.KX, solver.KY, solver.BEND]
    covered = np.zeros(solver.PARAMETER_COUNT, dtype=int)
    for slot in slots:
        covered[slot] += 1
    assert (covered == 1).all()
    vector = np.arange(solver.PARAMETER_COUNT, dtype=float)
    shape = vector[solver.SHAPE]
    sq = Superquadric(*shape)  # Superquadric's positional order is shape_parameters'
    named = {"a1": (solver.A1, solver.SHAPE_A1), "a2": (solver.A2, solver.SHAPE_A2),
             "a3": (solver.A3, solver.SHAPE_A3), "e1": (solver.E1, solver.SHAPE_E1),
             "e2": (solver.E2, solver.SHAPE_E2), "kx": (solver.KX, solver.SHAPE_KX),
             "ky": (solver.KY, solver.SHAPE_KY), "bend": (solver.BEND, solver.SHAPE_BEND)}
    for name, (slot, column) in named.items():
        assert getattr(sq, name) == vector[slot] == shape[column], name
    np.testing.assert_array_equal(vector[[solver.RX, solver.RY, solver.RZ]], vector[solver.R])
    np.testing.assert_array_equal(vector[solver.SECTION], [sq.a1, sq.a2])
    np.testing.assert_array_equal(vector[solver.EXPONENTS], [sq.e1, sq.e2])
    np.testing.assert_array_equal(vector[solver.TAPER], [sq.kx, sq.ky])
    np.testing.assert_array_equal(vector[solver.DEFORMATION], [sq.kx, sq.ky, sq.bend])


def test_rodrigues_matches_scipy_including_tiny_angles():
    rng = np.random.default_rng(0)
    vectors = np.concatenate([rng.normal(size=(20, 3)), 1e-10 * rng.normal(size=(3, 3)),
                              np.zeros((1, 3))])
    expected = Rotation.from_rotvec(vectors).as_matrix()
    assert np.abs(solver.rodrigues(vectors) - expected).max() < 1e-12


@pytest.mark.parametrize("bend", [1e-4, 1e-7, 0.02])
def test_jacobian_matches_central_differences_for_small_bends(bend):
    """The un-bending derivatives switch to their series near k = 0."""
    rng = np.random.default_rng(1)
    params = np.zeros((2, solver.PARAMETER_COUNT))
    params[:, solver.A] = [[0.4, 0.5, 1.2], [0.6, 0.3, 1.0]]
    params[:, solver.EXPONENTS] = [[0.4, 0.9], [1.2, 0.5]]
    params[:, solver.TAPER] = [[0.3, -0.2], [0.0, 0.0]]
    params[:, solver.BEND] = [bend, -bend]
    base = random_frames(rng, 2)
    points = rng.normal(size=(200, 3)) * 0.8
    free = np.ones((2, solver.PARAMETER_COUNT))
    _, jac = solver.jacobians(params, base, points, free)
    for column in (solver.A1, solver.A3, solver.BEND, solver.T.start, solver.RY):
        step = 1e-6
        plus, minus = params.copy(), params.copy()
        plus[:, column] += step
        minus[:, column] -= step
        numeric = (solver.residuals(plus, base, points) - solver.residuals(minus, base, points))
        numeric /= 2 * step
        scale = np.abs(numeric).max() + 1e-9
        assert np.abs(jac[:, :, column] - numeric).max() < 1e-4 * scale, column


def test_batches_with_own_point_sets_equal_separate_runs_and_inputs_stay():
    rng = np.random.default_rng(2)
    lower, upper = _bounds(FitParams())
    shapes = [Superquadric(0.5, 0.4, 1.0, 0.3, 1.0), Superquadric(0.6, 0.6, 0.8, 1.0, 0.3)]
    points = np.stack([surface_points(sq, 150, seed=i)[0] for i, sq in enumerate(shapes)])
    starts = np.zeros((2, solver.PARAMETER_COUNT))
    starts[:, solver.A] = 0.7
    starts[:, solver.EXPONENTS] = 1.0
    frames = random_frames(rng, 2)
    free = np.repeat(PLAIN_FREE[None], 2, axis=0)
    kept = starts.copy(), frames.copy()
    together = solver.levenberg_marquardt(starts, frames, points, free, lower, upper, 6)
    assert np.array_equal(starts, kept[0]) and np.array_equal(frames, kept[1])
    for i in range(2):
        alone = solver.levenberg_marquardt(
            starts[i:i + 1], frames[i:i + 1], points[i], free[i:i + 1], lower, upper, 6
        )
        for a, b in zip(together, alone, strict=True):
            assert np.allclose(a[i], b[0], rtol=1e-9, atol=1e-12)


def test_weighted_cost_is_the_sum_of_squared_first_order_distances():
    rng = np.random.default_rng(3)
    lower, upper = _bounds(FitParams())
    truth = Superquadric(0.4, 0.6, 1.0, 0.2, 0.8, kx=0.3)
    points = surface_points(truth, 300, seed=0)[0] + 0.01 * rng.normal(size=(300, 3))
    start = np.zeros((1, solver.PARAMETER_COUNT))
    start[0, solver.SHAPE] = [0.45, 0.55, 1.1, 0.5, 1.0, 0.1, 0.0, 0.0]
    free = np.ones((1, solver.PARAMETER_COUNT), dtype=bool)
    free[0, solver.BEND] = False
    fitted, frame, cost = solver.levenberg_marquardt(
        start, np.eye(3)[None], points, free, lower, upper, 8, weighted=True
    )
    residual, gradient, _ = solver.residuals_and_gradients(
        solver.local_points(fitted, frame, points), fitted[:, solver.SHAPE]
    )
    distance = first_order_distance(residual, gradient)
    # The weights are those of the last Jacobian, at most one accepted step behind.
    assert cost[0] == pytest.approx(float(np.sum(distance**2)), rel=0.05)
    assert np.sqrt(cost[0] / 300) < 0.02


def test_rank_and_slice_mid_ranges_match_sorting():
    rng = np.random.default_rng(4)
    values = rng.normal(size=(101, 2))
    order = np.sort(values, axis=0)
    assert np.array_equal(_rank(values, [0.0, 0.05, 0.5, 1.0]), order[[0, 5, 50, 100]])
    slices = rng.integers(-1, 5, size=101)
    mids, counts = _slice_mid_ranges(values, slices, 4)
    for index in range(4):
        inside = np.sort(values[slices == index], axis=0)
        assert counts[index] == len(inside)
        last = len(inside) - 1
        expected = 0.5 * (inside[round(0.05 * last)] + inside[round(0.95 * last)])
        assert np.allclose(mids[index], expected)


def test_bend_start_planes_contain_the_true_bending_plane():
    """A bent slab: thick section, more samples on the convex side (the mean centre line
    is pulled outwards); one start bends in the true plane, towards the true side."""
    truth = Superquadric(0.6, 0.3, 1.0, 0.2, 0.2, bend=0.6, orientation=[0.2, -0.3, 0.1, 0.9])
    points = surface_points(truth, 256, seed=5)[0]
    rotation = truth.rotation_matrix()
    frame = rotation.copy()  # the inertia frame of this symmetric part, up to signs
    starts = _bend_starts(points, frame, FitParams())
    curvature = rotation[:, 0]  # bend > 0 curves towards +x
    best = max(starts, key=lambda start: start[1][:, 0] @ curvature)
    assert best[1][:, 0] @ curvature > 0.999
    assert abs(best[0][solver.BEND] - 0.6) < 0.3


def test_cylinder_with_isotropic_inertia_keeps_its_axis():
    """A cylinder about as long as it is wide: its axis is no inertia axis of the samples
    (35 degrees from the nearest here), so only the diagonal starts find axis and class
    (without them: a sphere along the wrong axis)."""
    rotation = Rotation.from_euler("xyz", [0.4, 0.7, -0.2]).as_matrix()
    truth = Superquadric(
        0.05, 0.05, 0.042, 0.25, 1.0, orientation=Rotation.from_matrix(rotation).as_quat()
    )
    points = surface_points(truth, 1000, seed=6)[0]
    fitted = fit_superquadric(points)
    assert fitted.model_class == ModelClass.CYLINDER
    assert abs(fitted.rotation_matrix()[:, 2] @ rotation[:, 2]) > 0.99
