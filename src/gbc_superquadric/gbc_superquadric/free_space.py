"""Points of the space a depth camera saw empty, around one part of the surface it saw.

A camera that measured a surface point p looked through the segment from its optical
centre to p: nothing solid lies there, and nothing lies along a ray that met no surface
at all (past the silhouette). A superquadric fitted to one seen side is free to bulge
towards the camera or out beside the silhouette, and such a fit describes no hidden side
(completion.py refutes it). These points let the fit itself respect what was seen empty
(the solver's one-sided residuals): a fitted solid may not contain them.

A point counts as seen free space when the camera's ray to it meets no seen surface
before it (`SeenFreeSpace.sides`: the ray misses, or meets the surface more than
`margin` beyond the point) and it lies at least `margin` (the depth noise) from
the seen surface. Candidates are drawn uniformly in a ball REGION times the part's radius
about its centre: the space a fit of that part can reach.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import hull_planes
from gbc_common.model import ObjectMesh, Superquadric
from gbc_common.rays import RayScene
from gbc_superquadric.mesh import superquadric_mesh
from gbc_superquadric.model import inside_outside

# The ball the candidates are drawn in, in part radii (a fit reaches a little beyond its data).
REGION = 2.0
# Candidates drawn per free point wanted (a part's ball is partly hidden or solid).
OVERSAMPLING = 3
# Draws in a fit's bounding box per point of it wanted, and the mesh giving that box.
INSIDE_DRAWS = 20
INSIDE_RESOLUTION = 12


class SeenFreeSpace:
    """The free space of one seen mesh, from the camera at `viewpoint` (mesh frame); the
    fits that respect it weigh a point of it inside their solid by `weight`, and are
    refitted `rounds` times with the free space found inside them."""

    def __init__(self, mesh: ObjectMesh, viewpoint: np.ndarray, margin: float, weight: float = 10.0,
                 rounds: int = 2) -> None:
        if margin < 0:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"free_space_margin must be >= 0, got {margin}")
        self.mesh = mesh
        self.viewpoint = np.asarray(viewpoint, dtype=np.float64).reshape(3)
        self.margin = float(margin)
        self.weight = float(weight)
        self.rounds = int(rounds)

    @cached_property
    def _rays(self) -> RayScene:
        """The seen mesh's ray scene, built on first use (a fit with no free space needs none)."""
        return RayScene(self.mesh.vertices, self.mesh.faces)

    def sides(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Masks of `points` (K, 3) (hidden, in front): hidden when the camera's ray to the
        point meets the seen surface at least `margin` before it; in front when the ray
        meets no seen surface, or meets it more than `margin` beyond the point (the camera
        looked through it)."""
        offsets = points - self.viewpoint
        distance = np.linalg.norm(offsets, axis=1)
        directions = offsets / np.maximum(distance, 1e-12)[:, None]
        hits, _ = self._rays.first_hits(np.broadcast_to(self.viewpoint, points.shape), directions)
        hidden = np.isfinite(hits) & (hits < distance - self.margin)
        in_front = ~np.isfinite(hits) | (hits > distance + self.margin)
        return hidden, in_front

    def free(self, points: np.ndarray) -> np.ndarray:
        """Mask of `points` (K, 3) in seen free space: in front, and `margin` or more from
        the seen surface."""
        return self.sides(points)[1] & (self._rays.distances(points) >= self.margin)

    def near_part(self, part: PartHull, count: int, seed: int) -> np.ndarray:
        """Up to `count` points (K, 3) of seen free space around the part whose surface
        samples are `part.points`, outside their convex hull (`PartHull.beyond`)."""
        part_points = part.points
        if count <= 0 or part_points.shape[0] == 0:
            return np.zeros((0, 3))
        centre = part_points.mean(axis=0)
        radius = REGION * float(np.linalg.norm(part_points - centre, axis=1).max())
        rng = np.random.default_rng(seed)
        draws = OVERSAMPLING * count
        direction = rng.normal(size=(draws, 3))
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
        candidates = centre + direction * (radius * np.cbrt(rng.random(draws)))[:, None]
        candidates = candidates[part.beyond(candidates)]
        return candidates[self.free(candidates)][:count]

    def inside_fit(self, superquadric: Superquadric, count: int, seed: int,
                   part: PartHull) -> np.ndarray:
        """Up to `count` points (K, 3) of seen free space inside the fitted solid and beyond
        the convex hull of the part's samples (`part`): where a fit crosses what the
        camera saw empty (also a thin one that the ball's draws miss)."""
        vertices, _ = superquadric_mesh(superquadric, INSIDE_RESOLUTION)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        rng = np.random.default_rng(seed)
        candidates = low + (high - low) * rng.random((INSIDE_DRAWS * count, 3))
        candidates = candidates[inside_outside(superquadric, candidates) < 1.0]
        candidates = candidates[part.beyond(candidates)]
        return candidates[self.free(candidates)][:count]


class PartHull:
    """A part's surface samples and their convex hull, built once for all the part's
    free-space draws. Free space inside the hull is a cavity that the part's surface wraps
    (the inside of a cup seen through its opening): a superquadric, a solid, covers it, so
    it does not count against the fit."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        self._planes = hull_planes(self.points)  # None when flat or too few points: no inside

    def beyond(self, points: np.ndarray) -> np.ndarray:
        """Mask of `points` outside the hull."""
        if self._planes is None:
            return np.ones(points.shape[0], dtype=bool)
        return (points @ self._planes[:, :3].T + self._planes[:, 3]).max(axis=1) > 0.0
