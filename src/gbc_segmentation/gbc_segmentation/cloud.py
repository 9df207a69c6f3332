"""Scanner front end: a point cloud (optionally with normals) to an object mesh, with open3d.

Normals are estimated from neighbours when missing and oriented outwards by visibility
(see gbc_segmentation.orientation). Screened Poisson reconstruction closes the surface; it
also invents surface where there were no points ("balloons"), so faces far from every input
point are trimmed off. Where the surface comes out holed (a wall about as thin as the
noise), it is rebuilt from points moved slightly outwards along their normals, and that
surface is kept if it closed the holes. A `deadline` is checked between these steps (each
viewpoint of the orientation, before and after each Poisson reconstruction, after trimming),
so a cancelled or timed-out request stops within one Poisson solve.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.extent import check_extent
from gbc_common.geometry import bounding_diagonal, unit_rows
from gbc_common.memory import release_freed_memory
from gbc_common.model import ObjectMesh
from gbc_segmentation.cleanup import open_boundary_length
from gbc_segmentation.orientation import orient_by_visibility
from gbc_segmentation.params import CloudToMeshParams

DEFAULT_PARAMS = CloudToMeshParams()
STAGE = "cloud_to_mesh"
# The offset reconstruction is tried only when the plain surface has at least this much open
# boundary, in bounding-box diagonals (holes, or a container's rim: a closed scan has none).
OFFSET_MIN_OPEN_BOUNDARY = 1.0
# It replaces the plain surface only when its open boundary is at most this share of the
# plain one's: it closed the holes. Elsewhere the offset thickens parts and moves junctions.
OFFSET_MAX_BOUNDARY_SHARE = 0.5


def _check_cloud(points: np.ndarray, normals: np.ndarray | None, params: CloudToMeshParams):
    try:
        points = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise GbcError(ErrorCode.INVALID_INPUT, f"points must be numbers: {error}") from None
    if points.ndim != 2 or points.shape[1] != 3:
        raise GbcError(ErrorCode.INVALID_INPUT, f"points must have shape (N, 3), got {points.shape}")
    if points.shape[0] > params.max_points:
        raise GbcError(ErrorCode.INVALID_INPUT, f"point cloud has {points.shape[0]} points, more than "
                       f"cloud_to_mesh.max_points = {params.max_points}: downsample it, or raise the limit")
    finite = np.isfinite(points).all(axis=1)
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64)
        if normals.shape != points.shape:
            raise GbcError(ErrorCode.INVALID_INPUT, "normals must have the same shape as points")
        finite &= np.isfinite(normals).all(axis=1)
        normals = normals[finite]
    points = points[finite]
    if points.shape[0] < params.min_points:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"point cloud has {points.shape[0]} finite points; at least {params.min_points} needed",
        )
    # Before any native code: open3d's Poisson segfaults on points spanning 1e38.
    check_extent(points, "point cloud")
    centred = points - points.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    if singular[1] <= 1e-9 * max(singular[0], 1e-300):
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "point cloud is collinear: no surface to mesh")
    if singular[2] <= 1e-6 * singular[0]:
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY, "point cloud is planar: it has no volume to enclose"
        )
    return points, normals


def _drop_small_components(vertices: np.ndarray, faces: np.ndarray, min_fraction: float) -> np.ndarray:
    """The faces of the connected pieces holding at least `min_fraction` of the area."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    component = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=len(faces))
    area = np.bincount(component, mesh.area_faces)
    return faces[area[component] >= min_fraction * area.sum()]


def estimate_outward_normals(
    cloud, params: CloudToMeshParams = DEFAULT_PARAMS, deadline: Deadline | None = None
) -> np.ndarray:
    """Unit normals of an open3d cloud from its neighbours, oriented outwards by visibility;
    GbcError(TIMEOUT or CANCELED, stage cloud_to_mesh) once `deadline` has expired."""
    import open3d as o3d

    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(params.normal_neighbours))
    return orient_by_visibility(
        cloud, params.visibility_views, params.normal_neighbours, deadline, stage=STAGE
    )


def cloud_to_mesh(
    points: np.ndarray,
    normals: np.ndarray | None = None,
    params: CloudToMeshParams = DEFAULT_PARAMS,
    deadline: Deadline | None = None,
) -> ObjectMesh:
    """Mesh the surface the points were sampled from (metres; the mesh is in metres too).

    Raises GbcError for too few, collinear or planar clouds, for points outside the sane
    range of gbc_common.extent (metres), and when nothing survives trimming;
    GbcError(TIMEOUT, or CANCELED once cancelled, stage "cloud_to_mesh") once `deadline`
    has expired (checked between steps: a Poisson solve itself runs to its end).
    """
    try:
        return _mesh_cloud(
            points, normals, params, deadline, OFFSET_MIN_OPEN_BOUNDARY, OFFSET_MAX_BOUNDARY_SHARE
        )
    finally:
        # Poisson's octrees are freed in many blocks that glibc keeps: a long-running node
        # grew by about 50 MB over 40 clouds without this, and not at all with it.
        release_freed_memory()


def _mesh_cloud(
    points: np.ndarray,
    normals: np.ndarray | None,
    params: CloudToMeshParams,
    deadline: Deadline | None,
    offset_min_open_boundary: float,
    offset_max_boundary_share: float,
) -> ObjectMesh:
    """cloud_to_mesh with the offset reconstruction's rule (OFFSET_MIN_OPEN_BOUNDARY,
    OFFSET_MAX_BOUNDARY_SHARE) given: the segmentation benchmark compares others."""
    import open3d as o3d

    params.validate()
    deadline = as_deadline(deadline)
    points, normals = _check_cloud(points, normals, params)
    deadline.check(STAGE)
    # open3d takes a signed 32-bit seed; the parameter spans uint32 (PlanGrasp.seed).
    o3d.utility.random.seed(params.seed % 2**31)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    spacing = float(np.mean(cKDTree(points).query(points, k=2)[0][:, 1]))
    if normals is None:
        normals = estimate_outward_normals(cloud, params, deadline)
    cloud.normals = o3d.utility.Vector3dVector(normals)
    plain = _reconstruct_at_best_depth(cloud, points, spacing, params, deadline)
    if params.outward_offset <= 0.0:
        return plain
    diagonal = bounding_diagonal(points)
    plain_boundary = open_boundary_length(plain.vertices, plain.faces) / diagonal
    if plain_boundary < offset_min_open_boundary:
        return plain
    cloud.points = o3d.utility.Vector3dVector(_offset_outwards(points, normals, params))
    try:
        offset = _reconstruct_at_best_depth(cloud, points, spacing, params, deadline)
    except GbcError as error:
        if error.code is not ErrorCode.DEGENERATE_GEOMETRY:  # a deadline's stop is no fallback
            raise
        return plain
    offset_boundary = open_boundary_length(offset.vertices, offset.faces) / diagonal
    return offset if offset_boundary <= offset_max_boundary_share * plain_boundary else plain


def _reconstruct_at_best_depth(
    cloud, points: np.ndarray, spacing: float, params: CloudToMeshParams, deadline: Deadline
) -> ObjectMesh:
    """The fine-depth surface unless it is too creased, else the coarse one."""
    if params.fine_poisson_depth > params.poisson_depth:
        # A finer octree keeps the creases at part junctions sharp, but where noise is
        # comparable to a wall's thickness it turns the surface into spurious creases; then
        # the coarse depth is used.
        try:
            fine = _reconstruct(cloud, points, spacing, params.fine_poisson_depth, params, deadline)
        except GbcError as error:
            if error.code is not ErrorCode.DEGENERATE_GEOMETRY:
                raise
            fine = None
        if fine is not None and (
            _crease_fraction(fine, params.crease_angle) <= params.max_crease_fraction
        ):
            return fine
    return _reconstruct(cloud, points, spacing, params.poisson_depth, params, deadline)


def _offset_outwards(
    points: np.ndarray, normals: np.ndarray, params: CloudToMeshParams
) -> np.ndarray:
    """The points moved `outward_offset` x the scan noise along their normals.

    Where a wall or handle is about as thin as the scan noise, the points of its two sides
    interleave with opposite normals and Poisson's gradient field cancels there: holed pan
    walls, broken bucket bails. Pulled apart, the two sides enclose a thin solid. Trimming
    still measures distances to the points as scanned.
    """
    unit = unit_rows(normals)
    return points + params.outward_offset * scan_noise(points, unit, params.normal_neighbours) * unit


def scan_noise(points: np.ndarray, normals: np.ndarray, neighbours: int) -> float:
    """Standard deviation of the points about their surface: the spread of each point's
    distance along its normal to the centroid of its same-facing neighbours.

    Neighbours facing the other way lie on the far side of a thin wall; counting them would
    report the wall's thickness as noise. The median absolute deviation ignores both the
    curvature's constant bias and edges and corners.
    """
    count = min(neighbours + 1, points.shape[0])
    _, near = cKDTree(points).query(points, k=count)
    near = near[:, 1:]
    same_side = np.einsum("ij,ikj->ik", normals, normals[near]) > 0.5
    weight = same_side / np.maximum(same_side.sum(axis=1, keepdims=True), 1)
    centroid = np.einsum("ik,ikj->ij", weight, points[near])
    height = np.einsum("ij,ij->i", points - centroid, normals)[same_side.any(axis=1)]
    if height.size == 0:
        return 0.0
    # 1.4826 x the median absolute deviation estimates a Gaussian's standard deviation.
    return 1.4826 * float(np.median(np.abs(height - np.median(height))))


def _crease_fraction(mesh: ObjectMesh, angle_degrees: float) -> float:
    """Share of interior edges that are concave creases sharper than `angle_degrees`."""
    import trimesh

    surface = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    angles = surface.face_adjacency_angles
    if angles.size == 0:
        return 1.0
    concave = ~surface.face_adjacency_convex
    return float(np.mean((angles > np.radians(angle_degrees)) & concave))


def _reconstruct(
    cloud, points: np.ndarray, spacing: float, depth: int, params: CloudToMeshParams,
    deadline: Deadline,
) -> ObjectMesh:
    """Poisson surface at `depth`, trimmed to the cloud, islands dropped, Taubin-smoothed."""
    import open3d as o3d

    deadline.check(STAGE)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        poisson, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
            cloud, depth=depth, linear_fit=True, n_threads=1  # deterministic
        )
    deadline.check(STAGE)
    vertices = np.asarray(poisson.vertices)
    faces = np.asarray(poisson.triangles, dtype=np.int64)
    if faces.shape[0] == 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "Poisson reconstruction produced no surface")
    distance, _ = cKDTree(points).query(vertices[faces].mean(axis=1))
    faces = faces[distance <= params.max_distance_factor * spacing]
    if faces.shape[0] == 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "no reconstructed surface lies near the cloud")
    faces = _drop_small_components(vertices, faces, params.min_component_fraction)
    deadline.check(STAGE)
    used, inverse = np.unique(faces.reshape(-1), return_inverse=True)
    trimmed = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(vertices[used]),
        o3d.utility.Vector3iVector(inverse.reshape(-1, 3).astype(np.int32)),
    )
    if params.smoothing_iterations:
        # Scanner noise makes sharp little dents that look like creases; Taubin smoothing
        # removes them without shrinking the surface.
        trimmed = trimmed.filter_smooth_taubin(number_of_iterations=params.smoothing_iterations)
    return ObjectMesh(
        vertices=np.asarray(trimmed.vertices), faces=np.asarray(trimmed.triangles, dtype=np.int64)
    )
