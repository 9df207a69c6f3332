"""Grasping from one depth view: objects on a table, each seen once by a noisy depth camera.

Views: every object stands on a table (gbc_objects.views) and is seen from VIEWS camera
poses around and above it (two elevations), CAMERA intrinsics, with the structured-light
noise of `DepthNoise` (axial sigma growing with depth squared, edge and grazing dropouts,
millimetre quantisation); scenes of 2-4 objects the same way. The view's points, in the
camera's optical frame, go through `gbc_tools.view_pipeline` (support plane and objects
split, each object meshed from its seen side, then segmentation to a Franka jaw grasp).

Per object and view, against the object's true mesh placed where it stood:
- handle right: the chosen part's faces lie mostly (>= 50 %) on true handle faces, read
  through the nearest seen point's true face; counted over the views that see at least
  HANDLE_VISIBLE pixels of the handle ("a person could see the handle");
- contacts on the true surface: every contact within CONTACT_TOLERANCE of the true mesh;
- force closure on the true mesh: the contacts moved to their nearest true-surface points,
  with the true normals, re-checked by the LP (soft pads);
- time per object view: split share plus meshing and the pipeline;
- simulated hold: the best grasp, moved from the camera's frame to the table's, simulated
  on the object's true mesh (gbc_physics, the physics benchmark's protocol and defaults:
  lift and shake, six gravity directions), outside the timing.
Against, in the same run: the same pipeline on the complete mesh (the upper bound), and an
antipodal baseline on the raw view (the best-aligned pair of seen points whose normals
oppose within the friction cone and whose width fits the jaw).
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.camera import CameraIntrinsics

TITLE = "One depth view: objects on a table, seen once (issue 21)"
HAND = "franka_hand"
VIEWS = 8
CAMERA = CameraIntrinsics.from_fov(640, 480, 58.0)
HANDLE_VISIBLE = 100  # pixels of true handle faces a view must show to count for "handle right"
CONTACT_TOLERANCE = 0.002  # m
LIBRARY = ("mug", "jug", "pan", "saucepan", "kettle", "teapot", "hammer", "screwdriver", "knife",
           "spatula", "toothbrush", "wine_glass")
SCENES = (("mug", "hammer"), ("pan", "bottle", "spoon"), ("jug", "knife", "wine_glass", "toothbrush"))
SEED = 0


def _camera_distance(radius: float) -> float:
    """Far enough that the object fills about half the image's height."""
    return max(0.45, 2.2 * radius / np.tan(np.radians(21.0)))


def _true_surface(vertices: np.ndarray, faces: np.ndarray, camera_pose: np.ndarray):
    import trimesh

    inverse = np.linalg.inv(camera_pose)
    return trimesh.Trimesh(vertices @ inverse[:3, :3].T + inverse[:3, 3], faces, process=False)


def _true_checks(points: np.ndarray, surface, mu: float) -> tuple[bool, bool]:
    """(all contacts within CONTACT_TOLERANCE of the true surface, force-closure there)."""
    from gbc_grasp.closure import lp_force_closure
    from gbc_grasp.jaw_search import pad_torsion
    from gbc_grasp.soft_contact import soft_wrenches
    from gbc_hands import load_hand

    closest, distance, faces = surface.nearest.on_surface(points)
    normals = surface.face_normals[faces]
    centre = surface.vertices.mean(axis=0)
    length = float(np.linalg.norm(surface.vertices - centre, axis=1).max())
    wrenches = soft_wrenches(closest, normals, mu, 8, centre, length, pad_torsion(load_hand(HAND), mu))
    return bool(distance.max() <= CONTACT_TOLERANCE), bool(lp_force_closure(wrenches.reshape(-1, 6)))


def _simulated_hold(simulator, true_mesh, grasp, camera_pose: np.ndarray | None = None) -> bool:
    """Whether the best grasp holds the true object in the physics check."""
    from gbc_common.geometry import placed_grasp
    from gbc_physics import SimulationParams

    # The grasp is in the camera's optical frame; the true mesh stands in the table's.
    moved = grasp if camera_pose is None else placed_grasp(grasp, camera_pose[:3, :3], camera_pose[:3, 3])
    return bool(simulator.simulate(true_mesh, moved, SimulationParams()).held)


def _held_share(rows: list[dict]) -> str:
    """Simulated holds over the rows whose object the simulator takes (held None: an open
    surface, no mass to simulate: objects/pybullet_mug)."""
    return _share(bool(r["held"]) for r in rows if r["held"] is not None)


def _antipodal_baseline(points: np.ndarray, normals: np.ndarray, rng: np.random.Generator,
                        mu: float, aperture: float) -> np.ndarray | None:
    """The best-aligned antipodal pair of seen points (2, 3), or None."""
    cone = np.cos(np.arctan(mu))
    tree = cKDTree(points)
    best, best_score = None, -np.inf
    for i in rng.choice(len(points), min(300, len(points)), replace=False):
        near = np.array(tree.query_ball_point(points[i], aperture), dtype=np.int64)
        if near.size == 0:
            continue
        axis = points[near] - points[i]
        width = np.linalg.norm(axis, axis=1)
        ok = width > 0.005
        near, axis, width = near[ok], axis[ok], width[ok]
        axis /= width[:, None]
        # Pad i pushes along -normal_i, pad j along -normal_j: both along the axis, inside the cones.
        score = np.minimum(axis @ -normals[i], np.einsum("ij,ij->i", -axis, -normals[near]))
        if score.size and score.max() > best_score:
            best_score, best = float(score.max()), np.array([points[i], points[near[int(np.argmax(score))]]])
    return best if best_score >= cone else None


def _handle_right(item, view_faces: np.ndarray, handle_faces: set[int]) -> bool:
    segmented = item.result.segmented if item.result is not None else None
    if segmented is None or segmented.handle_part < 0:
        return False
    mesh = segmented.mesh
    chosen = segmented.part_faces(segmented.handle_part)  # seen faces (the hidden side is apart)
    if len(chosen) == 0:
        return False
    centroids = mesh.vertices[mesh.faces[chosen]].mean(axis=1)
    _, nearest = cKDTree(item.points).query(centroids)
    truth = view_faces[nearest]
    return bool(np.mean([f in handle_faces for f in truth]) >= 0.5)


def _objects(quick: bool):
    from gbc_objects import make_object
    from gbc_objects.catalog import default_shared_directory, shared_objects

    names = LIBRARY[:3] if quick else LIBRARY
    objects = [(f"library/{n}@{SEED}", make_object(n, seed=SEED)) for n in names]
    if default_shared_directory().is_dir() and not quick:
        objects += [(f"objects/{o.mesh.object_id}", o) for o in shared_objects()]
    return objects


def _run_view(placed, labelled, camera_pose, rng, config, simulator):
    """Render one view, run it, and score each object against its truth."""
    from gbc_common.camera import depth_to_points
    from gbc_common.model import ObjectMesh
    from gbc_hands import load_hand
    from gbc_objects.views import DepthNoise, render_view
    from gbc_physics.convex import is_closed_solid
    from gbc_tools.view_pipeline import run_view_pipeline

    view = render_view([(v, o.mesh.faces) for v, o in zip(placed, labelled, strict=True)], camera_pose,
                       CAMERA, DepthNoise(), rng)
    cloud = depth_to_points(view.depth, CAMERA)
    pixel_object = view.object_index.reshape(-1)  # the split's indices are pixel rows
    pixel_face = view.face_index.reshape(-1)
    started = time.perf_counter()
    result = run_view_pipeline(cloud, "view", config)
    wall = time.perf_counter() - started
    mu = config.grasp.friction_coefficient
    aperture = load_hand(HAND).spec.aperture[1]
    rows = []
    for index, labelled_object in enumerate(labelled):
        on_handle = np.isin(labelled_object.face_part, labelled_object.handle_labels)
        handle = set(np.flatnonzero(on_handle).tolist())
        seen = pixel_object == index
        simulable = is_closed_solid(placed[index], labelled_object.mesh.faces)
        row = {"seen_points": int(seen.sum()),
               "handle_pixels": int(sum(f in handle for f in pixel_face[seen])),
               "found": False, "grasp": False, "handle_right": False, "on_true": False, "fc_true": False,
               "held": False if simulable else None,
               "baseline_on_true": False, "baseline_fc_true": False, "baseline_on_handle": False}
        surface = _true_surface(placed[index], labelled_object.mesh.faces, camera_pose)
        # The object the split found for it: the one most of whose points are its.
        matches = [(np.mean(pixel_object[o.indices] == index), o) for o in result.objects]
        share, item = max(matches, key=lambda m: m[0], default=(0.0, None))
        if item is not None and share >= 0.5:
            row["found"] = True
            row["seconds"] = item.seconds + result.split_seconds / max(len(result.objects), 1)
            row["status"] = item.status.code.name
            row["message"] = item.status.message
            truth_faces = np.where(pixel_object[item.indices] == index, pixel_face[item.indices], -1)
            row["handle_right"] = _handle_right(item, truth_faces, handle)
            grasps = item.result.grasps if item.result is not None else None
            if item.status.success and grasps:
                contacts = np.array([c.position for c in grasps[0].contacts])
                row["grasp"] = True
                row["completed"] = not all(c.seen for c in grasps[0].contacts)
                row["on_true"], row["fc_true"] = _true_checks(contacts, surface, mu)
                if simulable:
                    true_mesh = ObjectMesh(placed[index], labelled_object.mesh.faces,
                                           labelled_object.mesh.object_id)
                    row["held"] = _simulated_hold(simulator, true_mesh, grasps[0], camera_pose)
            pair = _antipodal_baseline(item.points, item.normals, rng, mu, aperture)
            if pair is not None:
                row["baseline_on_true"], row["baseline_fc_true"] = _true_checks(pair, surface, mu)
                faces = surface.nearest.on_surface(pair)[2]
                row["baseline_on_handle"] = all(int(f) in handle for f in faces)
        rows.append(row)
    return rows, wall


def _complete_mesh_row(labelled, config, simulator) -> dict:
    """The same pipeline on the whole true mesh: the upper bound."""
    from gbc_physics.convex import is_closed_solid
    from gbc_tools.pipeline import run_pipeline

    started = time.perf_counter()
    result = run_pipeline(labelled.mesh, config)
    simulable = is_closed_solid(labelled.mesh.vertices, labelled.mesh.faces)
    row = {"seconds": time.perf_counter() - started, "grasp": bool(result.status.success and result.grasps),
           "handle_right": False, "held": False if simulable else None}
    if row["grasp"] and simulable:
        row["held"] = _simulated_hold(simulator, labelled.mesh, result.grasps[0])
    segmented = result.segmented
    if segmented is not None and segmented.handle_part >= 0:
        chosen = segmented.part_faces(segmented.handle_part)
        if len(chosen):
            on_handle = np.isin(labelled.face_part[chosen], labelled.handle_labels)
            row["handle_right"] = bool(on_handle.mean() >= 0.5)
    return row


def _share(values) -> str:
    values = list(values)
    return f"{100.0 * np.mean(values):.0f} % ({sum(values)}/{len(values)})" if values else "-"


def run(report) -> None:
    import dataclasses

    from gbc_grasp import GraspParams
    from gbc_objects import make_object
    from gbc_objects.views import camera_poses_around, place_on_table, scene_layout
    from gbc_physics import Simulator
    from gbc_tools.pipeline import PipelineConfig

    config = PipelineConfig(grasp=GraspParams(hand=HAND), seed=SEED)
    rng = np.random.default_rng(SEED)
    single, walls, upper = [], [], {}
    simulator = Simulator(cache_size=4)  # one true mesh per object (per scene: per object placed)
    objects = _objects(report.quick)
    for number, (name, labelled) in enumerate(objects, 1):
        report.progress(f"views: object {number}/{len(objects)} {name}")
        placed = place_on_table(labelled.mesh.vertices, 0.0, np.zeros(2))
        radius = float(np.linalg.norm(placed[:, :2], axis=1).max())
        target = np.array([0.0, 0.0, 0.5 * placed[:, 2].max()])
        for pose in camera_poses_around(target, _camera_distance(radius), VIEWS, rng=rng):
            rows, wall = _run_view([placed], [labelled], pose, rng, config, simulator)
            single += [{"object": name, **r} for r in rows]
            walls.append(wall)
        upper[name] = _complete_mesh_row(labelled, dataclasses.replace(config), simulator)
    scenes = []
    for number, names in enumerate(SCENES[:1] if report.quick else SCENES, 1):
        report.progress(f"views: scene {number} {'+'.join(names)}")
        labelled = [make_object(n, seed=SEED) for n in names]
        placed = scene_layout([o.mesh for o in labelled], rng)
        radius = max(float(np.linalg.norm(v[:, :2], axis=1).max()) for v in placed)
        target = np.array([0.0, 0.0, 0.05])
        for pose in camera_poses_around(target, _camera_distance(radius), VIEWS, rng=rng):
            rows, wall = _run_view(placed, labelled, pose, rng, config, simulator)
            scenes += [{"object": f"scene{number}/{n}", "objects_in_scene": len(names), **r}
                       for n, r in zip(names, rows, strict=True)]
    _report(report, single, scenes, upper, walls)


def _rows_for(rows: list[dict], label: str) -> list:
    visible = [r for r in rows if r["handle_pixels"] >= HANDLE_VISIBLE]
    grasped = [r for r in rows if r["grasp"]]
    seconds = [r["seconds"] for r in rows if "seconds" in r]
    return [
        label, len(rows), _share(r["found"] for r in rows),
        _share(r["handle_right"] for r in visible),
        _share(r["grasp"] for r in rows),
        _share(r["on_true"] for r in grasped), _share(r["fc_true"] for r in grasped),
        _share(r["fc_true"] and r["on_true"] for r in rows),
        _share(r["baseline_on_true"] and r["baseline_fc_true"] for r in rows),
        _held_share(grasped), _held_share(rows),
        f"{statistics.median(seconds):.2f}" if seconds else "-",
    ]


def _report(report, single: list[dict], scenes: list[dict], upper: dict, walls: list[float]) -> None:
    report.text(
        f"**{len(single)} single-object views ({len(upper)} objects x {VIEWS} poses, two elevations) and "
        f"{len(scenes)} object views in scenes of 2-4; {CAMERA.width}x{CAMERA.height} depth, "
        "structured-light noise (gbc_objects.views.DepthNoise). Hand: the Franka jaw. "
        f"Handle right over the views showing >= {HANDLE_VISIBLE} handle pixels; contacts within "
        f"{CONTACT_TOLERANCE * 1e3:.0f} mm of the true mesh and force closure re-checked there, over "
        "the views with a grasp; simulated hold: the best grasp on the true object in the physics "
        "check (docs/physics.md). Targets: handle right >= 80 %, "
        "contacts on the true surface >= 95 %, force closure on the true mesh >= 90 %, <= 0.5 s per "
        "object view.**")
    headers = ["views of", "object views", "object found", "handle right (handle visible)",
               "a grasp", "contacts on the true surface", "force closure on the true mesh",
               "grasp on true surface and force-closure (all views)",
               "antipodal baseline on the raw view: same (all views)",
               "simulated hold, Franka jaw (views with a grasp)", "simulated hold (all views)",
               "median s per object view"]
    report.table(headers, [_rows_for(single, "one object"), _rows_for(scenes, "scenes of 2-4")])
    by_side = []
    for label, completed in (("every contact on seen surface", False),
                             ("a contact on the completed hidden side", True)):
        grasped = [r for r in single + scenes if r["grasp"] and r.get("completed", False) == completed]
        by_side.append([label, len(grasped), _share(r["on_true"] for r in grasped),
                        _share(r["fc_true"] for r in grasped),
                        _share(r["on_true"] and r["fc_true"] for r in grasped), _held_share(grasped)])
    report.table(["best grasp", "views", "contacts on the true surface", "force closure on the true mesh",
                  "both", "simulated hold"], by_side,
                 caption="Where the best grasp's contacts lie (all object views): seen surface, or the "
                         "hidden side completed by the parts' superquadrics when the seen side gave no "
                         "grasp (planned with friction x grasp.hidden_side_friction_share).")
    upper_rows = list(upper.values())
    report.text(
        f"Upper bound, the same pipeline on each complete mesh: handle right "
        f"{_share(r['handle_right'] for r in upper_rows)}, a grasp {_share(r['grasp'] for r in upper_rows)}, "
        f"simulated hold {_held_share(upper_rows)}, "
        f"median {statistics.median(r['seconds'] for r in upper_rows):.2f} s per object. Median wall time "
        f"per single-object view (split, meshing, pipeline): {statistics.median(walls):.2f} s.")
    per_object = {}
    for row in single:
        per_object.setdefault(row["object"], []).append(row)
    table = []
    for name, rows in per_object.items():
        visible = [r for r in rows if r["handle_pixels"] >= HANDLE_VISIBLE]
        table.append([name, len(rows), _share(r["handle_right"] for r in visible),
                      _share(r["grasp"] for r in rows), _share(r["fc_true"] and r["on_true"] for r in rows),
                      _held_share(rows), {True: "yes", False: "no", None: "-"}[upper[name]["held"]],
                      "yes" if upper[name]["handle_right"] else "no",
                      ", ".join(sorted({r.get("status", "not found") for r in rows}))])
    report.table(["object", "views", "handle right (visible)", "grasp", "on true surface and force-closure",
                  "simulated hold", "complete mesh: held", "complete mesh: handle right", "statuses"], table,
                 caption="Per object (single-object views).")
    report.result("views", {"single": single, "scenes": scenes, "upper": upper, "walls": walls})
