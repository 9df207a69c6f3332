"""Forward/inverse superquadric model: exact round trips and independent references."""

import math

import numpy as np
import pytest
from scipy.special import beta

from gbc_common.geometry import face_normals
from gbc_common.model import ObjectMesh, Superquadric
from gbc_superquadric.mesh import superquadric_mesh, surface_points
from gbc_superquadric.model import (
    bend_points,
    inside_outside,
    outward_normals,
    taper,
    unbend_points,
    untaper,
)

DEFORMED = Superquadric(
    0.05, 0.03, 0.2, 0.2, 0.8, kx=0.5, ky=-0.3, bend=1.0,
    position=[1.0, -2.0, 3.0], orientation=[0.1, 0.2, 0.3, 0.9],
)


def superellipsoid_volume(a1, a2, a3, e1, e2):
    return 2 * a1 * a2 * a3 * e1 * e2 * beta(e1 / 2 + 1, e1) * beta(e2 / 2, e2 / 2)


@pytest.mark.parametrize("e1,e2", [(1.0, 1.0), (0.1, 0.1), (0.3, 1.0), (1.9, 1.9), (1.0, 0.1)])
def test_mesh_volume_matches_closed_form(e1, e2):
    sq = Superquadric(0.1, 0.2, 0.3, e1, e2)
    vertices, faces = superquadric_mesh(sq, 32)
    v = vertices[faces]
    volume = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0
    assert volume == pytest.approx(superellipsoid_volume(0.1, 0.2, 0.3, e1, e2), rel=5e-3)


def test_mesh_vertices_lie_on_the_deformed_surface():
    vertices, _ = superquadric_mesh(DEFORMED, 24)
    assert np.abs(inside_outside(DEFORMED, vertices) - 1.0).max() < 1e-9


def test_inside_outside_orders_points_along_rays():
    points, normals = surface_points(DEFORMED, 500, seed=3)
    inward = points - 1e-3 * normals
    outward = points + 1e-3 * normals
    assert (inside_outside(DEFORMED, inward) < 1.0).all()
    assert (inside_outside(DEFORMED, outward) > 1.0).all()


def test_taper_and_bend_round_trip():
    rng = np.random.default_rng(0)
    x, y, z = rng.uniform(-0.04, 0.04, 200), rng.uniform(-0.03, 0.03, 200), rng.uniform(-0.2, 0.2, 200)
    for bend in (0.0, 1e-14, -0.7, 2.5):
        X, Y, Z = bend_points(*taper(x, y, z, 0.2, 0.6, -0.4), 0.2, bend)
        back = untaper(*unbend_points(X, Y, Z, 0.2, bend), 0.2, 0.6, -0.4)
        assert np.allclose(np.stack(back), np.stack([x, y, z]), atol=1e-12)


def test_bend_maps_the_axis_onto_an_arc_of_length_2_a3_subtending_bend():
    a3, bend = 0.3, 1.2
    z = np.linspace(-a3, a3, 20001)
    X, _, Z = bend_points(np.zeros_like(z), np.zeros_like(z), z, a3, bend)
    length = np.hypot(np.diff(X), np.diff(Z)).sum()
    assert length == pytest.approx(2 * a3, rel=1e-7)
    start = math.atan2(X[1] - X[0], Z[1] - Z[0])
    end = math.atan2(X[-1] - X[-2], Z[-1] - Z[-2])
    assert end - start == pytest.approx(bend, abs=1e-3)  # the tangent turns by `bend`
    assert X[0] > 0 and X[-1] > 0  # bend > 0 curves towards +x at both ends


def test_taper_formula():
    X, Y, Z = taper(np.array([1.0]), np.array([2.0]), np.array([0.5]), 1.0, 0.4, -0.2)
    assert X[0] == pytest.approx(1.2) and Y[0] == pytest.approx(2 * 0.9) and Z[0] == 0.5


def test_normals_agree_with_mesh_face_normals():
    vertices, faces = superquadric_mesh(DEFORMED, 48)
    mesh = ObjectMesh(vertices, faces)
    centres = vertices[faces].mean(axis=1)
    analytic = outward_normals(DEFORMED, centres)
    cosine = np.einsum("ij,ij->i", analytic, face_normals(mesh))
    assert np.median(cosine) > 0.999 and (cosine > 0).mean() > 0.99


def test_sphere_normals_are_radial():
    sq = Superquadric(1.0, 1.0, 1.0, 1.0, 1.0, position=[3.0, 0.0, 0.0])
    points, normals = surface_points(sq, 300, seed=1)
    radial = points - sq.position
    assert np.allclose(normals, radial / np.linalg.norm(radial, axis=1, keepdims=True), atol=1e-6)


def test_small_exponents_and_axis_points_are_finite():
    sq = Superquadric(0.01, 0.02, 0.03, 0.1, 0.1, kx=0.9, ky=-0.9, bend=0.3)
    axis_points = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.03], [0.01, 0.0, 0.0], [1e3, 0, 0]])
    values = inside_outside(sq, axis_points)
    assert np.isfinite(values).all() and values[0] < 1.0 < values[3]
    points, normals = surface_points(sq, 200, seed=0)
    assert np.isfinite(points).all() and np.isfinite(normals).all()
