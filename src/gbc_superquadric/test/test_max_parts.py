"""fit_parts on pathological part counts: at most max_parts full fits (the largest parts),
a flagged box for every other part, and a deadline checked before every part."""

from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Part, SegmentedObject, quaternion_to_matrix
from gbc_superquadric import FitParams, fit_parts
from gbc_superquadric import fit as fit_module
from gbc_superquadric.fit import degenerate_box, fit_parts_timed, fitted_parts

TETRAHEDRON_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def random_triangles(count: int = 3922, seed: int = 0) -> SegmentedObject:
    """Independent random triangles in the unit box, one part (label 2k + 1) per face."""
    rng = np.random.default_rng(seed)
    mesh = ObjectMesh(rng.uniform(0.0, 1.0, (3 * count, 3)), np.arange(3 * count).reshape(count, 3))
    labels = 2 * np.arange(count) + 1  # labels need not be 0..P-1
    return SegmentedObject(mesh, labels, [Part(int(label), 1) for label in labels])


def boxes_and_fragments(fragments: int = 40, seed: int = 0) -> SegmentedObject:
    """Two boxes (labels 0 and 1) and `fragments` tiny tetrahedra (labels 2...) around them."""
    rng = np.random.default_rng(seed)
    big = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    small = trimesh.creation.box(extents=(0.03, 0.03, 0.08))
    small.apply_translation((0.2, 0.0, 0.0))
    vertices, faces = [big.vertices, small.vertices], [big.faces, small.faces + 8]
    labels = [0] * 12 + [1] * 12
    offset = 16
    for k in range(fragments):
        corner = rng.integers(-8, 24, 3) / 64.0  # exact coordinates: equal areas tie exactly
        vertices.append(corner + 2.0**-9 * np.vstack([np.zeros(3), np.eye(3)]))
        faces.append(TETRAHEDRON_FACES + offset)
        labels += [k + 2] * 4
        offset += 4
    mesh = ObjectMesh(np.vstack(vertices), np.vstack(faces))
    return SegmentedObject(mesh, np.array(labels), [Part(label) for label in range(fragments + 2)])


def counting_fits(monkeypatch) -> list[int]:
    calls: list[int] = []
    real = fit_module.fit_steps

    def counted(points, *args):
        calls.append(len(points))
        return real(points, *args)

    monkeypatch.setattr(fit_module, "fit_steps", counted)
    return calls


def test_random_triangles_fit_at_most_max_parts_and_box_the_rest(monkeypatch):
    segmented = random_triangles()
    calls = counting_fits(monkeypatch)
    fitted, times = fit_parts_timed(segmented)
    assert len(calls) == FitParams().max_parts == 64
    assert len(times) == len(fitted.parts) == 3922
    assert [part.label for part in fitted.parts] == [part.label for part in segmented.parts]
    assert all(part.superquadric is not None and part.superquadric.degenerate for part in fitted.parts)


def test_the_largest_parts_get_the_fits_and_the_others_a_box_around_their_vertices(monkeypatch):
    segmented = boxes_and_fragments(fragments=12)
    calls = counting_fits(monkeypatch)
    fitted = fit_parts(segmented, FitParams(point_count=300, max_parts=2))
    assert len(calls) == 2
    assert [part.superquadric.degenerate for part in fitted.parts] == [False, False] + [True] * 12
    for part in fitted.parts[2:]:
        corners = segmented.mesh.vertices[np.unique(segmented.mesh.faces[segmented.part_faces(part.label)])]
        # The box (in its own frame) holds its part's vertices.
        sq = part.superquadric
        local = (corners - sq.position) @ quaternion_to_matrix(sq.orientation)
        assert (np.abs(local) <= np.array([sq.a1, sq.a2, sq.a3]) * (1 + 1e-9) + 1e-12).all()
    # Without the cap, the fragments are fitted too (and are not degenerate).
    uncapped = fit_parts(segmented, FitParams(point_count=300))
    assert not any(part.superquadric.degenerate for part in uncapped.parts)


def test_fitted_parts_are_the_largest_by_area_ties_to_the_earlier():
    segmented = boxes_and_fragments(fragments=5)
    assert fitted_parts(segmented, 10).tolist() == list(range(7))
    assert fitted_parts(segmented, 2).tolist() == [0, 1]
    # Equal tetrahedra: the earlier ones, returned in part order.
    assert fitted_parts(segmented, 4).tolist() == [0, 1, 2, 3]


def test_the_box_of_many_points_is_that_of_the_full_decomposition():
    rng = np.random.default_rng(4)
    points = rng.normal(size=(2000, 3)) * [3.0, 2.0, 1e-9]  # a flat part
    box = degenerate_box(points)
    vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=True)[2]
    local = (points - points.mean(axis=0)) @ vt.T
    half = np.sort(0.5 * (local.max(axis=0) - local.min(axis=0)))
    np.testing.assert_allclose(sorted([box.a1, box.a2, box.a3])[1:], half[1:], rtol=1e-9)
    assert box.degenerate and degenerate_box(points[:2]).degenerate


def test_an_expired_deadline_is_a_timeout_naming_the_superquadric_stage():
    deadline = Deadline(1e-6)
    time.sleep(1e-3)
    with pytest.raises(GbcError) as error:
        fit_parts(boxes_and_fragments(fragments=2), deadline=deadline)
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "superquadric"


def test_a_deadline_stops_the_fits_soon_after_it_passes():
    segmented = boxes_and_fragments()
    started = time.perf_counter()
    with pytest.raises(GbcError) as error:
        fit_parts(segmented, FitParams(point_count=300), Deadline(0.3))
    assert error.value.code is ErrorCode.TIMEOUT
    assert time.perf_counter() - started < 0.3 + 0.2  # one fit of 300 points at most
