"""Segmentation accuracy (1 - Rand index, handle IoU) on procedural and real objects, through
meshes and through point clouds, and segmentation time against vertex count."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dev_set import DEV_SEEDS, SECOND_DEV_SEEDS
from timing import median_time, peak_python_memory

from gbc_common.geometry import sample_surface
from gbc_common.metrics import best_part_iou, rand_error
from gbc_objects.catalog import catalog, make_object, shared_objects
from gbc_segmentation import CloudToMeshParams, SegmentationParams, segment
from gbc_segmentation.cloud import (
    OFFSET_MAX_BOUNDARY_SHARE,
    OFFSET_MIN_OPEN_BOUNDARY,
    _mesh_cloud,
    estimate_outward_normals,
)

TITLE = "Segmentation (gbc_segmentation)"
SEEDS = (0, 1, 2)
SPEED_SIZES = (629, 1725, 7613, 30000, 90000, 180000)
CLOUD_NOISE = 0.005  # Gaussian noise, fraction of the bounding-box diagonal
DEV_CLOUD_SEED = 1000  # first sampling seed of the development clouds


def tree_oriented_normals(cloud, neighbours: int) -> np.ndarray:
    """Unit normals of an open3d cloud, their signs propagated along a minimum spanning tree
    of tangent planes (open3d's consistent orientation), most of them turned outwards: the
    orientation that the visibility one (the default) is compared with."""
    import open3d as o3d

    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(neighbours))
    cloud.orient_normals_consistent_tangent_plane(neighbours)
    oriented = np.asarray(cloud.normals)
    points = np.asarray(cloud.points)
    # The tree fixes relative signs only.
    if np.einsum("ij,ij->", oriented, points - points.mean(axis=0)) < 0:
        oriented = -oriented
    return oriented


@dataclass(frozen=True)
class Meshing:
    """How a variant meshes a cloud: cloud_to_mesh's parameters, and two choices that are no
    parameter of it: normals oriented along a tree, and the offset surface wherever it is no
    more holed than the plain one (tried whatever the plain surface's open boundary)."""

    params: CloudToMeshParams = field(default_factory=CloudToMeshParams)
    tree_normals: bool = False
    always_offset: bool = False

    def mesh(self, points: np.ndarray, normals: np.ndarray | None):
        import open3d as o3d

        if normals is None and self.tree_normals:
            cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
            normals = tree_oriented_normals(cloud, self.params.normal_neighbours)
        rule = (0.0, 1.0) if self.always_offset else (OFFSET_MIN_OPEN_BOUNDARY, OFFSET_MAX_BOUNDARY_SHARE)
        return _mesh_cloud(points, normals, self.params, None, *rule)


# Point-cloud variants, each one change from the defaults: key -> (what changes, meshing,
# segmentation params). The ablation scores each on the benchmark clouds, the development
# table on the development clouds.
CLOUD_VARIANTS = {
    "tree_oriented": ("normals oriented along a tree", Meshing(tree_normals=True), SegmentationParams()),
    "twenty_neighbours": ("normals from 20 neighbours",
                          Meshing(CloudToMeshParams(normal_neighbours=20)), SegmentationParams()),
    "no_convex_merge": ("segmented without the convex-union merge", Meshing(),
                        SegmentationParams(convex_merge_depth=0.0)),
    "no_offset": ("plain surface only, no offset retry where it is holed",
                  Meshing(CloudToMeshParams(outward_offset=0.0)), SegmentationParams()),
    "always_offset": ("surface from the offset points wherever it is no more holed",
                      Meshing(always_offset=True), SegmentationParams()),
    "hyperbolic_005_concave_002": ("boundary thresholds hyperbolic 0.05, concave 0.02", Meshing(),
                                   SegmentationParams(hyperbolic_threshold=0.05, concave_threshold=0.02)),
}
# The second development set (other objects and samples) scores the default against these.
SECOND_DEV_CLOUD_SEED = 1500
SECOND_DEV_VARIANTS = ("hyperbolic_005_concave_002",)


def reconstructed_handle_iou(labelled, result) -> float:
    """Handle IoU of a segmented reconstruction, its labels carried to the ground-truth faces
    by nearest face centroid."""
    mesh = result.mesh
    truth_centres = labelled.mesh.vertices[labelled.mesh.faces].mean(axis=1)
    _, nearest = cKDTree(mesh.vertices[mesh.faces].mean(axis=1)).query(truth_centres)
    return best_part_iou(result.face_labels[nearest], labelled.handle_face_mask())


def objects(quick: bool, report) -> list:
    result = []
    for seed in SEEDS[:1] if quick else SEEDS:
        for name in catalog():
            result.append(make_object(name, seed))
    report.progress(f"{len(result)} procedural objects built")
    return result + shared_objects()


def sampled_cloud(labelled, index: int, noise_fraction: float):
    """Object `index`'s benchmark cloud: 2,000-20,000 samples and noise from seed `index`,
    so every variant sees the same points (before noise) as the headline run."""
    rng = np.random.default_rng(index)
    count = int(rng.integers(2000, 20001))
    samples = sample_surface(labelled.mesh, count, seed=index)
    noise = noise_fraction * labelled.mesh.bounding_box_diagonal()
    return samples.points + rng.normal(0.0, 1.0, samples.points.shape) * noise, samples.normals


def cloud_results(
    library: list,
    noise_fraction: float,
    true_normals: bool,
    report,
    meshing=None,
    first_seed=0,
    segmentation=None,
):
    """Per-object rows and handle IoUs through `cloud_to_mesh` (default or `meshing`) and
    `segment` (default or `segmentation`); object i's cloud is drawn from seed first_seed + i."""
    rows, ious = [], []
    for index, labelled in enumerate(library):
        points, normals = sampled_cloud(labelled, first_seed + index, noise_fraction)
        start = time.perf_counter()
        mesh = (meshing or Meshing()).mesh(points, normals if true_normals else None)
        seconds = time.perf_counter() - start
        result = segment(mesh, segmentation or SegmentationParams())
        iou = reconstructed_handle_iou(labelled, result)
        ious.append(iou)
        rows.append([labelled.mesh.object_id, len(points), mesh.vertex_count, len(result.parts), iou,
                     seconds])
        report.progress(f"cloud {index + 1}/{len(library)} {labelled.mesh.object_id}: {iou:.2f}")
    return rows, np.array(ious)


def cloud_loss_ablation(library: list, cloud_ious: np.ndarray, mesh_ious: np.ndarray, report) -> None:
    """Where the point-cloud shortfall comes from and what each default contributes: the same
    samples with each of CLOUD_VARIANTS, without noise (default, tree-oriented normals, with
    and without the offset retry) and with the true normals, against the meshes themselves."""
    rows = [["mesh itself (no cloud)", float(np.mean(mesh_ious >= 0.7)), float(np.mean(mesh_ious))]]
    results = {"mesh": rows[0][1]}
    cases = [("headline", "cloud, noise 0.5 %, estimated normals (headline)", CLOUD_NOISE, False,
              None, None)]
    cases += [(key, f"cloud, noise 0.5 %, {label}", CLOUD_NOISE, False, meshing, segmentation)
              for key, (label, meshing, segmentation) in CLOUD_VARIANTS.items()]
    cases.append(("no_noise", "cloud, no noise, estimated normals", 0.0, False, None, None))
    for key in ("tree_oriented", "no_offset", "always_offset"):
        label, meshing, _ = CLOUD_VARIANTS[key]
        cases.append((f"no_noise_{key}", f"cloud, no noise, {label}", 0.0, False, meshing, None))
    cases.append(("true_normals", "cloud, noise 0.5 %, true normals", CLOUD_NOISE, True, None, None))
    for key, label, noise, true_normals, meshing, segmentation in cases:
        if key == "headline":
            ious = cloud_ious
        else:
            report.progress(f"cloud ablation: {label}")
            _, ious = cloud_results(library, noise, true_normals, report, meshing,
                                    segmentation=segmentation)
        rows.append([label, float(np.mean(ious >= 0.7)), float(np.mean(ious))])
        results[key] = rows[-1][1]
    report.result("cloud_ablation_handle_iou_ge_0.7", results)
    report.table(["input", "handle IoU >= 0.7 (share)", "mean handle IoU"], rows,
                 caption="Point-cloud ablation (same objects and samples)")


def normal_orientation(library: list, report) -> None:
    """Share of estimated normals on the outward side (true sampled normal), visibility
    against tree orientation, on the benchmark clouds with and without noise."""
    import open3d as o3d

    neighbours = CloudToMeshParams().normal_neighbours
    orientations = {"visibility": lambda cloud: estimate_outward_normals(cloud),
                    "tree": lambda cloud: tree_oriented_normals(cloud, neighbours)}
    rows, results = [], {}
    for noise, noise_label in ((CLOUD_NOISE, "0.5 %"), (0.0, "none")):
        shares = {"visibility": [], "tree": []}
        seconds = {"visibility": [], "tree": []}
        for index, labelled in enumerate(library):
            points, truth = sampled_cloud(labelled, index, noise)
            for method, orient in orientations.items():
                cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
                start = time.perf_counter()
                normals = orient(cloud)
                seconds[method].append(time.perf_counter() - start)
                shares[method].append(float(np.mean(np.einsum("ij,ij->i", normals, truth) > 0)))
        visibility, tree = np.array(shares["visibility"]), np.array(shares["tree"])
        rows.append([noise_label, float(np.median(tree)), float(np.median(visibility)),
                     int(np.sum(tree < 0.9)), int(np.sum(visibility < 0.9)),
                     float(np.median(seconds["tree"])), float(np.median(seconds["visibility"]))])
        results[noise_label] = {"tree_median": rows[-1][1], "visibility_median": rows[-1][2],
                                "tree_s": rows[-1][5], "visibility_s": rows[-1][6]}
        report.progress(f"normal orientation, noise {noise_label}: {rows[-1][1]:.3f} -> {rows[-1][2]:.3f}")
    report.table(
        ["noise", "outward share, tree (median)", "outward share, visibility (median)",
         "objects < 90 % outward, tree", "objects < 90 % outward, visibility",
         "time s, tree (median)", "time s, visibility (median)"],
        rows,
        caption=f"Normal orientation on the benchmark clouds ({len(library)} objects)",
    )
    report.result("normal_orientation_outward_share", results)


def variants_on_dev(report) -> None:
    """The defaults against one change each (CLOUD_VARIANTS), scored on a development set of
    clouds (catalogue objects at DEV_SEEDS): the basis on which the point-cloud defaults
    (visibility orientation, 30 normal neighbours, the convex-union merge, the offset retry
    where the surface is holed) were chosen. The boundary thresholds were chosen on both
    development sets together (SECOND_DEV_SEEDS too): the middle of the range of
    hyperbolic 0.025-0.035 and concave 0.0225-0.03 that scored best on them."""
    variants = {"default": ("default", Meshing(), SegmentationParams()), **CLOUD_VARIANTS}
    dev_table(report, "development clouds", DEV_SEEDS, DEV_CLOUD_SEED, variants,
              "dev_cloud_handle_iou_ge_0.7")
    second = {key: variants[key] for key in ("default", *SECOND_DEV_VARIANTS)}
    dev_table(report, "second development clouds", SECOND_DEV_SEEDS, SECOND_DEV_CLOUD_SEED,
              second, "second_dev_cloud_handle_iou_ge_0.7")


def dev_table(report, name: str, seeds: tuple, first_seed: int, variants: dict, result: str) -> None:
    """One table row (handles found) per variant on the catalogue objects at `seeds`."""
    library = [make_object(object_name, seed) for seed in seeds for object_name in catalog()]
    rows, results = [], {}
    for key, (label, meshing, segmentation) in variants.items():
        report.progress(f"{name}, {label}")
        _, ious = cloud_results(library, CLOUD_NOISE, False, report, meshing, first_seed,
                                segmentation)
        found = int(np.sum(ious >= 0.7))
        rows.append([label, f"{found}/{len(library)}"])
        results[key] = found / len(library)
    report.table(["variant", "handle IoU >= 0.7"], rows,
                 caption=f"{name.capitalize()} ({len(library)} catalogue objects at seeds "
                 f"{seeds}, noise 0.5 %)")
    report.result(result, results)


def run(report) -> None:
    library = objects(report.quick, report)
    rows, errors, ious = [], [], []
    for labelled in library:
        seconds = median_time(lambda m=labelled.mesh: segment(m), repeats=1, warmup=0)
        result = segment(labelled.mesh)
        error = rand_error(result.face_labels, labelled.face_part)
        iou = best_part_iou(result.face_labels, labelled.handle_face_mask())
        errors.append(error)
        ious.append(iou)
        rows.append([labelled.mesh.object_id, labelled.mesh.vertex_count, len(labelled.part_names),
                     len(result.parts), error, iou, seconds])
    errors, ious = np.array(errors), np.array(ious)
    report.progress(f"meshes: mean 1-RI {errors.mean():.3f}")
    report.text(
        f"**Meshes** ({len(library)} objects: {len(library) - 5} procedural from "
        f"`gbc_objects` with seeds {SEEDS[:1] if report.quick else SEEDS}, plus the 5 "
        "real meshes of shared/data/objects). Targets: mean 1 - RI <= 0.10; handle IoU >= 0.8 "
        f"on >= 90 %. Measured: mean 1 - RI **{errors.mean():.3f}**, handle IoU >= 0.8 on "
        f"**{100 * np.mean(ious >= 0.8):.0f} %** (median IoU {np.median(ious):.3f})."
    )
    report.table(["object", "vertices", "GT parts", "parts", "1 - RI", "handle IoU", "time s"],
                 rows, caption="Per object, mesh input")
    report.result("mesh_mean_rand_error", float(errors.mean()))
    report.result("mesh_handle_iou_ge_0.8", float(np.mean(ious >= 0.8)))
    report.result("mesh_objects", len(library))

    cloud_library = library[::3] if report.quick else library
    cloud_rows, cloud_ious = cloud_results(cloud_library, CLOUD_NOISE, False, report)
    report.text(
        f"**Point clouds** ({len(cloud_library)} objects; 2,000-20,000 surface samples, "
        "Gaussian noise 0.5 % of the bounding-box diagonal, no normals; `cloud_to_mesh` then "
        "`segment`; predicted labels mapped to ground-truth faces by nearest face centroid). "
        f"Target: handle IoU >= 0.7 on >= 80 %. Measured: **{100 * np.mean(cloud_ious >= 0.7):.1f} % "
        f"({int(np.sum(cloud_ious >= 0.7))}/{len(cloud_ious)})**."
    )
    report.table(["object", "points", "mesh vertices", "parts", "handle IoU", "cloud_to_mesh s"],
                 cloud_rows, caption="Per object, point-cloud input (one timed run each)")
    mesh_seconds = [row[-1] for row in cloud_rows]
    report.text(
        f"`cloud_to_mesh` time per cloud: median {np.median(mesh_seconds):.2f} s, "
        f"max {max(mesh_seconds):.2f} s."
    )
    report.result("cloud_to_mesh_median_s", float(np.median(mesh_seconds)))
    report.result("cloud_handle_iou_ge_0.7", float(np.mean(cloud_ious >= 0.7)))
    cloud_loss_ablation(cloud_library, cloud_ious, ious, report)
    normal_orientation(cloud_library, report)
    if not report.quick:
        variants_on_dev(report)

    speed_rows = []
    sizes = SPEED_SIZES[:4] if report.quick else SPEED_SIZES
    for target in sizes:
        mesh = make_object("mug", 0, target).mesh
        seconds = median_time(lambda m=mesh: segment(m), repeats=3 if target > 50000 else 5)
        speed_rows.append([mesh.vertex_count, mesh.face_count, seconds])
        report.progress(f"speed {mesh.vertex_count} vertices: {seconds:.3f} s")
    _, peak = peak_python_memory(lambda m=mesh: segment(m))
    report.table(["vertices", "faces", "median time s"], speed_rows,
                 caption="Segmentation time against vertex count (mug_0; targets <= 0.1 s at "
                 "7,613 vertices, <= 3 s at ~180,000)")
    report.text(f"Peak Python memory at {mesh.vertex_count} vertices: {peak / 2**20:.0f} MiB.")
    report.result("speed", [{"vertices": r[0], "seconds": r[2]} for r in speed_rows])
    report.result("peak_memory_mib_largest", peak / 2**20)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(5, 3.5))
    axes.loglog([r[0] for r in speed_rows], [r[2] for r in speed_rows], "o-")
    axes.axhline(0.1, color="grey", linestyle=":")
    axes.axhline(3.0, color="grey", linestyle=":")
    axes.set_xlabel("vertices")
    axes.set_ylabel("segmentation time (s)")
    axes.set_title("segment() on mug_0")
    figure.tight_layout()
    figure.savefig(report.plot_path("time_vs_vertices"))
    plt.close(figure)
