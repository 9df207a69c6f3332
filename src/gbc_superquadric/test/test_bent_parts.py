"""Strong bends (handles) and the analytic Jacobian of the solver."""

import math
from pathlib import Path

import numpy as np
import pytest

from gbc_common.meshio import load_labelled
from gbc_common.model import ModelClass, Part, SegmentedObject, Superquadric
from gbc_objects.catalog import default_shared_directory, make_object
from gbc_superquadric import FitParams, fit_superquadric, solver, surface_points
from gbc_superquadric.fit import part_points

OBJECTS = Path("/work/shared/data/objects")


def test_analytic_jacobian_matches_central_differences():
    rng = np.random.default_rng(0)
    count = 4
    params = np.zeros((count, solver.PARAMETER_COUNT))
    params[:, solver.T] = rng.normal(size=(count, 3)) * 0.1
    params[:, solver.A] = rng.uniform(0.3, 1.5, size=(count, 3))
    params[:, solver.A3] = np.maximum(params[:, solver.A3], params[:, solver.A1])
    params[:, solver.EXPONENTS] = rng.uniform(0.2, 1.8, size=(count, 2))
    params[:, solver.TAPER] = rng.uniform(-0.6, 0.6, size=(count, 2))
    params[:, solver.BEND] = rng.uniform(0.3, 1.5, size=count) * rng.choice([-1, 1], size=count)
    params[1, solver.DEFORMATION] = 0.0  # plain
    params[2, solver.TAPER] = 0.0  # bent only
    params[3, solver.BEND] = 0.0  # tapered only
    base = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(count)])
    base[np.linalg.det(base) < 0] *= -1.0
    points = rng.normal(size=(300, 3))
    free = np.ones((count, solver.PARAMETER_COUNT))
    # zero columns are not compared
    free[1, solver.DEFORMATION] = free[2, solver.TAPER] = free[3, solver.BEND] = 0.0
    value, jac = solver.jacobians(params, base, points, free)
    assert np.allclose(value, solver.residuals(params, base, points))
    step = 1e-6
    for column in range(solver.PARAMETER_COUNT):
        plus, minus = params.copy(), params.copy()
        plus[:, column] += step
        minus[:, column] -= step
        numeric = (solver.residuals(plus, base, points) - solver.residuals(minus, base, points))
        numeric = numeric / (2 * step) * free[:, column, None]
        scale = np.abs(numeric).max() + 1e-9
        assert np.abs(jac[:, :, column] - numeric).max() < 1e-4 * scale, column


@pytest.mark.parametrize("degrees", [120.0, 200.0, 260.0])
def test_torus_segment_is_a_bent_cylinder_with_its_bend(degrees):
    bend = math.radians(degrees)
    radius, tube = 0.04, 0.006  # a mug-handle-sized arc
    truth = Superquadric(
        tube, tube, 0.5 * radius * bend, 0.1, 1.0, bend=bend,
        position=[0.1, -0.2, 0.05], orientation=[0.3, -0.2, 0.5, 0.8],
    )
    points, _ = surface_points(truth, 1000, seed=3)
    fitted = fit_superquadric(points)
    assert fitted.model_class == ModelClass.BENT_CYLINDER
    assert abs(abs(fitted.bend) - bend) < math.radians(10.0)
    assert fitted.residual < 0.005 * radius


def handle_fit(labelled):
    params = FitParams()
    labels = np.unique(labelled.face_part)
    segmented = SegmentedObject(
        labelled.mesh, labelled.face_part, [Part(int(label)) for label in labels]
    )
    handle = next(i for i in labels if "handle" in labelled.part_names[i])
    points = part_points(segmented, int(handle), params)
    return points, fit_superquadric(points, params)


def arc_span(points: np.ndarray) -> float:
    """Angle (rad) the points subtend about the centre of a circle fitted in their plane:
    an independent reference for the bend of a handle."""
    centred = points - points.mean(axis=0)
    flat = centred @ np.linalg.svd(centred, full_matrices=False)[2][:2].T
    solution = np.linalg.lstsq(
        np.column_stack([2 * flat, np.ones(len(flat))]), (flat**2).sum(axis=1), rcond=None
    )[0]
    angle = np.sort(np.arctan2(*(flat - solution[:2]).T[::-1]))
    return float(2 * np.pi - np.diff(np.concatenate([angle, [angle[0] + 2 * np.pi]])).max())


@pytest.mark.parametrize("name,seed", [("mug", 0), ("mug", 1), ("bucket", 0), ("kettle", 0)])
def test_procedural_handles_are_bent_cylinders(name, seed):
    points, fitted = handle_fit(make_object(name, seed))
    diagonal = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    assert fitted.model_class == ModelClass.BENT_CYLINDER
    # The handle's ends are cut by the body, not radially, so the points' span is only
    # close to the centre line's angle.
    assert abs(abs(fitted.bend) - arc_span(points)) < math.radians(40.0)
    assert fitted.residual < 0.03 * diagonal


@pytest.mark.parametrize("name,degrees", [("metaworld_mug", 180.0), ("pybullet_mug", 150.0)])
def test_real_mug_handles_are_bent_cylinders(name, degrees):
    """The pybullet mug's handle is a thin ring whose circle start has a far larger radial
    residual than the blobs through it: it must still reach the model choice."""
    if not (OBJECTS / f"{name}.npz").is_file():
        pytest.skip("shared objects missing")
    _, fitted = handle_fit(load_labelled(OBJECTS / f"{name}.npz"))
    assert fitted.model_class == ModelClass.BENT_CYLINDER
    assert abs(fitted.bend) > math.radians(degrees)


PSB = default_shared_directory().parent / "psb-dev"


@pytest.mark.skipif(not (PSB / "index.json").is_file(), reason="psb-dev meshes not available")
def test_real_ring_handles_fit_as_strong_bends():
    """The human-labelled handles of the Princeton cups and vases (rings attached at one
    or two places, thick and thin) come out as bent superquadrics turning >= 1.5 rad. The
    radial residual alone took most of them for blobs (spheres, tapered cylinders)."""
    import json

    from gbc_common.meshio import load_mesh

    entries = [e for e in json.loads((PSB / "index.json").read_text())
               if not e["name"].startswith("Plier")]
    strong = []
    for entry in entries:
        labels = np.load(PSB / f"{entry['name']}.labels.npy", allow_pickle=False)
        mesh = load_mesh(PSB / f"{entry['name']}.ply")
        segmented = SegmentedObject(mesh, labels, [Part(int(k)) for k in np.unique(labels)])
        params = FitParams()
        fitted = fit_superquadric(part_points(segmented, entry["handle_label"], params), params)
        bent = fitted.model_class in (ModelClass.BENT_CYLINDER, ModelClass.BENT_BOX)
        strong.append(bent and abs(fitted.bend) >= 1.5)
    assert sum(strong) >= 14, f"{sum(strong)} of {len(entries)} handles strongly bent"
