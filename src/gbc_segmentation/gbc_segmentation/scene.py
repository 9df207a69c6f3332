"""One depth view of a scene to its objects: the support plane removed, the rest clustered.

The table is the largest plane of the view (open3d's RANSAC); the points on it, and under
it as seen from the camera, are dropped. What stands on it is split by DBSCAN (open3d) into
objects, each answered on its own with an id derived from the view's: `<view id>/object_<k>`,
k counting left to right in the image (the optical frame's x), so that ids stay put while
the same scene is seen again. The split runs in the camera's optical frame (z forward), the
camera at the origin: normals are turned towards it, the side it saw. A view given in
another frame (a robot's) comes with the camera's pose there (`CameraPose`): its points are
moved into the optical frame for the split, and each meshed object and the plane are given
back in the view's frame.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.extent import check_extent
from gbc_common.geometry import placed
from gbc_common.model import ObjectMesh
from gbc_segmentation.params import CloudToMeshParams, SceneParams

MIN_VIEW_POINTS = 10
SCORE_POINTS = 4000  # points each RANSAC hypothesis is scored on
DEFAULT_PARAMS = SceneParams()


# A camera's pose in the frame a view's points are given in: (rotation, translation) of its
# optical frame there (gbc_common.geometry.placement).
CameraPose = tuple[np.ndarray, np.ndarray]


@dataclass
class SceneObject:
    object_id: str
    points: np.ndarray  # (n, 3) optical frame (a MeshedObject's: the view's frame)
    normals: np.ndarray  # (n, 3) unit, towards the camera
    indices: np.ndarray  # (n,) its rows of the input, flattened (pixels of an organized cloud)


@dataclass
class SceneSplit:
    view_id: str
    plane: np.ndarray | None  # (4,) a, b, c, d with a x + b y + c z + d = 0, normal towards the camera
    objects: list[SceneObject] = field(default_factory=list)
    table_points: int = 0
    noise_points: int = 0  # in clusters too small to be objects
    dropped_objects: int = 0  # beyond max_objects
    grid: np.ndarray | None = None  # (H, W, 3) the organized view, optical frame; None: a cloud
    camera_pose: CameraPose | None = None  # None: the view is in the optical frame

    def view_plane(self) -> np.ndarray | None:
        """The support plane in the view's frame (`plane` is the optical frame's)."""
        if self.plane is None or self.camera_pose is None:
            return self.plane
        rotation, translation = self.camera_pose
        normal = rotation @ self.plane[:3]
        return np.append(normal, self.plane[3] - normal @ translation)


def object_id(view_id: str, index: int) -> str:
    return f"{view_id}/object_{index}"


def split_scene(points: np.ndarray, view_id: str, params: SceneParams = DEFAULT_PARAMS,
                camera_pose: CameraPose | None = None) -> SceneSplit:
    """The objects of a view: `points` (N, 3) or an organized (H, W, 3) cloud, NaN allowed,
    in the optical frame, or in the frame where the camera has `camera_pose`."""
    import open3d as o3d

    params.validate()
    try:
        points = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise GbcError(ErrorCode.INVALID_INPUT, f"view points must be numbers: {error}") from None
    if points.ndim not in (2, 3) or points.shape[-1] != 3:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"view points must be (N, 3) or (H, W, 3), got {points.shape}")
    if camera_pose is not None:
        rotation, translation = camera_pose
        points = (points - translation) @ rotation  # R^T (p - t): into the optical frame
    grid = points if points.ndim == 3 else None
    points = points.reshape(-1, 3)
    finite = np.flatnonzero(np.isfinite(points).all(axis=1))
    points = points[finite]
    if len(points) < MIN_VIEW_POINTS:
        raise GbcError(ErrorCode.INVALID_INPUT, f"the view has {len(points)} valid points; "
                       f"at least {MIN_VIEW_POINTS} needed")
    check_extent(points, "view")
    o3d.utility.random.seed(params.seed % 2**31)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    sparse = cloud.voxel_down_sample(params.voxel_size) if params.voxel_size > 0 else cloud
    sparse_points = np.asarray(sparse.points)
    split = SceneSplit(view_id, None, grid=grid, camera_pose=camera_pose)
    keep = np.ones(len(points), dtype=bool)
    if len(sparse_points) >= 3:
        plane, inliers = support_plane(sparse_points, params)
        if plane[3] < 0:  # the camera (the origin) on the positive side
            plane = -plane
        if len(inliers) >= params.min_plane_share * len(sparse_points):
            split.plane = plane
            keep = points @ plane[:3] + plane[3] > params.above_plane
            split.table_points = int((~keep).sum())
    kept_rows = np.flatnonzero(keep)
    if kept_rows.size == 0:
        return split
    standing = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[kept_rows]))
    thinned = standing.voxel_down_sample(params.voxel_size) if params.voxel_size > 0 else standing
    thin_points = np.asarray(thinned.points)
    labels = np.asarray(thinned.cluster_dbscan(params.cluster_distance, 1, print_progress=False))
    sizes = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, dtype=np.int64)
    clusters = [k for k in np.argsort(-sizes, kind="stable") if sizes[k] >= params.min_cluster_points]
    split.noise_points = int(len(thin_points) - sum(int(sizes[k]) for k in clusters))
    split.dropped_objects = max(0, len(clusters) - params.max_objects)
    clusters = clusters[: params.max_objects]
    # Every full-resolution point goes to the cluster of its nearest thinned point, if near.
    from scipy.spatial import cKDTree

    distance, nearest = cKDTree(thin_points).query(points[kept_rows])
    full_labels = np.where(distance <= params.cluster_distance, labels[nearest], -1)
    members = [kept_rows[full_labels == k] for k in clusters]
    members.sort(key=lambda rows: float(np.median(points[rows, 0] / points[rows, 2])))
    for index, rows in enumerate(members):
        split.objects.append(SceneObject(object_id(view_id, index), points[rows],
                                         _normals_towards_camera(points[rows]), finite[rows]))
    return split


def support_plane(points: np.ndarray, params: SceneParams) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC's largest plane (unit normal, d) and its inliers, refitted to them by least
    squares. Seeded numpy, not open3d's segment_plane: that one runs its trials on several
    threads and gives a slightly different plane from call to call, seed or not."""
    rng = np.random.default_rng(params.seed)
    samples = points[rng.integers(len(points), size=(params.plane_iterations, 3))]
    normals = np.cross(samples[:, 1] - samples[:, 0], samples[:, 2] - samples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    valid = lengths > 1e-12
    normals, anchors = normals[valid] / lengths[valid, None], samples[valid, 0]
    if not len(normals):
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=np.int64)
    # Hypotheses scored on a fixed subset; the best on every point.
    scored = points[rng.permutation(len(points))[:SCORE_POINTS]]
    best, best_count = 0, -1
    for start in range(0, len(normals), 256):
        chunk = slice(start, start + 256)
        offsets = -np.einsum("ij,ij->i", normals[chunk], anchors[chunk])
        counts = (np.abs(scored @ normals[chunk].T + offsets) <= params.plane_distance).sum(axis=0)
        if counts.max() > best_count:
            best, best_count = start + int(np.argmax(counts)), int(counts.max())
    normal, offset = normals[best], -float(normals[best] @ anchors[best])
    inliers = np.flatnonzero(np.abs(points @ normal + offset) <= params.plane_distance)
    if len(inliers) >= 3:
        centre = points[inliers].mean(axis=0)
        refit = np.linalg.svd(points[inliers] - centre, full_matrices=False)[2][2]
        normal, offset = refit, -float(refit @ centre)
        inliers = np.flatnonzero(np.abs(points @ normal + offset) <= params.plane_distance)
    return np.append(normal, offset), inliers


def _normals_towards_camera(points: np.ndarray, neighbours: int = 20) -> np.ndarray:
    """Normals from each point's neighbours, turned towards the camera at the origin."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(min(neighbours, max(len(points) - 1, 3))))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    normals = np.asarray(cloud.normals)
    if normals.shape != points.shape:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "normals could not be estimated for an object")
    return normals


@dataclass
class MeshedObject:
    found: SceneObject
    mesh: ObjectMesh | None  # None: meshing failed (error says why)
    error: GbcError | None
    seconds: float


def mesh_seen_sides(split: SceneSplit, params: CloudToMeshParams,
                    scene: SceneParams = DEFAULT_PARAMS) -> Iterator[MeshedObject]:
    """Each object of the split meshed from the side the camera saw, one at a time (a
    caller passes each on while the next is meshed), its id carried on: from
    the pixel grid of an organized view (`scene.grid_mesh`, `gbc_segmentation.depth_mesh`),
    else by `cloud_to_mesh`; each mesh's viewpoint is the camera (the optical frame's
    origin). A seen side is open by nature: its boundary is the silhouette,
    not a hole in a wall too thin for the noise, so the offset reconstruction is left out.
    With the split's camera pose, each object (points, normals, mesh, viewpoint) is moved
    into the view's frame."""
    from gbc_segmentation.cloud import cloud_to_mesh
    from gbc_segmentation.depth_mesh import grid_mesh, pixel_footprint

    seen_side = dataclasses.replace(params, outward_offset=0.0)
    on_grid = scene.grid_mesh and split.grid is not None
    footprint = None
    for found in split.objects:
        started = time.perf_counter()
        try:
            if on_grid:
                footprint = footprint or pixel_footprint(split.grid)
                mesh = grid_mesh(split.grid, found.indices, scene.grid_max_vertices,
                                 scene.grid_max_edge_pixels, scene.grid_smoothing, footprint)
            else:
                mesh = cloud_to_mesh(found.points, found.normals, seen_side)
            mesh.object_id = found.object_id
            mesh.viewpoint = np.zeros(3)  # seen from the camera at the optical frame's origin
        except GbcError as error:
            meshed = MeshedObject(found, None, error, time.perf_counter() - started)
        else:
            meshed = MeshedObject(found, mesh, None, time.perf_counter() - started)
        if split.camera_pose is not None:
            _place_meshed(meshed, split.camera_pose)
        yield meshed


def _place_meshed(meshed: MeshedObject, camera_pose: CameraPose) -> None:
    """The meshed object (its points, normals, mesh and viewpoint) moved from the optical
    frame into the view's frame."""
    rotation, translation = camera_pose
    found = meshed.found
    # A new SceneObject: the split's own stay in the optical frame (meshing it again, or
    # reading it after a cancelled loop, sees one frame).
    meshed.found = dataclasses.replace(found, points=found.points @ rotation.T + translation,
                                       normals=found.normals @ rotation.T)
    if meshed.mesh is not None:
        meshed.mesh = placed(meshed.mesh, rotation, translation)
