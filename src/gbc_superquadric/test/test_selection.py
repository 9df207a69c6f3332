"""The model choice's surface distances: the batched meshes and coverage against
independent references."""

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.model import Superquadric
from gbc_superquadric.mesh import superquadric_mesh, superquadric_meshes
from gbc_superquadric.selection import MESH_RESOLUTION, coverage_distances

SHAPES = [
    Superquadric(0.05, 0.03, 0.2, 0.2, 0.8, kx=0.5, ky=-0.3, bend=1.0,
                 position=[1.0, -2.0, 3.0], orientation=[0.1, 0.2, 0.3, 0.9]),
    Superquadric(1.0, 1.0, 1.0, 1.0, 1.0),
    Superquadric(0.3, 0.6, 0.9, 0.1, 1.9, bend=-2.5, orientation=[0.0, 0.0, 0.6, 0.8]),
]


def test_batched_meshes_are_each_superquadric_mesh():
    vertices, faces, owner = superquadric_meshes(SHAPES, MESH_RESOLUTION)
    for index, shape in enumerate(SHAPES):
        alone_vertices, alone_faces = superquadric_mesh(shape, MESH_RESOLUTION)
        mine = faces[owner == index]
        np.testing.assert_allclose(vertices[mine], alone_vertices[alone_faces], rtol=0, atol=1e-12)


def test_coverage_of_a_sphere_against_points_of_a_smaller_concentric_sphere():
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(20000, 3))
    data = 1.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    tree = cKDTree(data)
    same, larger = coverage_distances(
        [Superquadric(1.0, 1.0, 1.0, 1.0, 1.0), Superquadric(2.0, 2.0, 2.0, 1.0, 1.0)], tree)
    # Face centroids of a coarse mesh sit inside the sphere by about the chord sag.
    assert same < 0.05
    np.testing.assert_allclose(larger, 1.0, atol=0.06)


def test_coverage_is_large_where_the_model_has_surface_without_data():
    # Points on the top half of a sphere only: the whole sphere covers them, a cap of data
    # leaves the lower half of its surface about a radius from any point.
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(20000, 3))
    directions[:, 2] = np.abs(directions[:, 2])
    data = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    (half,) = coverage_distances([Superquadric(1.0, 1.0, 1.0, 1.0, 1.0)], cKDTree(data))
    assert 0.2 < half < 0.5


def test_no_candidates_and_a_degenerate_one():
    assert coverage_distances([], cKDTree(np.zeros((3, 3)))).shape == (0,)
    flat = Superquadric(1.0, 1.0, 1.0, 1.0, 1.0, position=[np.inf, 0.0, 0.0])
    (value,) = coverage_distances([flat], cKDTree(np.eye(3)))
    assert value == np.inf
