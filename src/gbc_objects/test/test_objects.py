"""Object library invariants, the part builders, the shared meshes and `gbc objects`."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from gbc_common.errors import GbcError
from gbc_objects import (
    DEFAULT_VERTICES,
    Resolution,
    assemble,
    catalog,
    default_shared_directory,
    make_object,
    shared_objects,
)
from gbc_objects import parts as P  # noqa: N812

REQUIRED = {
    "mug", "bucket", "pan", "hammer", "screwdriver", "knife", "spoon", "bottle",
    "wine_glass", "champagne_flute", "brandy_glass", "kettle",
}
# The paper's section 3.1 choice for the objects it names.
EXPECTED_HANDLE = {
    "mug": "handle", "bucket": "handle", "kettle": "handle", "pan": "handle",
    "wine_glass": "stem", "champagne_flute": "stem", "brandy_glass": "bowl",
    "bottle": "body", "spoon": "handle", "knife": "handle", "hammer": "handle",
    "screwdriver": "handle",
}


def as_trimesh(labelled) -> trimesh.Trimesh:
    return trimesh.Trimesh(labelled.mesh.vertices, labelled.mesh.faces, process=False)


def check_invariants(labelled) -> None:
    mesh = as_trimesh(labelled)
    assert mesh.is_watertight and mesh.is_volume, labelled.mesh.object_id
    assert len(mesh.split(only_watertight=False)) == 1, "one connected surface"
    assert labelled.face_part.shape == (labelled.mesh.face_count,)
    assert labelled.face_part.min() >= 0 and labelled.face_part.max() < len(labelled.part_names)
    counts = np.bincount(labelled.face_part, minlength=len(labelled.part_names))
    assert np.all(counts > 0), dict(zip(labelled.part_names, counts, strict=True))
    assert labelled.handle_face_mask().any()
    assert len(labelled.part_names) >= 2
    assert np.isfinite(labelled.mesh.vertices).all()


def test_catalogue_has_the_required_objects_and_eight_more():
    names = catalog()
    assert REQUIRED <= set(names)
    assert len(set(names) - REQUIRED) >= 8
    assert len(names) == len(set(names))


@pytest.mark.parametrize("name", catalog())
def test_object_invariants_for_two_seeds(name):
    for seed in (0, 1):
        labelled = make_object(name, seed)
        assert labelled.mesh.object_id == f"{name}_{seed}"
        check_invariants(labelled)
        assert abs(labelled.mesh.vertex_count - DEFAULT_VERTICES) <= 0.1 * DEFAULT_VERTICES
        if name in EXPECTED_HANDLE:
            assert labelled.handle_parts == [EXPECTED_HANDLE[name]]


@pytest.mark.parametrize("name", catalog())
def test_object_sizes_are_realistic(name):
    extent = np.ptp(make_object(name, 2).mesh.vertices, axis=0)
    assert 0.1 <= extent.max() <= 0.6, extent  # metres: hand-held everyday objects
    assert extent.min() >= 0.003


@pytest.mark.parametrize("name", catalog())
def test_requested_vertex_counts_within_ten_percent(name):
    for target in (629, 1725, 7613):
        labelled = make_object(name, 3, target_vertices=target)
        assert abs(labelled.mesh.vertex_count - target) <= 0.1 * target, target
        check_invariants(labelled)


def test_large_object_within_ten_percent():
    labelled = make_object("kettle", 0, target_vertices=150_000)
    assert abs(labelled.mesh.vertex_count - 150_000) <= 15_000
    check_invariants(labelled)


def test_same_seed_same_mesh_other_seed_other_proportions():
    first, again = make_object("wine_glass", 7), make_object("wine_glass", 7)
    np.testing.assert_array_equal(first.mesh.vertices, again.mesh.vertices)
    np.testing.assert_array_equal(first.face_part, again.face_part)
    for name in catalog():
        a, b = part_extents(make_object(name, 0, 700)), part_extents(make_object(name, 1, 700))
        assert np.max(np.abs(a - b) / a) > 0.05, name


def part_extents(labelled) -> np.ndarray:
    """(parts, 3) bounding-box sizes of each part's faces: the object's proportions."""
    corners = labelled.mesh.vertices[labelled.mesh.faces]
    return np.array([
        np.ptp(corners[labelled.face_part == label].reshape(-1, 3), axis=0)
        for label in range(len(labelled.part_names))
    ])


def test_unknown_name_and_impossible_count_raise():
    with pytest.raises(GbcError, match="unknown object"):
        make_object("teacup")
    with pytest.raises(GbcError, match="target_vertices"):
        make_object("mug", target_vertices=10)


def test_labels_follow_the_parts_geometry():
    # Two overlapping boxes: every face labelled "a" lies on box a's surface, and so on.
    res = Resolution(0.01)
    a = P.box((0.1, 0.04, 0.04), res)
    b = P.box((0.04, 0.04, 0.1), res).translate((0.03, 0.0, 0.03))
    labelled = assemble([("a", a), ("b", b)], ["b"], object_id="boxes")
    centroids = labelled.mesh.vertices[labelled.mesh.faces].mean(axis=1)
    in_a = np.all(np.abs(centroids - [0, 0, 0]) <= [0.05 + 1e-9, 0.02 + 1e-9, 0.02 + 1e-9], axis=1)
    low, high = np.array([0.01, -0.02, -0.02]), np.array([0.05, 0.02, 0.08])
    in_b = np.all((centroids >= low - 1e-9) & (centroids <= high + 1e-9), axis=1)
    assert np.all(in_a[labelled.face_part == 0])
    assert np.all(in_b[labelled.face_part == 1])
    check_invariants(labelled)
    # Box a's end face at x = -0.05 belongs to a; b's top at z = 0.08 to b.
    assert np.all(labelled.face_part[np.isclose(centroids[:, 0], -0.05)] == 0)
    assert np.all(labelled.face_part[np.isclose(centroids[:, 2], 0.08)] == 1)


def test_assemble_refines_up_and_rejects_bad_assemblies():
    res = Resolution(0.02)
    a, b = P.cylinder(0.02, 0.1, res), P.sphere(0.03, res).translate((0, 0, 0.1))
    refined = assemble([("a", a), ("b", b)], ["a"], target_vertices=5000)
    assert abs(refined.mesh.vertex_count - 5000) <= 500
    check_invariants(refined)
    apart = P.sphere(0.01, res).translate((1.0, 0.0, 0.0))
    with pytest.raises(GbcError, match="separate pieces"):
        assemble([("a", a), ("far", apart)], ["a"])
    inside = P.sphere(0.005, res).translate((0.0, 0.0, 0.05))
    with pytest.raises(GbcError, match="no faces left"):
        assemble([("a", a), ("inside", inside)], ["a"])
    with pytest.raises(GbcError, match="handle parts"):
        assemble([("a", a), ("b", b)], ["lid"])


def test_bend_and_taper_follow_the_superquadric_conventions():
    res = Resolution(0.002)
    length, angle = 0.1, 0.8
    rod = P.cylinder(0.002, length, res)
    bent = as_trimesh(assemble([("rod", P.bend(rod, angle, length, res)), ("x", rod)], ["rod"]))
    rho = length / angle
    tip = np.array([rho * (1 - math.cos(angle)), 0.0, rho * math.sin(angle)])
    assert np.min(np.linalg.norm(bent.vertices - tip, axis=1)) < 0.0025
    cone = P.taper(P.box((0.02, 0.02, 0.1), res).translate((0, 0, 0.05)), -0.5, 0.0, 0.1)
    box = np.asarray(cone.bounding_box()).reshape(2, 3)
    np.testing.assert_allclose(box[1], [0.015, 0.01, 0.1], atol=1e-9)  # widest at z = 0


def test_torus_segment_and_vessel_are_closed_solids_of_the_right_size():
    res = Resolution(0.003)
    arc = P.torus_segment(0.03, 0.005, 180.0, res)
    # Volume of a half torus: pi r^2 * (pi R), less the polygon's inscription error.
    expected = math.pi * 0.005**2 * math.pi * 0.03
    assert 0.9 * expected < arc.volume() <= expected
    cup = P.vessel([(0.0, 0.0), (0.04, 0.0), (0.04, 0.1)], 0.004, res, round_rim=False)
    solid = math.pi * 0.04**2 * 0.1 - math.pi * 0.036**2 * 0.096
    assert abs(cup.volume() - solid) < 0.03 * solid


def test_shared_objects_load_with_handle_faces():
    if not default_shared_directory().is_dir():
        pytest.skip("shared data folder not present")
    objects = shared_objects()
    assert {o.mesh.object_id for o in objects} >= {"hammer", "metaworld_mug", "thermos"}
    for labelled in objects:
        assert labelled.handle_face_mask().any(), labelled.mesh.object_id


def test_shared_objects_missing_folder_is_a_clear_error(tmp_path, monkeypatch):
    with pytest.raises(GbcError, match="not found"):
        shared_objects(tmp_path / "nowhere")
    monkeypatch.setenv("GBC_SHARED_OBJECTS", str(tmp_path))
    assert default_shared_directory() == tmp_path
    with pytest.raises(GbcError, match=r"no labelled \.npz"):
        shared_objects()
