"""Segmentation: accuracy on labelled objects, invariance, ordering and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_common.errors import GbcError
from gbc_common.geometry import face_areas
from gbc_common.metrics import best_part_iou, rand_error
from gbc_common.model import ObjectMesh
from gbc_objects.catalog import make_object
from gbc_segmentation import SegmentationParams, segment, vertex_labels
from gbc_segmentation.features import surface_features
from gbc_segmentation.regions import _protrusions, hull_depth


@pytest.mark.parametrize("vertices", [629, 6000])
def test_mug_handle_found_at_low_and_high_resolution(vertices):
    labelled = make_object("mug", 0, vertices)
    result = segment(labelled.mesh)
    assert rand_error(result.face_labels, labelled.face_part) < 0.05
    assert best_part_iou(result.face_labels, labelled.handle_face_mask()) > 0.9


def test_output_contract_and_order():
    labelled = make_object("teapot", 0, 1500)
    mesh = labelled.mesh
    result = segment(mesh)
    assert result.mesh is mesh
    assert result.face_labels.shape == (mesh.face_count,)
    labels = sorted(set(result.face_labels.tolist()))
    assert labels == list(range(len(result.parts)))
    areas = face_areas(mesh)
    for part in result.parts:
        assert part.face_count == int(np.sum(result.face_labels == part.label))
        assert part.area == pytest.approx(areas[result.face_labels == part.label].sum())
    assert all(a.area >= b.area for a, b in zip(result.parts, result.parts[1:], strict=False))
    again = segment(mesh)
    np.testing.assert_array_equal(again.face_labels, result.face_labels)
    per_vertex = vertex_labels(result)
    assert per_vertex.shape == (mesh.vertex_count,)
    assert set(per_vertex.tolist()) <= set(labels)


def test_face_order_is_kept():
    labelled = make_object("mug", 0, 1000)
    order = np.random.default_rng(3).permutation(labelled.mesh.face_count)
    shuffled = ObjectMesh(labelled.mesh.vertices, labelled.mesh.faces[order])
    result = segment(shuffled)
    assert rand_error(result.face_labels, labelled.face_part[order]) < 0.05


def _cylinders_tee() -> tuple[ObjectMesh, np.ndarray]:
    """Two cylinders unioned into a T; truth label = nearer cylinder axis."""
    trunk = trimesh.creation.cylinder(radius=0.02, height=0.2, sections=48)
    branch = trimesh.creation.cylinder(radius=0.012, height=0.12, sections=32)
    branch.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    branch.apply_translation([0.06, 0, 0.03])
    union = trimesh.boolean.union([trunk, branch], engine="manifold")
    centres = union.triangles_center
    trunk_distance = np.abs(np.hypot(centres[:, 0], centres[:, 1]) - 0.02)
    on_branch = (centres[:, 0] > 0.021) | (
        np.abs(np.hypot(centres[:, 1], centres[:, 2] - 0.03) - 0.012) < trunk_distance
    )
    return ObjectMesh(union.vertices, union.faces), on_branch


def test_tee_of_two_cylinders_cut_at_the_crease():
    mesh, on_branch = _cylinders_tee()
    result = segment(mesh)
    assert len(result.parts) == 2
    assert best_part_iou(result.face_labels, on_branch) > 0.95


def test_features_of_a_sphere_match_analytic_curvature():
    radius = 0.05
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    features = surface_features(sphere.vertices, sphere.faces, 0.1, 40, 40000, 0)
    expected = (features.radius / radius) ** 2
    assert np.median(features.curvature) == pytest.approx(expected, rel=0.1)
    assert np.all(features.concaveness < 0)  # convex everywhere
    inside_out = surface_features(sphere.vertices, sphere.faces[:, ::-1], 0.1, 40, 40000, 0)
    assert np.all(inside_out.concaveness > 0)


def test_a_coarse_mesh_gets_samples_per_vertex_and_the_same_curvature():
    radius = 0.05
    coarse = trimesh.creation.icosphere(subdivisions=2, radius=radius)  # 162 vertices
    unbounded = surface_features(coarse.vertices, coarse.faces, 0.1, 40, 40000, 0)
    capped = surface_features(coarse.vertices, coarse.faces, 0.1, 40, 40000, 0, samples_per_vertex=3.0)
    assert unbounded.sample_points.shape[0] > 3 * 162
    assert capped.sample_points.shape[0] == 3 * 162
    expected = (capped.radius / radius) ** 2
    assert np.median(capped.curvature) == pytest.approx(expected, rel=0.1)
    assert np.all(capped.concaveness < 0)


def test_flat_grid_is_one_part_with_zero_concaveness():
    grid = trimesh.creation.box(extents=[1.0, 1.0, 1e-3]).subdivide().subdivide()
    top = grid.faces[grid.face_normals[:, 2] > 0.9]
    flat = ObjectMesh(grid.vertices, top)
    result = segment(flat)
    assert len(result.parts) == 1
    used, inverse = np.unique(top, return_inverse=True)
    features = surface_features(flat.vertices[used], inverse.reshape(-1, 3), 0.1, 40, 40000, 0)
    assert np.abs(features.concaveness).max() < 1e-9


def test_single_triangle_is_one_part():
    result = segment(ObjectMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    assert result.face_labels.tolist() == [0]
    assert len(result.parts) == 1


def test_nan_coordinates_raise_a_clear_error():
    with pytest.raises(GbcError, match="NaN"):
        segment(ObjectMesh([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]]))


def test_only_degenerate_triangles_raise():
    with pytest.raises(GbcError, match="degenerate"):
        segment(ObjectMesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2], [0, 0, 1]]))


def test_duplicates_and_degenerate_faces_follow_their_neighbours():
    labelled = make_object("mug", 0, 1000)
    mesh = labelled.mesh
    # Repeat 10 faces (reversed winding), add a zero-area face, and split one vertex.
    extra = np.vstack([mesh.faces, mesh.faces[:10, ::-1], [[0, 0, 1]]])
    vertices = np.vstack([mesh.vertices, mesh.vertices[:1]])
    extra[5, 0] = np.where(extra[5, 0] == 0, vertices.shape[0] - 1, extra[5, 0])
    result = segment(ObjectMesh(vertices, extra))
    assert result.face_labels.shape == (extra.shape[0],)
    duplicates = result.face_labels[mesh.face_count : mesh.face_count + 10]
    np.testing.assert_array_equal(duplicates, result.face_labels[:10])


def test_non_manifold_edge_does_not_crash():
    # Three triangles on one edge (a "book" of pages).
    vertices = [[0, 0, 0], [0, 0, 1], [1, 0, 0.5], [-1, 0, 0.5], [0, 1, 0.5]]
    result = segment(ObjectMesh(vertices, [[0, 1, 2], [1, 0, 3], [0, 1, 4]]))
    assert result.face_labels.shape == (3,)
    assert len(result.parts) >= 1


def test_self_intersecting_pieces_are_separate_parts():
    # Two boxes that overlap in space but are not unioned: two components, two parts.
    first = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    second = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    second.apply_translation([0.05, 0.05, 0.0])
    both = trimesh.util.concatenate([first, second])
    result = segment(ObjectMesh(both.vertices, both.faces))
    assert len(result.parts) == 2
    assert len(set(result.face_labels[:12].tolist())) == 1
    assert set(result.face_labels[:12].tolist()).isdisjoint(result.face_labels[12:].tolist())


def test_bad_parameters_are_rejected():
    with pytest.raises(GbcError, match="radius_fraction"):
        segment(make_object("mug", 0, 629).mesh, SegmentationParams(radius_fraction=5.0))


SPHERE_RADIUS = 0.05


def _noisy_sphere(sigma: float) -> ObjectMesh:
    """An icosphere with radial noise of `sigma` times its radius at each vertex."""
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=SPHERE_RADIUS)
    rng = np.random.default_rng(0)
    return ObjectMesh(sphere.vertices * (1.0 + rng.normal(0.0, sigma, (len(sphere.vertices), 1))),
                      sphere.faces)


@pytest.mark.parametrize("sigma, max_hyperbolic", [(0.002, 0.0), (0.005, 0.1)])
def test_curvature_of_a_noisy_sphere_stays_close_to_analytic(sigma, max_hyperbolic):
    # Scanner-like noise makes large opposite angle deficits at neighbouring vertices;
    # pooling the exact deficits makes most of them cancel (Gauss-Bonnet). Reading a
    # deficit density at random sample points instead left 12 % (sigma 0.2 % of the
    # radius) and 48 % (0.5 %) of this sphere's faces hyperbolic.
    noisy = _noisy_sphere(sigma)
    features = surface_features(noisy.vertices, noisy.faces, 0.1, 20, 40000, 0)
    expected = (features.radius / SPHERE_RADIUS) ** 2
    assert np.median(features.curvature) == pytest.approx(expected, rel=0.1)
    # Saddles of Gaussian curvature x radius^2 below -0.15, as far below zero as the
    # sphere's own +0.12 lies above it (the default threshold is lower: merging convex
    # unions absorbs what is left).
    hyperbolic = features.curvature < -0.15
    assert hyperbolic.mean() <= max_hyperbolic


def test_noise_bumps_on_one_convex_part_do_not_split_it():
    # Noise of 0.5 % of the radius splits the sphere at its dimples; every union of the
    # pieces is as convex as the pieces, so they merge back.
    mesh = _noisy_sphere(0.005)
    assert len(segment(mesh).parts) == 1
    assert len(segment(mesh, SegmentationParams(convex_merge_depth=0.0)).parts) > 3


def test_hull_depth_matches_the_geometry():
    corners = np.array(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0])).reshape(3, -1).T
    inner = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.9, 0.2]])
    # The deepest inner point is the centre, one half-side from every face.
    assert hull_depth(np.vstack([corners, inner])) == pytest.approx(1.0)
    assert hull_depth(corners) == pytest.approx(0.0, abs=1e-12)
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    assert hull_depth(flat) == 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hull_depth_is_the_deepest_points_distance_to_the_hull_boundary(seed):
    """Against an independent reference: the distance from each point to the boundary of
    the hull (trimesh's closest point on the hull's triangles), deepest over the points."""
    rng = np.random.default_rng(seed)
    surface = rng.normal(size=(300, 3))
    surface /= np.linalg.norm(surface, axis=1, keepdims=True)
    points = np.vstack([surface * [0.1, 0.05, 0.03], rng.uniform(-0.02, 0.02, (40, 3))])
    hull = trimesh.convex.convex_hull(points)
    _, distance, _ = trimesh.proximity.closest_point(hull, points)
    assert hull_depth(points) == pytest.approx(distance.max(), rel=1e-6)


def test_protrusions_of_several_cuts_at_once_match_their_geometry():
    """Cut 0: a unit circle in z = 0, regions 2 above and 0.5 below it: separation 0.5 over
    the cut's radius sqrt(0.5 + 0.5) = 1. Cut 1: a circle of radius 2 in x = 3, both
    regions on one side: 0. Cut 2: a segment along x (a flat cut, a little spread in z,
    none in y), regions 1 apart across it in y: the better of its two normals (y, not z),
    over the radius of the segment's spread."""
    angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    circle = np.c_[np.cos(angles), np.sin(angles), np.zeros(64)]
    wide = np.c_[np.full(64, 3.0), 2.0 * np.cos(angles), 2.0 * np.sin(angles)]
    line = np.c_[np.linspace(-1.0, 1.0, 21), np.zeros(21), 0.01 * np.cos(np.arange(21))]
    midpoints = np.vstack([circle, wide, line])
    cut = np.repeat([0, 1, 2], [64, 64, 21])
    centroids = np.array([[[0.0, 0.0, 2.0], [0.0, 0.0, -0.5]],
                          [[4.0, 0.0, 0.0], [5.0, 1.0, 0.0]],
                          [[0.0, 0.5, 0.1], [0.0, -0.5, 0.1]]])
    found = _protrusions(centroids, midpoints, np.ones(len(cut)), cut)
    line_radius = np.sqrt(np.var(line[:, 0]) + np.var(line[:, 2]))
    np.testing.assert_allclose(found, [0.5, 0.0, 0.5 / line_radius], atol=1e-9)


def test_region_pairs_with_a_cache_kept_across_a_merge_match_a_fresh_computation():
    """The protrusion cache of a merge round (the cuts of the merged regions dropped) gives
    the statistics a fresh computation gives: the cached cuts and the new ones, numbered
    apart, end up in the right rows."""
    from gbc_common.geometry import face_normals
    from gbc_segmentation.cleanup import clean_mesh
    from gbc_segmentation.regions import build_dual_graph, merge_into, region_pairs

    clean = clean_mesh(make_object("mug", seed=101).mesh)
    normals = face_normals(ObjectMesh(clean.vertices, clean.faces))
    graph = build_dual_graph(clean.vertices, clean.faces, clean.face_pairs, clean.pair_edges, normals)
    centres = clean.vertices[clean.faces].mean(axis=1)
    areas = face_areas(ObjectMesh(clean.vertices, clean.faces))
    sector = np.floor((np.arctan2(centres[:, 1], centres[:, 0]) + np.pi) / (np.pi / 4)).astype(np.int64)
    labels = 2 * np.minimum(sector, 7) + (centres[:, 2] > np.median(centres[:, 2]))
    cache: dict = {}
    first = region_pairs(graph, labels, areas, centres, protrusions=cache)
    assert len(cache) == first.keys.shape[0] >= 8
    keep, drop = (int(k) for k in first.keys[len(first.keys) // 2])
    cache = merge_into(labels, keep, drop, cache)
    cached = region_pairs(graph, labels, areas, centres, protrusions=cache)
    fresh = region_pairs(graph, labels, areas, centres)
    np.testing.assert_array_equal(cached.keys, fresh.keys)
    np.testing.assert_allclose(cached.protrusion, fresh.protrusion, rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(cached.length, fresh.length, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_sharp_junction_is_kept_although_the_union_is_nearly_convex(seed):
    # These ladles' bowls and handles make nearly convex unions (their bowls are shallow);
    # the crease where they meet is what keeps them apart.
    labelled = make_object("ladle", seed)
    handle = labelled.handle_face_mask()
    assert best_part_iou(segment(labelled.mesh).face_labels, handle) > 0.8
    unprotected = segment(labelled.mesh, SegmentationParams(sharp_cut_share=1.0))
    assert best_part_iou(unprotected.face_labels, handle) < 0.8


def _arc_over_plate() -> tuple[ObjectMesh, np.ndarray]:
    """A plate with a half-ring handle standing on it (attached at two places)."""
    plate = trimesh.creation.box(extents=[0.3, 0.15, 0.02])
    ring = trimesh.creation.torus(major_radius=0.09, minor_radius=0.012, major_sections=64,
                                  minor_sections=16)
    ring.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    upper = trimesh.creation.box(extents=[0.4, 0.4, 0.2])
    upper.apply_translation([0.0, 0.0, 0.1])
    arc = trimesh.boolean.intersection([ring, upper], engine="manifold")
    union = trimesh.boolean.union([plate, arc], engine="manifold")
    centres = union.triangles_center
    on_arc = centres[:, 2] > 0.0101  # above the plate's top face
    return ObjectMesh(union.vertices, union.faces), on_arc


def test_handle_attached_at_two_places_is_its_own_part():
    # The plate lies in the plane of the cut, like a cup's floor; what tells them apart is
    # that the handle meets the plate along two separate loops.
    mesh, on_arc = _arc_over_plate()
    result = segment(mesh)
    assert len(result.parts) == 2
    assert best_part_iou(result.face_labels, on_arc) > 0.9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_knife_blade_and_handle_are_cut_apart(seed):
    # A blade's cut is nearly a line: its plane normal must be found along the knife.
    labelled = make_object("knife", seed)
    result = segment(labelled.mesh)
    assert best_part_iou(result.face_labels, labelled.handle_face_mask()) > 0.9


def test_inside_of_a_kinked_bowl_stays_with_the_bowl():
    # The inner wall of a bowl whose profile turns (convex outside, so concave inside) is
    # cut off at the kink; it lies inside the bowl's hull, so it lines a cavity and is no
    # part of its own.
    from gbc_objects import parts

    radius, height = 0.04, 0.08
    curve = [(0.0, 0.0), (radius * 0.55, height * 0.12), (radius, height * 0.55), (radius * 0.8, height)]
    bowl = parts.vessel(curve, 0.0025, parts.Resolution(edge=0.003, min_segments=12)).to_mesh()
    mesh = ObjectMesh(np.asarray(bowl.vert_properties)[:, :3], np.asarray(bowl.tri_verts))
    assert len(segment(mesh).parts) == 1


def _chevron_plate(thickness: float) -> ObjectMesh:
    """Two bars 10 cm x 1.5 cm, `thickness` thick, meeting at 50 degrees in a V: the
    handles of pliers, or, thick, a V-shaped block."""
    bars = []
    for sign in (-1.0, 1.0):
        bar = trimesh.creation.box(extents=[0.10, 0.015, thickness])
        bar.apply_translation([0.05, 0.0, 0.0])
        bar.apply_transform(trimesh.transformations.rotation_matrix(sign * np.radians(25.0),
                                                                    [0, 0, 1]))
        bars.append(bar)
    union = trimesh.boolean.union(bars, engine="manifold")
    return ObjectMesh(union.vertices, union.faces)


@pytest.mark.parametrize("ratio, thickness, parts", [(0.3, 0.008, 2), (0.3, 0.0015, 2),
                                                     (0.0, 0.0015, 1)])
def test_a_flat_union_is_judged_by_its_outline(ratio, thickness, parts):
    # In 3-D no point of a plate lies deeper inside its hull than half its thickness, so
    # the two arms of a thin V-shaped plate look like one convex part (merge depth 1 mm
    # here); in the plate's plane the notch between them is deep.
    from gbc_common.geometry import face_normals
    from gbc_segmentation.cleanup import clean_mesh
    from gbc_segmentation.regions import build_dual_graph, merge_convex_unions

    clean = clean_mesh(_chevron_plate(thickness))
    normals = face_normals(ObjectMesh(clean.vertices, clean.faces))
    graph = build_dual_graph(clean.vertices, clean.faces, clean.face_pairs, clean.pair_edges,
                             normals)
    centres = clean.vertices[clean.faces].mean(axis=1)
    angle = np.arctan2(centres[:, 1], centres[:, 0])
    labels = (angle >= 0.0).astype(np.int64)  # one region per arm
    merged = merge_convex_unions(graph, labels, centres, normals,
                                 np.zeros(graph.pairs.shape[0], bool),
                                 SegmentationParams(flat_union_ratio=ratio))
    assert len(np.unique(merged)) == parts


def test_pieces_of_a_plate_merge_in_its_plane():
    # Both halves of a flat box are convex, and so is the box seen along its normal.
    from gbc_common.geometry import face_normals
    from gbc_segmentation.cleanup import clean_mesh
    from gbc_segmentation.regions import build_dual_graph, merge_convex_unions

    box = trimesh.creation.box(extents=[0.3, 0.15, 0.02]).subdivide().subdivide()
    clean = clean_mesh(ObjectMesh(box.vertices, box.faces))
    normals = face_normals(ObjectMesh(clean.vertices, clean.faces))
    graph = build_dual_graph(clean.vertices, clean.faces, clean.face_pairs, clean.pair_edges,
                             normals)
    centres = clean.vertices[clean.faces].mean(axis=1)
    labels = (centres[:, 0] >= 0.0).astype(np.int64)
    merged = merge_convex_unions(graph, labels, centres, normals,
                                 np.zeros(graph.pairs.shape[0], bool), SegmentationParams())
    assert len(np.unique(merged)) == 1


def test_hull_depth_of_a_polygon():
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0], [1.0, 0.5]])
    assert hull_depth(square) == pytest.approx(1.0)
