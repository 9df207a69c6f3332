"""Parameters of segmentation and of point-cloud meshing (declared once, see gbc_common.params)."""

from __future__ import annotations

from dataclasses import dataclass

from gbc_common.params import SEED_MAX, StageParams, param


@dataclass(frozen=True)
class SegmentationParams(StageParams):
    """Section 4.1: features, boundary test, minima, plateau erosion, region merging."""

    radius_fraction: float = param(
        0.04,
        "feature neighbourhood radius as a fraction of the bounding-box diagonal "
        "(the multi-ring extent; relative to object size so any resolution cuts alike)",
        0.005,
        0.3,
    )
    samples_per_neighbourhood: float = param(
        20.0, "surface samples per neighbourhood disc used to pool the features", 8.0, 400.0
    )
    max_samples: int = param(
        12000, "upper bound on surface samples (caps time on very large objects)", 500, 1000000
    )
    max_samples_per_vertex: float = param(
        3.0,
        "upper bound on surface samples per mesh vertex: a coarse mesh carries no curvature "
        "finer than its vertices, more samples only re-sample its flat triangles (caps time on "
        "coarse meshes)",
        1.0,
        1000.0,
    )
    hyperbolic_threshold: float = param(
        0.03,
        "a face is hyperbolic (boundary) when Gaussian curvature x radius^2 < -this",
        0.0,
        10.0,
    )
    concave_threshold: float = param(
        0.025,
        "a face is concave (boundary) when its signed distance to the average plane, "
        "divided by the radius, exceeds this",
        0.0,
        1.0,
    )
    min_seed_fraction: float = param(
        0.005,
        "non-boundary regions smaller than this fraction of their component's area are "
        "not minima (they are eroded like plateaus)",
        0.0,
        0.5,
    )
    crease_penalty: float = param(
        30.0,
        "extra erosion cost of crossing a concave crease, in radii per 90 degrees of "
        "concave turning (makes plateau erosion stop at creases)",
        0.0,
        100.0,
    )
    min_part_fraction: float = param(
        0.01,
        "regions smaller than this fraction of their component's area are merged into "
        "the neighbour they share the longest boundary with",
        0.0,
        0.5,
    )
    crease_angle: float = param(
        15.0,
        "edges whose concave dihedral turning exceeds this many degrees are creases: they "
        "separate minima and count as concave boundary",
        5.0,
        180.0,
    )
    min_protrusion: float = param(
        0.15,
        "two regions merge unless they lie on opposite sides of the plane of their cut, "
        "each by at least this fraction of the cut's radius (a cavity floor lies in it)",
        0.0,
        10.0,
    )
    convex_merge_depth: float = param(
        0.005,
        "two regions merge when their union reaches at most this much deeper inside its "
        "convex hull than the deeper of the two alone, as a fraction of the bounding-box "
        "diagonal (together they are one convex part that scan noise split at bumps); "
        "0: off",
        0.0,
        1.0,
    )
    flat_union_ratio: float = param(
        0.3,
        "a union whose thinnest principal spread is below this times the middle one is a "
        "plate (pliers, a spatula): its convexity is judged by the outline of its rim in its "
        "own plane, since in 3-D nothing of a plate lies deeper inside its hull than its "
        "thickness; 0: always 3-D",
        0.0,
        1.0,
    )
    sharp_cut_share: float = param(
        0.7,
        "a cut with at least this share of its length on concave creases (crease_angle) "
        "is kept even when the union is nearly convex (a shallow ladle's bowl on its handle)",
        0.0,
        1.0,
    )
    max_vertices: int = param(
        1_000_000, "largest mesh accepted, in vertices: a larger one is refused (INVALID_INPUT) "
        "before any work, so one input cannot take the node's memory", 100, 100_000_000,
    )
    max_faces: int = param(
        2_000_000, "largest mesh accepted, in faces (refused like max_vertices)", 100, 200_000_000,
    )
    seed: int = param(0, "seed of the surface sampling that pools the features", 0, SEED_MAX)


@dataclass(frozen=True)
class CloudToMeshParams(StageParams):
    """Point cloud to object mesh (normal estimation, Poisson, trimming to the cloud)."""

    normal_neighbours: int = param(
        30, "neighbours used to estimate and orient normals", 5, 200
    )
    visibility_views: int = param(
        32,
        "viewpoints around the cloud; each point's normal turns towards those that see it "
        "(points none sees take the sign of their oriented neighbours): more views see deeper "
        "into cavities, each costs a hidden-point pass over the cloud",
        4,
        1000,
    )
    outward_offset: float = param(
        1.0,
        "where the surface comes out holed, a second reconstruction moves the points this "
        "many times the estimated scan noise outwards along their normals, so that the two "
        "sides of a wall about as thin as the noise stay apart instead of cancelling (holed "
        "pan walls); it is kept if it closed the holes, and grows the surface by as much. "
        "0: never",
        0.0,
        10.0,
    )
    poisson_depth: int = param(
        6,
        "coarse octree depth of the Poisson reconstruction, used when the fine one is too "
        "creased (6 smooths away scanner noise of about 0.5 % of the object's size)",
        5,
        12,
    )
    fine_poisson_depth: int = param(
        7,
        "finer octree depth tried first (keeps part junctions sharp); its surface is used "
        "unless noise made too many creases (max_crease_fraction); 0: only poisson_depth",
        0,
        12,
    )
    max_crease_fraction: float = param(
        0.058,
        "the fine-depth surface is rejected when more than this share of its edges are "
        "concave creases sharper than crease_angle (noise, not shape)",
        0.0,
        1.0,
    )
    crease_angle: float = param(
        15.0, "dihedral angle in degrees above which a concave edge counts as a crease", 1.0, 90.0
    )
    smoothing_iterations: int = param(
        20, "Taubin smoothing iterations on the reconstructed mesh (0: none)", 0, 500
    )
    max_distance_factor: float = param(
        2.5,
        "faces farther from the cloud than this many mean point spacings are removed "
        "(no balloon surfaces where there were no points)",
        0.5,
        50.0,
    )
    min_component_fraction: float = param(
        0.02,
        "connected pieces of the trimmed surface with less than this share of its area are "
        "dropped (trimming leaves islands that would each become a part)",
        0.0,
        0.5,
    )
    min_points: int = param(20, "fewest points accepted", 4, 1000000)
    max_points: int = param(
        1_000_000, "largest cloud accepted, in points: a larger one is refused (INVALID_INPUT) "
        "before any work", 100, 100_000_000,
    )
    seed: int = param(0, "seed for open3d's randomised steps", 0, SEED_MAX)


@dataclass(frozen=True)
class SceneParams(StageParams):
    """One depth view of a scene to the objects on its support (table) plane."""

    voxel_size: float = param(
        0.003, "points are thinned to one per cube of this side (m) before any fit (0: all)",
        0.0, 0.1,
    )
    plane_distance: float = param(
        0.008,
        "RANSAC inlier distance (m) of the support plane: about three times a structured-light "
        "camera's depth noise at 1.5 m", 0.0005, 0.1,
    )
    plane_iterations: int = param(1000, "RANSAC iterations for the support plane", 10, 100000)
    min_plane_share: float = param(
        0.05, "the support plane holds at least this share of the view's points, else the view "
        "has no table in it and every point is kept", 0.0, 1.0,
    )
    above_plane: float = param(
        0.01,
        "points nearer the plane than this (m), or under it, are the table: a little above "
        "plane_distance, so the table's noisy edge does not join the objects",
        0.0, 0.1,
    )
    cluster_distance: float = param(
        0.015, "DBSCAN neighbourhood (m): points nearer than this belong to one object", 0.001, 0.5,
    )
    min_cluster_points: int = param(
        60, "a cluster of fewer points (after thinning) is noise, not an object", 3, 1000000,
    )
    max_objects: int = param(16, "objects answered at most per view (the largest)", 1, 1000)
    grid_mesh: bool = param(
        False,
        "an organized view's objects are meshed from the pixel grid (neighbouring pixels joined, "
        "depth jumps cut: about 20 ms an object, but the handle is chosen less often right); "
        "off, or for an unorganized cloud: cloud_to_mesh's Poisson surface",
    )
    grid_max_vertices: int = param(
        4000, "the pixel grid is taken every k pixels, k the smallest that keeps an object's mesh "
        "within about this many vertices", 100, 1000000,
    )
    grid_max_edge_pixels: float = param(
        4.0, "a grid triangle with an edge longer than this many pixel footprints (at its depth, "
        "times the grid's step) spans a depth jump and is left out", 1.0, 100.0,
    )
    grid_smoothing: int = param(
        10, "iterations of Taubin smoothing (open3d) of a grid mesh's depth noise (0: none)", 0, 1000,
    )
    seed: int = param(0, "seed of the plane's RANSAC", 0, SEED_MAX)
