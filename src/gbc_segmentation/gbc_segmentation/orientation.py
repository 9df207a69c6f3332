"""Outward normals for a point cloud, by visibility.

PCA gives each point a normal up to sign. Propagating the sign along a minimum spanning
tree of tangent planes (open3d's consistent orientation) jumps between the two sides of a
thin wall or handle, where the sides are closer than the neighbourhood: on the benchmark's
clouds about a quarter of the points end up facing inwards. A point seen from a viewpoint
outside the object has its outward side towards that viewpoint, whatever its neighbours do.
So the cloud is looked at from viewpoints spread on a sphere around it (hidden point removal,
Katz et al. 2007), each point's normal is turned towards the viewpoints that see it, and
points no viewpoint sees (deep in a cavity) take the sign their oriented neighbours agree on.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.geometry import bounding_diagonal

# Viewpoints sit this many bounding-box diagonals from the centroid.
VIEW_DISTANCE = 3.0
# Katz's spherical-flip radius, as a multiple of the viewpoint distance: larger counts more
# points as visible (Mehra et al. 2010 discuss the choice for noisy clouds). 10^2.5 turned
# more normals outwards on the benchmark's noisy clouds than 10^1.5 or 10^3.5.
FLIP_RADIUS_FACTOR = 10.0**2.5
# Rounds of sign propagation into unseen points before the rest face away from the centroid.
PROPAGATION_ROUNDS = 50


def sphere_directions(count: int) -> np.ndarray:
    """`count` unit vectors spread evenly on the sphere (Fibonacci lattice)."""
    index = np.arange(count) + 0.5
    polar = np.arccos(1.0 - 2.0 * index / count)
    azimuth = np.pi * (1.0 + 5.0**0.5) * index
    return np.column_stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]
    )


def orient_by_visibility(
    cloud, views: int, neighbours: int, deadline: Deadline | None = None, stage: str = "cloud_to_mesh"
) -> np.ndarray:
    """Outward unit normals of an open3d cloud that already has (unsigned) normals;
    `neighbours` oriented neighbours vote on the sign of each point no viewpoint sees.
    `deadline` is checked before each viewpoint (GbcError naming `stage`)."""
    deadline = as_deadline(deadline)
    points = np.asarray(cloud.points)
    normals = np.asarray(cloud.normals).copy()
    centre = points.mean(axis=0)
    diagonal = bounding_diagonal(points) or 1.0
    vote = np.zeros(points.shape[0])
    seen = np.zeros(points.shape[0], dtype=bool)
    for direction in sphere_directions(views):
        deadline.check(stage)
        viewpoint = centre + VIEW_DISTANCE * diagonal * direction
        _, visible = cloud.hidden_point_removal(
            viewpoint, VIEW_DISTANCE * diagonal * FLIP_RADIUS_FACTOR
        )
        visible = np.asarray(visible, dtype=np.int64)
        towards = viewpoint - points[visible]
        towards /= np.linalg.norm(towards, axis=1, keepdims=True)
        vote[visible] += np.einsum("ij,ij->i", normals[visible], towards)
        seen[visible] = True
    sign = np.where(vote >= 0.0, 1.0, -1.0)
    known = seen.copy()
    _, near = cKDTree(points).query(points, k=min(neighbours + 1, points.shape[0]))
    near = near[:, 1:]
    for _ in range(PROPAGATION_ROUNDS):
        unknown = np.flatnonzero(~known)
        if unknown.size == 0:
            break
        # Each oriented neighbour votes with how well its normal lines up with ours.
        alignment = np.einsum("ij,ikj->ik", normals[unknown], normals[near[unknown]])
        agreement = (alignment * sign[near[unknown]] * known[near[unknown]]).sum(axis=1)
        decided = agreement != 0.0
        if not decided.any():
            break
        sign[unknown[decided]] = np.where(agreement[decided] > 0.0, 1.0, -1.0)
        known[unknown[decided]] = True
    rest = ~known
    sign[rest] = np.where(np.einsum("ij,ij->i", normals[rest], points[rest] - centre) >= 0, 1.0, -1.0)
    return normals * sign[:, None]
