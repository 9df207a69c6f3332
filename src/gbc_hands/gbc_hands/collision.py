"""Exact hand-object and hand-self collision and clearance on the non-convex meshes.

python-fcl (BVHs built by trimesh's `mesh_to_BVH`) answers every query on the triangles
themselves, so a mug's handle hole is a hole. A link is one fcl object per collision
mesh of the URDF; poses are 4x4 in whatever frame the object mesh is in.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import fcl
import numpy as np
import trimesh
from scipy.spatial import cKDTree

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.rays import RayScene
from gbc_hands.urdf import UrdfMesh


def load_link_mesh(meshes: list[UrdfMesh]) -> trimesh.Trimesh | None:
    """A link's collision meshes as one Trimesh in the link frame (None: no geometry)."""
    parts = []
    for entry in meshes:
        mesh = trimesh.load(entry.path, force="mesh", process=False)
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"hand mesh {entry.path} has no triangles")
        mesh = mesh.copy()
        mesh.apply_scale(entry.scale) if np.allclose(entry.scale, entry.scale[0]) else mesh.apply_transform(
            np.diag(np.append(entry.scale, 1.0))
        )
        mesh.apply_transform(entry.transform)
        parts.append(mesh)
    if not parts:
        return None
    return trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]


def _fcl_object(mesh: trimesh.Trimesh) -> fcl.CollisionObject:
    # trimesh's mesh_to_BVH hands fcl the mesh's TrackedArrays, whose per-row views cost
    # more than building the tree; plain arrays give fcl the same triangles.
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float64).view(np.ndarray)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64).view(np.ndarray)
    model = fcl.BVHModel()
    model.beginModel(len(vertices), len(faces))
    model.addSubModel(vertices, faces)
    model.endModel()
    return fcl.CollisionObject(model, fcl.Transform())


def _set_pose(body: fcl.CollisionObject, pose: np.ndarray) -> None:
    body.setTransform(fcl.Transform(pose[:3, :3], pose[:3, 3]))


SPHERES_PER_LINK = 32
# m taken off open3d's float32 point-to-mesh distances before they bound anything
# (float32 rounding at hand and object sizes is below 1e-7 m).
FLOAT32_SLACK = 1e-6


@dataclass
class LinkClearance:
    link: str
    distance: float  # m; <= 0 means the link touches or intersects the object
    bound: bool = False  # distance is a lower bound (the link's spheres), not fcl's exact one


@dataclass(frozen=True)
class BoundingSpheres:
    """Spheres (link frame) that together hold every triangle of a link's mesh whole."""

    centres: np.ndarray  # (k, 3)
    radii: np.ndarray  # (k,)


def bounding_spheres(mesh: trimesh.Trimesh, count: int = SPHERES_PER_LINK) -> BoundingSpheres:
    """Centres spread over the mesh (farthest-point sampling of the triangle centroids);
    each triangle goes to the centre nearest its centroid, whose radius reaches the
    triangle's farthest corner, so the triangle (the hull of its corners) lies inside."""
    centroids = np.asarray(mesh.triangles_center)
    corners = np.asarray(mesh.triangles)  # (m, 3, 3)
    chosen = [int(np.argmin(np.linalg.norm(centroids - centroids.mean(axis=0), axis=1)))]
    nearest = np.linalg.norm(centroids - centroids[chosen[0]], axis=1)
    while len(chosen) < min(count, len(centroids)):
        chosen.append(int(np.argmax(nearest)))
        nearest = np.minimum(nearest, np.linalg.norm(centroids - centroids[chosen[-1]], axis=1))
    centres = centroids[chosen]
    _, owner = cKDTree(centres).query(centroids)
    reach = np.linalg.norm(corners - centres[owner][:, None, :], axis=2).max(axis=1)
    radii = np.zeros(len(centres))
    np.maximum.at(radii, owner, reach)
    return BoundingSpheres(centres, radii)


class ObjectCollider:
    """The object's mesh as one fcl BVH, queried against posed link meshes."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        self.mesh = trimesh.Trimesh(vertices, faces, process=False)
        self.body = _fcl_object(self.mesh)
        self._rays: RayScene | None = None

    def _ray_scene(self) -> RayScene:
        if self._rays is None:
            self._rays = RayScene(self.mesh.vertices, self.mesh.faces)
        return self._rays

    def surface_distances(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point to the object's surface (Embree's closest-point query,
        float32: to within FLOAT32_SLACK)."""
        return self._ray_scene().distances(points)

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance along each unit ray to the first face it crosses (inf: none), and the face
        (-1: none)."""
        return self._ray_scene().first_hits(origins, directions)

    def hits_along(self, origins: np.ndarray, directions: np.ndarray, max_distance: float,
                   max_hits: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """The first `max_hits` faces each unit ray crosses within `max_distance`: distances
        (n, max_hits; inf past the last) and faces (-1 there), nearest first. A ray through a
        thin-walled part (a glass, a vase) crosses both walls: the outer side is among them."""
        distances = np.full((len(origins), max_hits), np.inf)
        faces = np.full((len(origins), max_hits), -1, dtype=np.int64)
        travelled = np.zeros(len(origins))
        active = np.arange(len(origins))
        for hit in range(max_hits):
            if not active.size:
                break
            step, face = self.first_hits(origins[active] + travelled[active, None] * directions[active],
                                         directions[active])
            travelled[active] += step
            found = np.isfinite(step) & (travelled[active] <= max_distance)
            distances[active[found], hit] = travelled[active[found]]
            faces[active[found], hit] = face[found]
            active = active[found]
            travelled[active] += 1e-6  # past the face just crossed
        return distances, faces

    def distance(self, link: fcl.CollisionObject) -> float:
        """Distance from a posed link to the object; 0 when they touch or intersect."""
        if fcl.collide(link, self.body, fcl.CollisionRequest(), fcl.CollisionResult()):
            return 0.0
        result = fcl.DistanceResult()
        return float(fcl.distance(link, self.body, fcl.DistanceRequest(), result))

    def intersects(self, link: fcl.CollisionObject) -> bool:
        return bool(fcl.collide(link, self.body, fcl.CollisionRequest(), fcl.CollisionResult()))

    def nearest(self, link: fcl.CollisionObject) -> tuple[float, np.ndarray, np.ndarray, int]:
        """Distance of a posed link (not touching) to the object, the nearest points on the
        link and on the object (object frame), and the object face of the latter."""
        result = fcl.DistanceResult()
        distance = fcl.distance(link, self.body, fcl.DistanceRequest(enable_nearest_points=True), result)
        on_link, on_object = (np.array(p) for p in result.nearest_points)
        return float(distance), on_link, on_object, int(result.b2)


class HandCollider:
    """The hand's link meshes as fcl objects, and the link pairs that may touch each other.

    Pairs in contact in the open posture (neighbours in the chain, a knuckle inside its
    base) are the SRDF's "adjacent/default" pairs: they are never reported as
    self-collision.
    """

    def __init__(self, link_meshes: dict[str, trimesh.Trimesh], open_poses: dict[str, np.ndarray]) -> None:
        self.meshes = {name: mesh for name, mesh in link_meshes.items() if mesh is not None}
        self.bodies = {name: _fcl_object(mesh) for name, mesh in self.meshes.items()}
        # One sphere per link first (a link far from the object is settled by one query),
        # then SPHERES_PER_LINK for the links that one leaves in doubt.
        self.sphere_levels = [{name: bounding_spheres(mesh, count) for name, mesh in self.meshes.items()}
                              for count in (1, SPHERES_PER_LINK)]
        self._poses: dict[str, np.ndarray] = {}
        self.set_poses(open_poses)
        self.allowed_pairs = {
            (a, b) for a, b in itertools.combinations(sorted(self.bodies), 2) if self._touch(a, b)
        }

    def set_poses(self, poses: dict[str, np.ndarray]) -> None:
        for name, body in self.bodies.items():
            _set_pose(body, poses[name])
            self._poses[name] = poses[name]

    def set_link_pose(self, name: str, pose: np.ndarray) -> None:
        _set_pose(self.bodies[name], pose)
        self._poses[name] = pose

    def distance_bounds(self, target: ObjectCollider, links: list[str], enough: float = np.inf
                        ) -> np.ndarray:
        """A lower bound on each link's distance to the object at the current poses: over
        the link's bounding spheres, the least of (centre's distance to the surface - radius).
        The finer spheres are asked only for links whose single sphere's bound is below
        `enough`; the links of a level go in one closest-point query."""
        bounds = np.full(len(links), -np.inf)
        pending = list(range(len(links)))
        for level in self.sphere_levels:
            if not pending:
                break
            spheres = [level[links[k]] for k in pending]
            posed = [self._poses[links[k]][:3, :3] @ sphere.centres.T + self._poses[links[k]][:3, 3:4]
                     for k, sphere in zip(pending, spheres, strict=True)]
            distances = target.surface_distances(np.hstack(posed).T) - FLOAT32_SLACK
            start = 0
            for k, sphere in zip(pending, spheres, strict=True):
                end = start + len(sphere.radii)
                bounds[k] = max(bounds[k], float(np.min(distances[start:end] - sphere.radii)))
                start = end
            pending = [k for k in pending if bounds[k] < enough]
        return bounds

    def link_intersects(self, name: str, target: ObjectCollider) -> bool:
        return target.intersects(self.bodies[name])

    def link_nearest(self, name: str, target: ObjectCollider) -> tuple[float, np.ndarray, np.ndarray, int]:
        return target.nearest(self.bodies[name])

    def _touch(self, a: str, b: str) -> bool:
        request, result = fcl.CollisionRequest(), fcl.CollisionResult()
        return bool(fcl.collide(self.bodies[a], self.bodies[b], request, result))

    def self_collisions(self) -> list[tuple[str, str]]:
        """Link pairs (not allowed to touch) that intersect at the current poses."""
        return [
            (a, b) for a, b in itertools.combinations(sorted(self.bodies), 2)
            if (a, b) not in self.allowed_pairs and self._touch(a, b)
        ]

    def clearances(self, target: ObjectCollider, links: list[str] | None = None,
                   stop_below: float | None = None) -> list[LinkClearance]:
        """Each link's distance to the object at the current poses; with `stop_below`, the
        list ends at the first link nearer than that (the rest are not measured), and a link
        whose bounding spheres already keep `stop_below` from the object is given that lower
        bound (`bound`) instead of fcl's exact distance, which costs a hundred times more."""
        names = sorted(self.bodies) if links is None else links
        bounds = self.distance_bounds(target, names, stop_below) if stop_below is not None else None
        found = []
        for k, name in enumerate(names):
            if bounds is not None and bounds[k] >= stop_below:
                found.append(LinkClearance(name, float(bounds[k]), bound=True))
                continue
            found.append(LinkClearance(name, target.distance(self.bodies[name])))
            if stop_below is not None and found[-1].distance < stop_below:
                break
        return found

    def intersects(self, target: ObjectCollider, links: list[str] | None = None) -> str | None:
        """The first link (of `links`) that touches the object, or None."""
        for name in sorted(self.bodies) if links is None else links:
            if target.intersects(self.bodies[name]):
                return name
        return None

    def posed_mesh(self, name: str, pose: np.ndarray) -> trimesh.Trimesh:
        return self.meshes[name].copy().apply_transform(pose)
