"""An object's seen side meshed straight from the depth image's pixel grid.

An organized cloud already says which points are neighbours: pixel (i, j) with (i, j+1),
(i+1, j) and (i+1, j+1). Each 2x2 block of the object's pixels (taken every `stride`
pixels, so that the mesh keeps at most about `max_vertices` vertices) gives two triangles;
a triangle with an edge longer than `max_edge_pixels` pixel footprints at its depth spans a
depth jump (an occluding edge, not surface) and is left out. Triangles face the camera (the
origin): the side it saw. This is how a depth camera's surface is meshed without solving
for one (Poisson), in time proportional to the pixels; Taubin smoothing then takes out the
depth noise that Poisson's solve would have.
"""

from __future__ import annotations

import math

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh

MIN_TRIANGLES = 4
MIN_COMPONENT_SHARE = 0.02  # pieces with fewer of the triangles are flying pixels, not surface


def pixel_footprint(grid: np.ndarray) -> float:
    """Width of one pixel at unit depth, read off the grid: the median step of x/z along
    rows and y/z along columns between valid neighbours (1 / the focal length)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        x_over_z = grid[..., 0] / grid[..., 2]
        y_over_z = grid[..., 1] / grid[..., 2]
    steps = np.concatenate([np.abs(np.diff(x_over_z, axis=1)).ravel(),
                            np.abs(np.diff(y_over_z, axis=0)).ravel()])
    steps = steps[np.isfinite(steps) & (steps > 0)]
    if not steps.size:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "the depth grid has no two neighbouring readings")
    return float(np.median(steps))


def grid_mesh(grid: np.ndarray, pixels: np.ndarray, max_vertices: int, max_edge_pixels: float,
              smoothing: int = 0, footprint: float | None = None) -> ObjectMesh:
    """The mesh of the object whose flat pixel indices are `pixels`, of the organized
    (H, W, 3) optical-frame `grid` (NaN: no reading), its depth noise smoothed by
    `smoothing` iterations of Taubin's filter (open3d: shrinks no volume, unlike Laplace's)."""
    height, width = grid.shape[:2]
    mask = np.zeros(height * width, dtype=bool)
    mask[pixels] = True
    mask = mask.reshape(height, width) & np.isfinite(grid).all(axis=2)
    count = int(mask.sum())
    if count < 3:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY,
                       f"an object has {count} valid pixels; at least 3 needed")
    stride = max(1, math.ceil(math.sqrt(count / max_vertices)))
    footprint = pixel_footprint(grid) if footprint is None else footprint
    rows, cols = np.nonzero(mask)
    top, left = rows.min(), cols.min()
    sub_grid = grid[top:rows.max() + 1:stride, left:cols.max() + 1:stride]
    sub_mask = mask[top:rows.max() + 1:stride, left:cols.max() + 1:stride]
    h, w = sub_mask.shape
    index = np.arange(h * w).reshape(h, w)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()
    triangles = np.concatenate([np.stack([a, c, b], axis=1), np.stack([b, c, d], axis=1)])
    flat_mask, flat_points = sub_mask.ravel(), sub_grid.reshape(-1, 3)
    triangles = triangles[flat_mask[triangles].all(axis=1)]
    corners = flat_points[triangles]
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
    reach = max_edge_pixels * stride * footprint * corners[..., 2].max(axis=1)
    triangles = triangles[edges <= reach]
    if len(triangles) < MIN_TRIANGLES:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY,
                       f"an object's pixels give {len(triangles)} connected triangles; at least "
                       f"{MIN_TRIANGLES} needed")
    triangles = _without_specks(triangles, h * w)
    corners = flat_points[triangles]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    away = np.einsum("ij,ij->i", normals, corners.mean(axis=1)) > 0  # facing away from the origin
    triangles[away] = triangles[away][:, [0, 2, 1]]
    used, compact = np.unique(triangles, return_inverse=True)
    vertices, faces = flat_points[used], compact.reshape(-1, 3)
    if smoothing:
        import open3d as o3d

        surface = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(vertices),
                                            o3d.utility.Vector3iVector(faces.astype(np.int32)))
        surface = surface.filter_smooth_taubin(number_of_iterations=smoothing)
        vertices = np.asarray(surface.vertices)
    return ObjectMesh(vertices, faces)


def _without_specks(triangles: np.ndarray, vertex_count: int) -> np.ndarray:
    """`triangles` without the connected pieces holding under MIN_COMPONENT_SHARE of them."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = np.concatenate([triangles[:, 0], triangles[:, 1]])
    cols = np.concatenate([triangles[:, 1], triangles[:, 2]])
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(vertex_count, vertex_count))
    _, label = connected_components(graph, directed=False)
    piece = label[triangles[:, 0]]
    sizes = np.bincount(piece)
    return triangles[sizes[piece] >= MIN_COMPONENT_SHARE * len(triangles)]
