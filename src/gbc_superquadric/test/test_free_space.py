"""Fits of one seen side kept out of the space the camera saw empty."""

from __future__ import annotations

import dataclasses

import numpy as np

from gbc_common.deadline import as_deadline
from gbc_common.geometry import face_areas, sample_surface
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric, matrix_to_quaternion
from gbc_superquadric import solver
from gbc_superquadric.completion import face_sides
from gbc_superquadric.fit import DEFAULT_PARAMS, fit_out_of_free_space, fit_parts, fit_report, part_points
from gbc_superquadric.free_space import PartHull, SeenFreeSpace
from gbc_superquadric.mesh import superquadric_mesh

CAMERA = np.zeros(3)
CENTRE = np.array([0.0, 0.0, 0.5])
MARGIN = 0.003


def _seen_side(solid: Superquadric) -> ObjectMesh:
    """The faces of the solid's mesh that face the camera: what one depth view sees."""
    vertices, faces = superquadric_mesh(solid, 32)
    corners = vertices[faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return ObjectMesh(vertices, faces[np.einsum("ij,ij->i", normals, corners.mean(axis=1) - CAMERA) < 0])


def _tilted_box() -> Superquadric:
    c, s = np.cos(0.6), np.sin(0.6)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return Superquadric(a1=0.03, a2=0.05, a3=0.02, e1=0.2, e2=0.2, position=CENTRE,
                        orientation=matrix_to_quaternion(rotation))


def _free_share(fit: Superquadric, seen: ObjectMesh) -> float:
    """The share of the fit's surface in seen free space, as the completion judges it."""
    vertices, faces = superquadric_mesh(fit, 16)
    _, free = face_sides(SeenFreeSpace(seen, CAMERA, MARGIN), vertices, faces)
    areas = face_areas(ObjectMesh(vertices, faces))
    return float(areas[free].sum() / areas.sum())


def test_free_space_points_lie_outside_the_object_in_front_of_and_beside_what_was_seen():
    radius = 0.05
    seen = _seen_side(Superquadric(a1=radius, a2=radius, a3=radius, e1=1.0, e2=1.0, position=CENTRE))
    data = sample_surface(seen, 500, 0).points
    points = SeenFreeSpace(seen, CAMERA, MARGIN).near_part(PartHull(data), 600, 1)
    assert points.shape[0] > 300
    # Outside the true sphere: nothing behind the seen surface (its hidden side) is taken.
    assert np.all(np.linalg.norm(points - CENTRE, axis=1) > radius)
    # Both kinds: rays that meet the sphere beyond the point (in front) and rays that miss it.
    direction = points / np.linalg.norm(points, axis=1, keepdims=True)
    along = direction @ CENTRE
    misses = along**2 - (CENTRE @ CENTRE - radius**2) < 0
    assert 0.1 < misses.mean() < 0.9


def test_a_box_seen_from_one_side_is_fitted_out_of_the_seen_free_space():
    """The plain fit of a tilted box's seen faces bulges into the free space (refuted by
    the completion's test), the constrained one recovers the box."""
    box = _tilted_box()
    seen = _seen_side(box)
    data = sample_surface(seen, 1000, 0).points + np.random.default_rng(1).normal(0.0, 0.0005, (1000, 3))
    plain = fit_report(data).superquadric
    free_space = SeenFreeSpace(seen, CAMERA, MARGIN)
    fitted = fit_out_of_free_space(data, DEFAULT_PARAMS, as_deadline(None), free_space, 0)
    assert _free_share(plain, seen) > 0.35
    assert _free_share(fitted, seen) < 0.1
    np.testing.assert_allclose(fitted.position, CENTRE, atol=0.003)
    np.testing.assert_allclose(sorted([fitted.a1, fitted.a2, fitted.a3]), [0.02, 0.03, 0.05], atol=0.003)
    assert fitted.residual < 0.001  # the data's own distance, the free-space penalty left out
    again = fit_out_of_free_space(data, DEFAULT_PARAMS, as_deadline(None), free_space, 0)
    np.testing.assert_array_equal(again.shape_parameters(), fitted.shape_parameters())


def test_one_sided_residuals_count_only_points_inside_the_solid():
    residual = np.array([[0.5, -0.2, 0.3, -0.4]])
    jac = np.ones((1, 4, solver.PARAMETER_COUNT))
    solver.one_sided(residual, jac, 2, 10.0)
    np.testing.assert_allclose(residual, [[0.5, -0.2, 0.0, -4.0]])  # data rows unchanged
    np.testing.assert_allclose(jac[0, :, 0], [1.0, 1.0, 0.0, 10.0])


def test_fit_parts_keeps_a_seen_sides_fits_out_of_its_free_space():
    """The stage fits a mesh whose viewpoint is set out of its free space, and only then
    (that fit's effect: the test above; where no free space lies inside the plain fit, the
    two are the same)."""
    seen = _seen_side(_tilted_box())
    labels = np.zeros(seen.face_count, dtype=np.int64)

    def segmented(viewpoint) -> SegmentedObject:
        mesh = ObjectMesh(seen.vertices, seen.faces, "box", "camera", viewpoint)
        return SegmentedObject(mesh, labels, [Part(0, seen.face_count, 1.0)])

    def fitted(viewpoint, params=DEFAULT_PARAMS) -> np.ndarray:
        return fit_parts(segmented(viewpoint), params).parts[0].superquadric.shape_parameters()

    points = part_points(segmented(None), 0, DEFAULT_PARAMS)
    free_space = SeenFreeSpace(seen, CAMERA, DEFAULT_PARAMS.free_space_margin)
    constrained = fit_out_of_free_space(points, DEFAULT_PARAMS, as_deadline(None), free_space, 0)
    np.testing.assert_array_equal(fitted(CAMERA), constrained.shape_parameters())
    plain = fit_report(points).superquadric.shape_parameters()
    np.testing.assert_array_equal(fitted(None), plain)
    off = dataclasses.replace(DEFAULT_PARAMS, seen_side_free_space=False)
    np.testing.assert_array_equal(fitted(CAMERA, off), plain)


def test_the_inside_of_a_bowl_seen_through_its_opening_is_not_counted_against_the_fit():
    """The camera looks into a hemispherical bowl: the cavity is seen empty, yet a solid fit
    of the bowl must cover it. Free points inside the convex hull of the part's surface are
    left out; those around the bowl stay."""
    radius, centre = 0.05, np.array([0.0, 0.0, 0.5])
    vertices, faces = superquadric_mesh(Superquadric(a1=radius, a2=radius, a3=radius, e1=1.0, e2=1.0,
                                                     position=centre), 32)
    corners = vertices[faces].mean(axis=1)
    inner = ObjectMesh(vertices, faces[corners[:, 2] > centre[2]][:, ::-1])  # far half, facing the camera
    data = sample_surface(inner, 800, 0).points
    part = PartHull(data)
    points = SeenFreeSpace(inner, CAMERA, MARGIN).near_part(part, 600, 1)
    assert points.shape[0] > 100
    in_cavity = (np.linalg.norm(points - centre, axis=1) < radius) & (points[:, 2] > centre[2])
    assert not in_cavity.any()
    cavity = centre + np.array([0.0, 0.0, 0.5 * radius])
    assert not part.beyond(cavity[None])[0] and part.beyond((centre - [0, 0, radius])[None])[0]
