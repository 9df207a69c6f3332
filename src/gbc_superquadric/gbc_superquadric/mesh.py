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
from gbc_superquadric.model import canonical_surface, outward_normals, parametric_points, taper_and_bend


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
    eta, omega, faces = _grid(sq, resolution)
    return parametric_points(sq, eta, omega), faces


def superquadric_meshes(
    superquadrics: list[Superquadric], resolution: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The meshes of several superquadrics at once, one numpy evaluation for all of them
    (the model choice scores a dozen candidates a part; per candidate, the evaluation's
    fixed cost is most of its time): (vertices (V, 3), faces (F, 3) into them, owner (F,)
    the index of each face's superquadric). Each mesh is `superquadric_mesh`'s."""
    grids = [_grid(sq, resolution) for sq in superquadrics]
    sizes = np.array([eta.size for eta, _, _ in grids])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    owner_of_vertex = np.repeat(np.arange(len(grids)), sizes)

    def per_vertex(values) -> np.ndarray:
        return np.asarray(values, dtype=np.float64)[owner_of_vertex]

    eta = np.concatenate([eta for eta, _, _ in grids])
    omega = np.concatenate([omega for _, omega, _ in grids])
    a1, a2, a3, e1, e2, kx, ky, bend = (
        per_vertex([getattr(sq, name) for sq in superquadrics])
        for name in ("a1", "a2", "a3", "e1", "e2", "kx", "ky", "bend")
    )
    X, Y, Z = taper_and_bend(*canonical_surface(a1, a2, a3, e1, e2, eta, omega), a3, kx, ky, bend)
    rotations = np.stack([sq.rotation_matrix() for sq in superquadrics])[owner_of_vertex]
    positions = np.stack([np.asarray(sq.position, dtype=np.float64) for sq in superquadrics])
    vertices = np.einsum("vij,vj->vi", rotations, np.stack([X, Y, Z], axis=-1)) + positions[owner_of_vertex]
    faces = np.concatenate([f + start for (_, _, f), start in zip(grids, starts, strict=True)])
    owner = np.repeat(np.arange(len(grids)), [f.shape[0] for _, _, f in grids])
    return vertices, faces, owner


def _grid(sq: Superquadric, resolution: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh's parameters: (eta (V,), omega (V,), faces (F, 3)), the two poles last."""
    if resolution < 3:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"mesh resolution must be >= 3, got {resolution}")
    eta = _latitudes(resolution, sq.e1)
    omega = _longitudes(2 * resolution, sq.e2)
    rows, cols = eta.size, omega.size
    grid_eta, grid_omega = np.meshgrid(eta, omega, indexing="ij")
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
    return (np.concatenate([grid_eta.ravel(), [-np.pi / 2, np.pi / 2]]),
            np.concatenate([grid_omega.ravel(), [0.0, 0.0]]),
            np.concatenate(faces).astype(np.int64))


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
