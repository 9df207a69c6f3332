"""Surface features of section 4.1 at a scale set by the object's size.

Gaussian curvature (eq. 1, angle deficit over area) and concaveness (eq. 2-3, signed
distance of a point to the area-weighted average plane of its neighbourhood) are computed
over a neighbourhood of radius `radius_fraction` x bounding-box diagonal, not a fixed number
of rings. To make them independent of the tessellation, the surface is represented by
area-weighted samples (a fixed number per neighbourhood area): each sample carries its share
of area, its normal and position, and the exact angle deficits of the vertices nearest to
it. Sums over each sample's neighbourhood are weighted sums over its neighbour pairs;
faces take the features of their nearest sample (by position and normal). By Gauss-Bonnet
the deficit sum over a patch is its integrated curvature, so the 629- and 180,000-vertex
versions of an object see the same features.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.geometry import face_areas, face_normals, sample_surface, unit_rows
from gbc_common.model import ObjectMesh
from gbc_segmentation.cleanup import boundary_vertex_mask

# Samples whose normals differ by more than this (cosine) are on opposite sides of a thin
# wall and never pool their features, even when close in space.
NORMAL_COMPATIBILITY = -0.3


@dataclass
class SurfaceFeatures:
    """Per-face features (dimensionless) and the samples they came from."""

    curvature: np.ndarray  # (M,) Gaussian curvature x radius^2 (eq. 1)
    concaveness: np.ndarray  # (M,) signed distance to the average plane / radius (eq. 3)
    radius: float  # neighbourhood radius in mesh units
    sample_points: np.ndarray  # (S, 3)
    sample_curvature: np.ndarray  # (S,)
    sample_concaveness: np.ndarray  # (S,)


def corner_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angle of each triangle at each of its corners, (M, 3)."""
    v = vertices[faces]
    angles = np.empty(faces.shape, dtype=np.float64)
    for corner in range(3):
        a = v[:, (corner + 1) % 3] - v[:, corner]
        b = v[:, (corner + 2) % 3] - v[:, corner]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        angles[:, corner] = np.arctan2(cross, np.einsum("ij,ij->i", a, b))
    return angles


def angle_defects(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """2 pi minus the sum of corner angles at each vertex (0 on open boundaries)."""
    count = vertices.shape[0]
    angle_sum = np.bincount(faces.reshape(-1), corner_angles(vertices, faces).reshape(-1), count)
    defects = 2.0 * math.pi - angle_sum
    defects[boundary_vertex_mask(faces, count)] = 0.0
    return defects


def vertex_normals(faces: np.ndarray, face_normal: np.ndarray, vertex_count: int) -> np.ndarray:
    """Unit mean of the incident faces' normals (zero for unused vertices)."""
    corners = faces.reshape(-1)
    summed = np.column_stack(
        [np.bincount(corners, np.repeat(face_normal[:, k], 3), vertex_count) for k in range(3)]
    )
    return unit_rows(summed)


def sample_count(
    area: float, radius: float, samples_per_neighbourhood: float, cap: int,
    vertex_count: int | None = None, samples_per_vertex: float = math.inf,
) -> int:
    """Enough samples that a neighbourhood disc holds `samples_per_neighbourhood` of them,
    at least 64, at most `cap` and (given a `vertex_count`) `samples_per_vertex` x
    `vertex_count`: a mesh carries no curvature finer than its vertices, so more samples
    only re-sample its flat triangles."""
    wanted = samples_per_neighbourhood * area / (math.pi * radius**2)
    if vertex_count is not None and math.isfinite(samples_per_vertex):
        cap = min(cap, samples_per_vertex * vertex_count)
    return int(max(min(wanted, cap), 64))


def surface_features(
    vertices: np.ndarray,
    faces: np.ndarray,
    radius_fraction: float,
    samples_per_neighbourhood: float,
    max_samples: int,
    seed: int,
    samples_per_vertex: float = math.inf,
) -> SurfaceFeatures:
    """Curvature and concaveness per face at radius `radius_fraction` x bbox diagonal, from
    samples enough for `samples_per_neighbourhood` per neighbourhood disc (sample_count)."""
    mesh = ObjectMesh(vertices, faces)
    areas = face_areas(mesh)
    normals = face_normals(mesh)
    total_area = float(areas.sum())
    radius = radius_fraction * mesh.bounding_box_diagonal()

    count = sample_count(
        total_area, radius, samples_per_neighbourhood, max_samples, vertices.shape[0], samples_per_vertex
    )
    samples = sample_surface(mesh, count, seed)
    points, sample_normals = samples.points, samples.normals
    sample_area = total_area / count
    # Samples are looked up by position and normal, so that a face or vertex at a crease
    # or on a thin wall reads the sample on its own side.
    normal_scale = 0.5 * radius
    lookup = cKDTree(np.hstack([points, sample_normals * normal_scale]))
    # Each vertex's exact angle deficit goes whole to its nearest sample. Summing exact
    # deficits, rather than reading a density at random sample points, keeps Gauss-Bonnet
    # exact over every neighbourhood: the large opposite deficits of scanner noise cancel
    # inside a disc instead of adding variance.
    vertex_normal = vertex_normals(faces, normals, vertices.shape[0])
    _, vertex_sample = lookup.query(np.hstack([vertices, vertex_normal * normal_scale]))
    deficit = np.bincount(vertex_sample, angle_defects(vertices, faces), count)

    # Neighbourhood weights: a smooth bump of the distance, zero across thin walls.
    tree = cKDTree(points)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    offset = points[i] - points[j]
    weight = (1.0 - np.einsum("ij,ij->i", offset, offset) / radius**2) ** 2
    weight *= np.einsum("ij,ij->i", sample_normals[i], sample_normals[j]) > NORMAL_COMPATIBILITY

    columns = np.column_stack([np.ones(count), deficit / sample_area, sample_normals, points])
    # Each sample's own value plus its neighbours' weighted (area factors cancel: every
    # sample has the same area), per column: cheaper than building a sparse matrix.
    pooled = columns.copy()
    for column in range(columns.shape[1]):
        pooled[:, column] += np.bincount(i, weight * columns[j, column], count)
        pooled[:, column] += np.bincount(j, weight * columns[i, column], count)
    pooled_weight = pooled[:, 0]
    curvature = pooled[:, 1] / pooled_weight * radius**2
    average_normal = pooled[:, 2:5]
    length = np.linalg.norm(average_normal, axis=1, keepdims=True)
    average_normal = np.divide(
        average_normal, length, out=sample_normals.copy(), where=length > 1e-12
    )
    centre = pooled[:, 5:8] / pooled_weight[:, None]
    concaveness = np.einsum("ij,ij->i", centre - points, average_normal) / radius

    face_centres = vertices[faces].mean(axis=1)
    _, nearest = lookup.query(np.hstack([face_centres, normals * normal_scale]))
    return SurfaceFeatures(
        curvature=curvature[nearest],
        concaveness=concaveness[nearest],
        radius=radius,
        sample_points=points,
        sample_curvature=curvature,
        sample_concaveness=concaveness,
    )
