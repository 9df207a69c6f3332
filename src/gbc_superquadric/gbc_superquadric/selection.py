"""Surface distance between a fitted superquadric and the data, for the model choice.

The fit minimises the radial residual (EMS), which is cheap but not a distance: on a long
thin part it is the true distance times |p| / section size, and it never sees surface
where there are no points, so a large sphere or plate through the points of a thin ring
(a handle) scores as well as the ring itself. Candidate models are therefore compared by
two surface distances, in the data's units and the same for every model: how far the
points are from the surface (first order, no sampling) and how far area-uniform samples
of the surface are from the points (coverage).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.model import Superquadric
from gbc_superquadric.mesh import superquadric_meshes

# Coarse meshes suffice: the samples only have to cover the surface evenly.
MESH_RESOLUTION = 7


def first_order_distance(residual: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """|r| / |grad r|: the Euclidean distance to the zero set of the residual r to first
    order (Taubin), free of the radial residual's |p| / size bias and of sampling."""
    norm = np.linalg.norm(gradient, axis=-1)
    return np.abs(residual) / np.maximum(norm, 1e-12)


def coverage_distances(superquadrics: list[Superquadric], tree: cKDTree) -> np.ndarray:
    """Per superquadric, the area-weighted mean distance from its surface to the data
    (`tree`): large where the model has surface with no data near it (inf for a surface of
    no area or not finite).

    The surface is the coarse mesh's face centroids weighted by face area (deterministic,
    no sampling noise: random surface samples made the score of equally good models differ
    by as much as the first-order distances being compared). All meshes are built and
    queried at once (`superquadric_meshes`).
    """
    count = len(superquadrics)
    if count == 0:
        return np.zeros(0)
    vertices, faces, owner = superquadric_meshes(superquadrics, MESH_RESOLUTION)
    corners = vertices[faces]
    areas = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    total = np.bincount(owner, areas, count)
    usable = np.isfinite(corners).all(axis=(1, 2))
    distance = np.full(faces.shape[0], np.inf)
    distance[usable] = tree.query(corners[usable].mean(axis=1))[0]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        value = np.bincount(owner, distance * areas, count) / total
    return np.where(np.isfinite(value) & np.isfinite(total) & (total > 0.0), value, np.inf)
