"""A triangle mesh as open3d's Embree ray-casting scene: rays and closest points.

Thousands of rays or points in a millisecond, float32: where a search or a test only needs
to know what lies along a line, or how far the surface is. One scene per mesh, built once.
open3d is imported on first use, so the modules that never cast a ray do not load it.
"""

from __future__ import annotations

import numpy as np


class RayScene:
    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        import open3d as o3d

        self._o3d = o3d
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, dtype=np.float32)),
                                  o3d.core.Tensor(np.asarray(faces, dtype=np.uint32)))

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance along each unit ray to the first face it crosses (inf: none), and that
        face (-1: none)."""
        rays = np.concatenate([origins, directions], axis=1).astype(np.float32)
        answer = self._scene.cast_rays(self._o3d.core.Tensor(rays))
        distance = answer["t_hit"].numpy().astype(np.float64)
        face = answer["primitive_ids"].numpy().astype(np.int64)
        face[~np.isfinite(distance)] = -1
        return distance, face

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point to the surface (Embree's closest-point query)."""
        query = self._o3d.core.Tensor(np.asarray(points, dtype=np.float32))
        return self._scene.compute_distance(query).numpy().astype(np.float64)
