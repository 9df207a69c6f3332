"""Object coding (section 5.1): invariances and the handling of missing fits."""

import numpy as np

from gbc_common import coding
from gbc_common.coding import CODE_LENGTH, E1, SIZE_COLUMNS, normalise_sizes, object_coding, superquadric_code
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric


def _segmented(superquadrics):
    mesh = ObjectMesh(np.eye(3), np.zeros((len(superquadrics), 3), dtype=int))
    parts = [Part(label=i, superquadric=sq) for i, sq in enumerate(superquadrics)]
    return SegmentedObject(mesh, np.arange(len(superquadrics)), parts)


def test_sizes_are_divided_by_the_largest_size_in_the_object():
    body = Superquadric(a1=0.04, a2=0.04, a3=0.05, e1=0.1, e2=1.0)
    handle = Superquadric(a1=0.005, a2=0.01, a3=0.03, e1=0.5, e2=0.5, bend=2.0)
    codes = object_coding(_segmented([body, handle]))
    np.testing.assert_allclose(codes[0, SIZE_COLUMNS], [0.8, 0.8, 1.0])
    np.testing.assert_allclose(codes[1, SIZE_COLUMNS], [0.1, 0.2, 0.6])
    np.testing.assert_allclose(codes[1, E1:], [0.5, 0.5, 0.0, 0.0, 2.0])


def test_coding_is_invariant_to_pose_and_scale():
    first = Superquadric(a1=1.0, a2=2.0, a3=3.0, kx=0.2, ky=-0.1, bend=0.3)
    second = Superquadric(a1=0.5, a2=0.5, a3=1.0)
    moved = Superquadric(
        a1=10.0, a2=20.0, a3=30.0, kx=0.2, ky=-0.1, bend=0.3,
        position=np.array([1.0, -2.0, 3.0]), orientation=np.array([0.3, 0.1, 0.2, 0.9]),
    )
    np.testing.assert_allclose(
        object_coding(_segmented([first, second])),
        object_coding(_segmented([moved, Superquadric(a1=5.0, a2=5.0, a3=10.0)])),
    )


def test_frame_signs_are_canonical():
    upright = Superquadric(kx=0.3, ky=0.1, bend=0.4)
    flipped = Superquadric(kx=-0.3, ky=-0.1, bend=-0.4)
    np.testing.assert_array_equal(superquadric_code(upright), superquadric_code(flipped))


def test_missing_fit_gives_nan_row_and_does_not_spoil_the_others():
    codes = object_coding(_segmented([Superquadric(a1=2.0, a2=1.0, a3=4.0), None]))
    assert np.isnan(codes[1]).all()
    np.testing.assert_allclose(codes[0, SIZE_COLUMNS], [0.5, 0.25, 1.0])
    assert np.isnan(normalise_sizes(np.full((2, CODE_LENGTH), np.nan))).all()


def test_equivalent_axis_choices_give_one_code():
    # an ellipsoid whose long axis the fit called y, and the same one with it called z
    along_y = Superquadric(a1=0.3, a2=2.0, a3=0.4, e1=0.95, e2=1.1)
    along_z = Superquadric(a1=0.4, a2=0.3, a3=2.0, e1=0.95, e2=1.1)
    np.testing.assert_array_equal(superquadric_code(along_y), superquadric_code(along_z))
    np.testing.assert_allclose(superquadric_code(along_y)[SIZE_COLUMNS], [0.4, 0.3, 2.0])
    # an unbent cylinder with x and y exchanged (taper factors with them)
    wide_x = Superquadric(a1=2.0, a2=1.0, a3=5.0, e1=0.1, e2=1.0, kx=0.3, ky=0.1)
    wide_y = Superquadric(a1=1.0, a2=2.0, a3=5.0, e1=0.1, e2=1.0, kx=0.1, ky=0.3)
    np.testing.assert_array_equal(superquadric_code(wide_x), superquadric_code(wide_y))


def test_bent_or_box_shapes_keep_their_axes():
    bent = Superquadric(a1=1.0, a2=2.0, a3=5.0, e1=0.1, e2=1.0, bend=0.5)
    np.testing.assert_allclose(superquadric_code(bent)[SIZE_COLUMNS], [1.0, 2.0, 5.0])
    box = Superquadric(a1=0.3, a2=2.0, a3=0.4, e1=0.1, e2=0.1)
    np.testing.assert_allclose(superquadric_code(box)[SIZE_COLUMNS], [2.0, 0.3, 0.4])


def test_named_code_slots_hold_the_parameters_of_those_names():
    # bent (no axis swap) with kx + ky > 0 (no sign flip): the code is the parameters as given
    sq = Superquadric(a1=0.3, a2=0.5, a3=0.7, e1=0.2, e2=1.4, kx=0.4, ky=-0.1, bend=0.6)
    code = superquadric_code(sq)
    assert len(coding.CODE_NAMES) == CODE_LENGTH == code.size
    for name in coding.CODE_NAMES:
        assert code[getattr(coding, name.upper())] == getattr(sq, name), name
    np.testing.assert_array_equal(code[coding.EXPONENT_COLUMNS], [sq.e1, sq.e2])
    np.testing.assert_array_equal(code[coding.TAPER_COLUMNS], [sq.kx, sq.ky])
