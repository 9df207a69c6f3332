"""Simulated single depth-camera views of objects standing on a table.

For the benchmark of grasping from one depth view: objects are placed on a table
(`place_on_table`, `scene_layout`), cameras look at them from around and above
(`camera_poses_around`), and `render_view` ray-casts one depth image (open3d) with the
ground truth of every pixel (which object, which face) and, optionally, the noise of a
structured-light camera (`DepthNoise`). World frame: the table plane z = 0, z up. Camera
frame: ROS's optical frame (gbc_common.camera), depth along its z axis in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from gbc_common.camera import CameraIntrinsics, look_at
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh

TABLE = -1  # object_index of a pixel seeing the table
NOTHING = -2  # object_index of a pixel that reads nothing


def _rotated_about_z(vertices: np.ndarray, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(vertices, dtype=np.float64) @ rotation.T


def footprint(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """The x-y bounding circle of `vertices`: centre (the x-y bounding-box centre) and radius."""
    xy = np.asarray(vertices, dtype=np.float64)[:, :2]
    centre = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    return centre, float(np.linalg.norm(xy - centre, axis=1).max())


def place_on_table(vertices: np.ndarray, yaw: float, xy: np.ndarray) -> np.ndarray:
    """`vertices` turned by `yaw` (radians) about z, lowest point on z = 0, x-y box centre at `xy`."""
    turned = _rotated_about_z(vertices, yaw)
    centre, _ = footprint(turned)
    offset = np.array([xy[0] - centre[0], xy[1] - centre[1], -turned[:, 2].min()])
    return turned + offset


def _first_clear_distance(direction: np.ndarray, centres: list[np.ndarray], clearances: list[float]) -> float:
    """Smallest s >= 0 with |s direction - c| >= clearance for every centre c (direction unit)."""
    blocked = []
    for c, clearance in zip(centres, clearances, strict=True):
        along = float(direction @ c)
        disc = along**2 - float(c @ c) + clearance**2
        if disc > 0.0:
            blocked.append((along - np.sqrt(disc), along + np.sqrt(disc)))
    s = 0.0
    for low, high in sorted(blocked):  # s only grows, so one sweep in order of `low` suffices
        if low < s < high:
            s = high
    return s


def scene_layout(meshes: list[ObjectMesh], rng: np.random.Generator, gap: float = 0.03,
                 candidates: int = 12) -> list[np.ndarray]:
    """Placed vertices of `meshes` (typically 1-4) on the table, each at a random yaw.

    Footprints (x-y bounding circles) stay at least `gap` apart. The first object stands at
    the origin; each next one is pushed out from the origin along `candidates` random
    directions until clear, and the nearest of them is kept, so the scene stays compact.
    """
    if not meshes:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "scene_layout needs at least one object")
    if gap < 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"scene_layout gap {gap} must be >= 0")
    centres: list[np.ndarray] = []
    radii: list[float] = []
    placed = []
    for mesh in meshes:
        yaw = float(rng.uniform(0.0, 2.0 * np.pi))
        _, radius = footprint(_rotated_about_z(mesh.vertices, yaw))
        best = np.zeros(2)
        if centres:
            angles = rng.uniform(0.0, 2.0 * np.pi, size=candidates)
            clearances = [radius + r + gap for r in radii]
            options = []
            for angle in angles:
                direction = np.array([np.cos(angle), np.sin(angle)])
                options.append(_first_clear_distance(direction, centres, clearances) * direction)
            best = min(options, key=lambda p: float(np.linalg.norm(p)))
        placed.append(place_on_table(mesh.vertices, yaw, best))
        centres.append(best)
        radii.append(radius)
    return placed


def camera_poses_around(target: np.ndarray, distance: float, count: int = 8,
                        elevations_degrees: tuple[float, ...] = (30.0, 55.0),
                        rng: np.random.Generator | None = None) -> list[np.ndarray]:
    """`count` camera poses (4x4 world from optical, via look_at) at `distance` from `target`.

    Evenly spread in azimuth, elevations above the table taking turns from
    `elevations_degrees`, so the views cover the objects from around and above; with `rng`,
    each azimuth is jittered by up to a tenth of the spacing (they stay distinct).
    """
    if count < 1 or distance <= 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER,
                       f"camera_poses_around: count {count} must be >= 1 and distance {distance} > 0")
    if not elevations_degrees or not all(0.0 < e < 90.0 for e in elevations_degrees):
        raise GbcError(ErrorCode.INVALID_PARAMETER,
                       f"camera elevations {elevations_degrees} must be within (0, 90) degrees")
    target = np.asarray(target, dtype=np.float64)
    step = 2.0 * np.pi / count
    poses = []
    for i in range(count):
        azimuth = i * step + (0.0 if rng is None else float(rng.uniform(-0.1, 0.1)) * step)
        elevation = np.radians(elevations_degrees[i % len(elevations_degrees)])
        offset = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                           np.sin(elevation)])
        poses.append(look_at(target + distance * offset, target, np.array([0.0, 0.0, 1.0])))
    return poses


@dataclass(frozen=True)
class DepthNoise:
    """The errors of a structured-light depth camera (Kinect-like), applied in this order:

    - grazing: a surface seen at an incidence angle (between its normal and the ray) beyond
      `grazing_degrees` reads nothing (the projected pattern is lost);
    - edges: a pixel whose true depth differs by more than `edge_jump` metres from one of its
      4-neighbours (or has a neighbour that sees nothing) reads nothing with probability
      `edge_dropout` (the pattern is occluded or smeared across depth discontinuities);
    - axial noise: Gaussian with sigma(z) = a + b (z - 0.4)^2 metres (Nguyen, Izadi & Lovell,
      "Modeling Kinect sensor noise for improved 3D reconstruction and tracking", 3DIMPVT
      2012: a = 0.0012, b = 0.0019, fitted for 0.4-3 m and angles below about 60 degrees);
    - range: a reading outside [`min_range`, `max_range`] is nothing;
    - quantisation: depth rounded to `quantisation` metres (16UC1 millimetres); 0 leaves it.
    """

    a: float = 0.0012
    b: float = 0.0019
    edge_dropout: float = 0.5
    edge_jump: float = 0.02
    grazing_degrees: float = 75.0
    quantisation: float = 0.001
    min_range: float = 0.2
    max_range: float = 3.0

    def __post_init__(self) -> None:
        if min(self.a, self.b, self.edge_jump, self.quantisation, self.min_range) < 0 or not (
                0.0 <= self.edge_dropout <= 1.0 and 0.0 < self.grazing_degrees <= 90.0
                and self.min_range < self.max_range):
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"invalid depth noise model {self}")

    def sigma(self, z: np.ndarray | float) -> np.ndarray:
        """Axial standard deviation (metres) at depth `z` (metres)."""
        return self.a + self.b * (np.asarray(z, dtype=np.float64) - 0.4) ** 2

    def apply(self, depth: np.ndarray, incidence_cos: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Noisy copy of the true `depth` (H, W), NaN where nothing is read.

        `depth` is inf or NaN where the ray hits nothing; `incidence_cos` is |cos| of the
        incidence angle per pixel. Deterministic for the rng (one normal and one uniform
        draw per pixel, in that order).
        """
        depth = np.asarray(depth, dtype=np.float64)
        seen = np.isfinite(depth)
        noise = rng.standard_normal(depth.shape)
        chance = rng.random(depth.shape)
        filled = np.where(seen, depth, np.inf)
        with np.errstate(invalid="ignore"):  # inf - inf (both see nothing) is NaN: no jump
            down = np.abs(np.diff(filled, axis=0)) > self.edge_jump
            right = np.abs(np.diff(filled, axis=1)) > self.edge_jump
        edge = np.zeros(depth.shape, dtype=bool)
        edge[:-1] |= down
        edge[1:] |= down
        edge[:, :-1] |= right
        edge[:, 1:] |= right
        read = seen & (incidence_cos >= np.cos(np.radians(self.grazing_degrees)))
        read &= ~(edge & (chance < self.edge_dropout))
        noisy = np.where(read, depth + self.sigma(np.where(seen, depth, 0.0)) * noise, np.nan)
        with np.errstate(invalid="ignore"):
            noisy[(noisy < self.min_range) | (noisy > self.max_range)] = np.nan
        if self.quantisation > 0:
            noisy = np.round(noisy / self.quantisation) * self.quantisation
        return noisy


@dataclass
class DepthView:
    """One rendered depth image with its per-pixel ground truth.

    `depth` (H, W) float32 metres along the optical z axis, NaN where nothing is read;
    `object_index` (H, W) int32: index into the rendered objects, TABLE (-1) or NOTHING (-2);
    `face_index` (H, W) int64: the face of that object, -1 for the table or nothing;
    `camera_pose` 4x4 world from optical frame.
    """

    depth: np.ndarray
    object_index: np.ndarray
    face_index: np.ndarray
    camera_pose: np.ndarray
    intrinsics: CameraIntrinsics


def render_view(placed: list[tuple[np.ndarray, np.ndarray]], camera_pose: np.ndarray,
                intrinsics: CameraIntrinsics, noise: DepthNoise | None = None,
                rng: np.random.Generator | None = None, table_size: float = 1.5) -> DepthView:
    """Ray-cast the depth image of `placed` (world vertices, faces) objects on the table.

    The table is a `table_size` square at z = 0 centred at the origin. One ray per pixel
    centre from the camera origin. The ground truth (object, face) is noise-free, except that
    pixels the noise leaves unread become NOTHING. `rng` is needed only with `noise`.
    """
    if noise is not None and rng is None:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "render_view with noise needs an rng")
    camera_pose = np.asarray(camera_pose, dtype=np.float64)
    half = table_size / 2.0
    table = np.array([[-half, -half, 0.0], [half, -half, 0.0], [half, half, 0.0], [-half, half, 0.0]])
    scene = o3d.t.geometry.RaycastingScene()
    geometries = [(TABLE, table, np.array([[0, 1, 2], [0, 2, 3]]))]  # wound so the normal is +z
    geometries += [(index, vertices, faces) for index, (vertices, faces) in enumerate(placed)]
    index_of_geometry = np.full(len(geometries), NOTHING, dtype=np.int32)
    for index, vertices, faces in geometries:
        geometry = scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, dtype=np.float32)),
                                       o3d.core.Tensor(np.asarray(faces, dtype=np.uint32)))
        index_of_geometry[geometry] = index

    rays = intrinsics.rays().reshape(-1, 3)
    lengths = np.linalg.norm(rays, axis=1)
    directions = (rays / lengths[:, None]) @ camera_pose[:3, :3].T
    origins = np.broadcast_to(camera_pose[:3, 3], directions.shape)
    cast = scene.cast_rays(o3d.core.Tensor(np.hstack([origins, directions]).astype(np.float32)))
    t_hit = cast["t_hit"].numpy().astype(np.float64)
    geometry_ids = cast["geometry_ids"].numpy().astype(np.int64)
    primitive_ids = cast["primitive_ids"].numpy().astype(np.int64)
    normals = cast["primitive_normals"].numpy().astype(np.float64)

    hit = np.isfinite(t_hit)
    object_index = np.full(hit.shape, NOTHING, dtype=np.int32)
    object_index[hit] = index_of_geometry[geometry_ids[hit]]
    face_index = np.where(object_index >= 0, primitive_ids, -1)
    depth = np.where(hit, t_hit / lengths, np.nan)  # a unit ray's optical z is 1 / |ray|

    shape = (intrinsics.height, intrinsics.width)
    depth = depth.reshape(shape)
    if noise is not None:
        incidence_cos = np.abs(np.sum(normals * directions, axis=1)).reshape(shape)
        depth = noise.apply(depth, incidence_cos, rng)
    object_index = object_index.reshape(shape)
    object_index[~np.isfinite(depth)] = NOTHING
    face_index = face_index.reshape(shape)
    face_index[object_index < 0] = -1
    return DepthView(depth.astype(np.float32), object_index, face_index, camera_pose, intrinsics)
