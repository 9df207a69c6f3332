"""Fitting: recovery of known shapes, model classes, bad input, parts of real objects."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gbc_common.errors import GbcError
from gbc_common.meshio import load_labelled
from gbc_common.model import ModelClass, Part, SegmentedObject, Superquadric
from gbc_superquadric import FitParams, fit_parts, fit_superquadric, surface_points
from gbc_superquadric.classes import sample_class
from gbc_superquadric.model import inside_outside

OBJECTS = Path("/work/shared/data/objects")


def chamfer(a: Superquadric, b: Superquadric) -> float:
    dense_a, _ = surface_points(a, 20000, seed=3)
    dense_b, _ = surface_points(b, 20000, seed=4)
    sparse_a, _ = surface_points(a, 2000, seed=1)
    sparse_b, _ = surface_points(b, 2000, seed=2)
    return 0.5 * (cKDTree(dense_b).query(sparse_a)[0].mean() + cKDTree(dense_a).query(sparse_b)[0].mean())


def diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


@pytest.mark.parametrize("model_class", list(ModelClass))
def test_recovers_a_sample_of_every_class(model_class):
    truth = sample_class(model_class, np.random.default_rng(100 + int(model_class)))
    points, _ = surface_points(truth, 1000, seed=5)
    fitted = fit_superquadric(points)
    assert chamfer(truth, fitted) < 0.01 * diagonal(points)
    assert fitted.residual < 0.01 * diagonal(points)
    assert not fitted.degenerate


def test_classes_of_clear_cases():
    cases = {
        ModelClass.BOX: Superquadric(0.05, 0.03, 0.08, 0.1, 0.1),
        ModelClass.CYLINDER: Superquadric(0.03, 0.03, 0.1, 0.1, 1.0),
        ModelClass.SPHERE: Superquadric(0.05, 0.05, 0.05, 1.0, 1.0),
        ModelClass.BENT_CYLINDER: Superquadric(0.02, 0.02, 0.12, 0.2, 1.0, bend=1.0),
        ModelClass.TAPERED_BOX: Superquadric(0.04, 0.03, 0.06, 0.2, 0.2, kx=0.6, ky=0.5),
    }
    rng = np.random.default_rng(7)
    for expected, sq in cases.items():
        sq.orientation = rng.normal(size=4)
        points, _ = surface_points(sq, 1000, seed=1)
        assert fit_superquadric(points).model_class == expected, expected


def test_fitted_surface_passes_through_the_samples_far_from_the_origin():
    truth = Superquadric(0.04, 0.02, 0.1, 0.3, 1.0, kx=0.4, position=[1e4, -1e4, 1e4])
    points, _ = surface_points(truth, 1000, seed=2)
    fitted = fit_superquadric(points)
    assert np.isfinite(fitted.shape_parameters()).all()
    assert np.median(np.abs(inside_outside(fitted, points) - 1.0)) < 0.02
    assert np.linalg.norm(fitted.position - truth.position) < 0.01


def test_deterministic_for_a_seed():
    points, _ = surface_points(Superquadric(0.05, 0.03, 0.08, 0.5, 0.5), 800, seed=0)
    a = fit_superquadric(points, FitParams(seed=3))
    b = fit_superquadric(points, FitParams(seed=3))
    assert np.array_equal(a.shape_parameters(), b.shape_parameters())


def assert_finite_box(sq: Superquadric) -> None:
    assert sq.degenerate and sq.model_class == ModelClass.BOX
    values = np.concatenate([sq.shape_parameters(), sq.position, sq.orientation])
    assert np.isfinite(values).all() and min(sq.a1, sq.a2, sq.a3) > 0


def test_too_few_points_give_a_degenerate_box():
    points = np.random.default_rng(0).normal(size=(9, 3))
    sq = fit_superquadric(points)
    assert_finite_box(sq)
    local = np.abs((points - sq.position) @ sq.rotation_matrix())
    assert (local <= np.array([sq.a1, sq.a2, sq.a3]) + 1e-9).all()


def test_duplicated_points_count_once():
    points = np.repeat(np.random.default_rng(0).normal(size=(5, 3)), 50, axis=0)
    assert_finite_box(fit_superquadric(points))


def test_collinear_and_coplanar_points_give_a_degenerate_box():
    t = np.linspace(0.0, 1.0, 100)[:, None]
    assert_finite_box(fit_superquadric(t * np.array([[1.0, 2.0, 3.0]])))
    rng = np.random.default_rng(1)
    plane = np.column_stack([rng.uniform(size=(200, 2)), np.zeros(200)]) + 5e3
    sq = fit_superquadric(plane)
    assert_finite_box(sq)
    assert min(sq.a1, sq.a2, sq.a3) < 1e-2 < max(sq.a1, sq.a2, sq.a3)


def test_no_points_and_bad_points():
    assert_finite_box(fit_superquadric(np.zeros((0, 3))))
    with pytest.raises(GbcError):
        fit_superquadric(np.array([[0.0, np.nan, 0.0]] * 20))
    with pytest.raises(GbcError):
        fit_superquadric(np.zeros((20, 2)))
    with pytest.raises(GbcError):
        fit_superquadric(np.zeros((20, 3)), FitParams(point_count=0))


@pytest.mark.skipif(not (OBJECTS / "hammer.npz").is_file(), reason="shared objects missing")
def test_fit_parts_on_a_real_object():
    labelled = load_labelled(OBJECTS / "hammer.npz")
    labels = np.unique(labelled.face_part)
    segmented = SegmentedObject(
        labelled.mesh, labelled.face_part, [Part(int(label)) for label in labels] + [Part(9)]
    )
    fitted = fit_parts(segmented, FitParams(point_count=500))
    assert segmented.parts[0].superquadric is None  # the input is not modified
    for part in fitted.parts[:-1]:
        sq = part.superquadric
        assert not sq.degenerate
        points = labelled.mesh.vertices[np.unique(labelled.mesh.faces[fitted.part_faces(part.label)])]
        # The handle is a cylinder; the head (three merged shells) is not one superquadric.
        limit = 0.01 if labelled.part_names[part.label] == "hammerhandle" else 0.1
        assert sq.residual < limit * diagonal(points)
    assert fitted.parts[-1].superquadric.degenerate  # a part without faces


def test_fits_batched_across_parts_match_the_fits_one_at_a_time(monkeypatch):
    from gbc_superquadric import solver
    from gbc_superquadric.fit import fit_report, fit_steps, fit_together

    calls = []
    real_solver = solver.levenberg_marquardt

    def counted(params, *args, **kwargs):
        calls.append(params.shape[0])
        return real_solver(params, *args, **kwargs)

    monkeypatch.setattr(solver, "levenberg_marquardt", counted)

    params = FitParams(point_count=400)
    shapes = [Superquadric(0.02, 0.02, 0.06, 0.3, 1.0, 0.3, 0.0, 0.0),  # tapered cylinder
              Superquadric(0.006, 0.005, 0.045, 0.3, 1.0, 0.0, 0.0, 3.0),  # a ring handle
              Superquadric(0.03, 0.02, 0.01, 0.2, 0.2)]  # a box
    point_sets = [surface_points(sq, 400, seed)[0] for seed, sq in enumerate(shapes)]
    alone = [fit_report(points, params) for points in point_sets]
    alone_calls, alone_rows = len(calls), sum(calls)
    together = fit_together([fit_steps(points, params, None, None, 1.0) for points in point_sets])
    assert sum(calls) - alone_rows == alone_rows  # the same rows solved,
    assert len(calls) - alone_calls < alone_calls  # in fewer calls
    for one, batched in zip(alone, together, strict=True):
        assert batched.deformation == one.deformation
        assert batched.superquadric.model_class == one.superquadric.model_class
        assert np.allclose(batched.superquadric.shape_parameters(), one.superquadric.shape_parameters(),
                           rtol=1e-5, atol=1e-8)
        assert batched.superquadric.residual == pytest.approx(one.superquadric.residual, rel=1e-5)
        assert batched.time_s > 0.0
