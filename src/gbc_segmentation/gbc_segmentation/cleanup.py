"""Mesh clean-up before segmentation, keeping a map back to every input face.

Scans and boolean unions bring duplicate vertices, zero-area slivers, repeated triangles and
several disconnected pieces. Segmentation runs on the cleaned mesh; `CleanMesh.kept_faces`
and `labels_for_input` carry its face labels back to all input faces in input order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh

# Vertices on one cell of a grid this fine (fraction of the bounding-box diagonal) are one
# vertex; 1e-6 keeps each grid coordinate below 2^20, so a vertex key fits in one int64.
MERGE_TOLERANCE = 1e-6
# Faces with an area below this fraction of diagonal^2 are degenerate.
AREA_TOLERANCE = 1e-14


@dataclass
class CleanMesh:
    """The cleaned mesh plus what links it to the input."""

    vertices: np.ndarray  # (N, 3)
    faces: np.ndarray  # (M, 3) int64
    kept_faces: np.ndarray  # (M,) input index of each clean face
    input_face_count: int
    face_component: np.ndarray  # (M,) connected component of each clean face
    component_count: int
    face_pairs: np.ndarray  # (E, 2) clean faces sharing an edge (see edge_face_pairs)
    pair_edges: np.ndarray  # (E, 2) the vertices of that edge

    def labels_for_input(self, labels: np.ndarray, input_mesh: ObjectMesh) -> np.ndarray:
        """Clean-face labels spread to all input faces; dropped faces take the nearest kept
        face's label (by centroid)."""
        result = np.full(self.input_face_count, -1, dtype=np.int64)
        result[self.kept_faces] = labels
        dropped = np.flatnonzero(result < 0)
        if dropped.size:
            kept_centroids = self.vertices[self.faces].mean(axis=1)
            dropped_centroids = input_mesh.vertices[input_mesh.faces[dropped]].mean(axis=1)
            _, nearest = cKDTree(kept_centroids).query(dropped_centroids)
            result[dropped] = labels[nearest]
        return result


def edge_face_pairs(faces: np.ndarray, vertex_count: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of faces sharing an edge, and that edge's two vertices.

    Returns (pairs (E, 2), edges (E, 2)). An edge used by k > 2 faces (non-manifold) links
    them as a chain, so the dual graph stays connected without k^2 pairs.
    """
    corners = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    corners = np.sort(corners, axis=1)
    keys = corners[:, 0] * np.int64(vertex_count) + corners[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    same = np.flatnonzero(sorted_keys[1:] == sorted_keys[:-1])
    first, second = order[same], order[same + 1]
    pairs = np.stack([first // 3, second // 3], axis=1)
    return pairs, corners[first]


def boundary_edges(faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """The open-boundary edges (used by exactly one face), as (B, 2) vertex pairs."""
    corners = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    keys = corners[:, 0] * np.int64(vertex_count) + corners[:, 1]
    unique, counts = np.unique(keys, return_counts=True)
    single = unique[counts == 1]
    return np.stack([single // vertex_count, single % vertex_count], axis=1)


def open_boundary_length(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Total length of the open-boundary edges: holes and rims."""
    ends = vertices[boundary_edges(faces, len(vertices))]
    return float(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1).sum())


def boundary_vertex_mask(faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """True for vertices on an open boundary (an edge used by exactly one face)."""
    mask = np.zeros(vertex_count, dtype=bool)
    mask[boundary_edges(faces, vertex_count).reshape(-1)] = True
    return mask


def clean_mesh(mesh: ObjectMesh) -> CleanMesh:
    """Merge duplicate vertices, drop degenerate and repeated faces, find components.

    Raises GbcError for unusable input (NaN, bad indices, no face with area).
    """
    mesh.validate()
    diagonal = mesh.bounding_box_diagonal()
    if diagonal <= 0.0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "all vertices coincide: the mesh has no extent")
    # Merge vertices on a grid of the tolerance (rounding keeps this O(N log N)).
    grid = np.round((mesh.vertices - mesh.vertices.min(axis=0)) / (diagonal * MERGE_TOLERANCE))
    grid = grid.astype(np.int64)
    keys = (grid[:, 0] << 42) | (grid[:, 1] << 21) | grid[:, 2]
    _, first_index, vertex_map = np.unique(keys, return_index=True, return_inverse=True)
    vertex_map = vertex_map.reshape(-1)
    vertices = mesh.vertices[first_index]
    faces = vertex_map[mesh.faces]

    v = vertices[faces]
    double_area = np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    usable = distinct & (double_area > 2.0 * AREA_TOLERANCE * diagonal**2)
    candidates = np.flatnonzero(usable)
    if candidates.size == 0:
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY, "every triangle is degenerate (zero area or repeated vertex)"
        )
    # The same three vertices twice (either winding) is one face.
    corners = np.sort(faces[candidates], axis=1)
    count = np.int64(vertices.shape[0])
    if count < 2_000_000:  # count^3 fits in an int64
        face_keys = (corners[:, 0] * count + corners[:, 1]) * count + corners[:, 2]
        _, unique_rows = np.unique(face_keys, return_index=True)
    else:
        _, unique_rows = np.unique(corners, axis=0, return_index=True)
    kept = candidates[np.sort(unique_rows)]

    # Drop unused vertices so features see only the surface.
    kept_faces_vertices = faces[kept]
    used, inverse = np.unique(kept_faces_vertices.reshape(-1), return_inverse=True)
    vertices = vertices[used]
    faces = inverse.reshape(-1, 3).astype(np.int64)

    pairs, edges = edge_face_pairs(faces, vertices.shape[0])
    count = faces.shape[0]
    graph = coo_matrix(
        (np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(count, count)
    ).tocsr()
    component_count, face_component = connected_components(graph, directed=False)
    return CleanMesh(
        vertices=vertices,
        faces=faces,
        kept_faces=kept,
        input_face_count=mesh.face_count,
        face_component=face_component.astype(np.int64),
        component_count=int(component_count),
        face_pairs=pairs,
        pair_edges=edges,
    )
