"""Object coding (section 5.1, gbc_common.coding) of fitted parts: the half turns the
canonical form relies on keep the surface; codes of fits are pose and scale invariant."""

import numpy as np
import pytest

from gbc_common.coding import A1, BEND, CODE_LENGTH, E2, KX, SIZE_COLUMNS, TAPER_COLUMNS
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric, matrix_to_quaternion
from gbc_superquadric import FitParams, fit_parts, object_coding, superquadric_mesh
from gbc_superquadric.model import inside_outside


def half_turn(axis: int) -> np.ndarray:
    rotation = -np.eye(3)
    rotation[axis, axis] = 1.0
    return rotation


@pytest.mark.parametrize("axis", [0, 2])
def test_half_turns_used_by_the_canonical_form_keep_the_surface(axis):
    sq = Superquadric(0.04, 0.02, 0.1, 0.3, 0.8, kx=-0.5, ky=0.2, bend=-0.8,
                      orientation=[0.2, -0.1, 0.4, 0.8])
    shape = sq.shape_parameters()
    if axis == 2:
        shape[BEND] = -shape[BEND]
    else:
        shape[TAPER_COLUMNS] = -shape[TAPER_COLUMNS]
    turned = Superquadric(*shape, position=sq.position,
                          orientation=matrix_to_quaternion(sq.rotation_matrix() @ half_turn(axis)))
    points, _ = superquadric_mesh(sq, 16)  # vertices lie exactly on the surface
    assert np.abs(inside_outside(sq, points) - 1.0).max() < 1e-9
    assert np.abs(inside_outside(turned, points) - 1.0).max() < 1e-9


def two_part_object(rotation: np.ndarray, shift: np.ndarray, scale: float) -> SegmentedObject:
    body = Superquadric(0.04, 0.04, 0.05, 0.1, 1.0)
    handle = Superquadric(0.01, 0.01, 0.05, 0.2, 1.0, bend=1.5, position=[0.06, 0.0, 0.0])
    vertices, faces, labels = [], [], []
    for label, sq in enumerate((body, handle)):
        v, f = superquadric_mesh(sq, 16)
        faces.append(f + sum(len(x) for x in vertices))
        vertices.append(v)
        labels.append(np.full(len(f), label))
    points = (np.concatenate(vertices) @ rotation.T) * scale + shift
    mesh = ObjectMesh(points, np.concatenate(faces))
    return SegmentedObject(mesh, np.concatenate(labels), [Part(0), Part(1)])


def test_code_is_invariant_to_rotation_translation_and_scale():
    params = FitParams(point_count=800)
    reference = object_coding(fit_parts(two_part_object(np.eye(3), np.zeros(3), 1.0), params))
    q = np.array([0.3, -0.5, 0.2, 0.7])
    rotation = Superquadric(orientation=q).rotation_matrix()
    moved = object_coding(fit_parts(two_part_object(rotation, np.array([3.0, -1.0, 2.0]), 7.0), params))
    assert reference.shape == (2, CODE_LENGTH)
    assert reference[:, SIZE_COLUMNS].max() == pytest.approx(1.0)
    sizes_and_exponents, deformations = slice(A1, E2 + 1), slice(KX, BEND + 1)
    assert np.allclose(moved[:, sizes_and_exponents], reference[:, sizes_and_exponents], atol=0.05)
    assert np.allclose(moved[:, deformations], reference[:, deformations], atol=0.1)
    assert reference[1, BEND] == pytest.approx(1.5, abs=0.15)  # the handle's bend is recovered


def test_unfitted_parts_code_as_nan_rows():
    segmented = two_part_object(np.eye(3), np.zeros(3), 1.0)
    assert np.isnan(object_coding(segmented)).all()
