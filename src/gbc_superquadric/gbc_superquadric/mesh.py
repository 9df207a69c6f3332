"""Triangle meshes and area-uniform surface samples of (deformed) superquadrics.

The mesh is a latitude-longitude grid of the parametric surface. For small exponents a
uniform angle grid puts almost every row on the rounded edges and leaves flat faces as one
long strip, which bending would then cut as a chord; so the grid is the union of uniform
angles and the angles that give uniform coordinates (z / a3 for rows, x / a1 for columns).
"""

from __future__ import annotations

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import sample_surface
from gbc_common.model import ObjectMesh, Superquadric
from gbc_superquadric.model import outward_normals, parametric_points


def _latitudes(count: int, e1: float) -> np.ndarray:
    uniform_angle = np.linspace(-np.pi / 2, np.pi / 2, count + 2)[1:-1]
    t = np.linspace(-1.0, 1.0, count + 2)[1:-1]
    uniform_height = np.arcsin(np.sign(t) * np.abs(t) ** (1.0 / e1))
    values = np.unique(np.round(np.concatenate([uniform_angle, uniform_height]), 12))
    return values[np.abs(values) < np.pi / 2 - 1e-9]


def _longitudes(count: int, e2: float) -> np.ndarray:
    uniform_angle = np.linspace(-np.pi, np.pi, count, endpoint=False)
    t = np.linspace(-1.0, 1.0, count // 2 + 1)
    upper = np.arccos(np.sign(t) * np.abs(t) ** (1.0 / e2))  # uniform x on the upper half
    values = np.concatenate([uniform_angle, upper, -upper])
    values = np.mod(values + np.pi, 2 * np.pi) - np.pi
    return np.unique(np.round(values, 12))


def superquadric_mesh(sq: Superquadric, resolution: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Closed triangle mesh (vertices (V, 3) object frame, faces (F, 3) outward CCW).

    `resolution` is the number of uniform latitude rows; the longitude count is twice it.
    About 8 resolution^2 triangles.
    """
    if resolution < 3:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"mesh resolution must be >= 3, got {resolution}")
    eta = _latitudes(resolution, sq.e1)
    omega = _longitudes(2 * resolution, sq.e2)
    rows, cols = eta.size, omega.size
    grid_eta, grid_omega = np.meshgrid(eta, omega, indexing="ij")
    ring = parametric_points(sq, grid_eta.ravel(), grid_omega.ravel())
    poles = parametric_points(sq, np.array([-np.pi / 2, np.pi / 2]), np.zeros(2))
    vertices = np.concatenate([ring, poles])
    south, north = rows * cols, rows * cols + 1

    index = np.arange(rows * cols).reshape(rows, cols)
    nxt = np.roll(index, -1, axis=1)
    # Quads between consecutive rows: (i, j) (i, j+1) (i+1, j+1) (i+1, j) is CCW seen from
    # outside, because omega increases anticlockwise about +z and eta increases upwards.
    a, b = index[:-1], nxt[:-1]
    c, d = nxt[1:], index[1:]
    quads = np.stack([a, b, c, d], axis=-1).reshape(-1, 4)
    faces = [quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]
    faces.append(np.stack([np.full(cols, south), nxt[0], index[0]], axis=-1))
    faces.append(np.stack([np.full(cols, north), index[-1], nxt[-1]], axis=-1))
    return vertices, np.concatenate(faces).astype(np.int64)


def surface_points(
    sq: Superquadric, count: int, seed: int = 0, resolution: int = 32
) -> tuple[np.ndarray, np.ndarray]:
    """`count` area-uniform points on the deformed surface and their outward unit normals.

    Points are drawn on `superquadric_mesh` by gbc_common.geometry.sample_surface, so the
    density is uniform by area; normals come from the implicit function (model.py).
    """
    vertices, faces = superquadric_mesh(sq, resolution)
    samples = sample_surface(ObjectMesh(vertices, faces), count, seed)
    return samples.points, outward_normals(sq, samples.points)
