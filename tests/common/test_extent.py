"""The sane coordinate range: absurd magnitudes (1e30 float32, 1e200 float64, 3e38,
subnormal or zero extents, millimetres read as metres) are refused with INVALID_INPUT by
check_extent and ObjectMesh.validate, every real and library mesh is accepted, and no
magnitude raises anything but a GbcError."""

from __future__ import annotations

import glob
from pathlib import Path

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.extent import MAX_COORDINATE, MAX_EXTENT, MIN_EXTENT, check_extent
from gbc_common.meshio import load_labelled, load_mesh
from gbc_common.model import ObjectMesh
from gbc_objects import catalog, make_object

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"
TETRAHEDRON_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
UNIT_TETRAHEDRON = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
# The magnitudes the outside tester used and the edges of the range, both sides.
MAGNITUDES = [
    0.0, 5e-324, 1e-310, 1e-30, 1e-7, 1e-6, 1e-3, 0.3, 10.0, 57.0, 58.0, 1e3, 1e4, 1.0001e4,
    1e30, 1e37, 3e38, 3.4e38, 1e200, 1.7e308,
]  # fmt: skip


def _in_range(points: np.ndarray) -> bool:
    """The stated contract, computed independently of check_extent."""
    with np.errstate(over="ignore", invalid="ignore"):
        points = points.astype(np.float64)
        if not np.isfinite(points).all() or np.abs(points).max() > MAX_COORDINATE:
            return False
        diagonal = np.sqrt((np.ptp(points, axis=0) ** 2).sum())
    return bool(MIN_EXTENT <= diagonal <= MAX_EXTENT)


def _accepted(points: np.ndarray) -> bool:
    try:
        check_extent(points, "test points")
    except GbcError as error:
        assert error.code is ErrorCode.INVALID_INPUT
        assert "test points" in str(error) and "\n" not in str(error)
        return False
    return True


def placed_tetrahedra() -> list[np.ndarray]:
    """Tetrahedra of every magnitude placed at every magnitude (both signs), float32 and
    float64: the family the range must split cleanly."""
    family = []
    with np.errstate(over="ignore"):
        for size in MAGNITUDES:
            for offset in MAGNITUDES:
                for sign in (-1.0, 1.0):
                    points = sign * offset + size * UNIT_TETRAHEDRON
                    family += [points.astype(np.float32), points]
    return family


def random_bit_patterns(count: int = 400) -> list[np.ndarray]:
    """Point arrays of uniformly random bits read as float32 or float64: NaNs, infinities,
    subnormals and every exponent, seeded."""
    rng = np.random.default_rng(0)
    family = []
    for index in range(count):
        rows = int(rng.integers(1, 7))
        if index % 2:
            family.append(rng.integers(0, 2**32, size=(rows, 3), dtype=np.uint32).view(np.float32))
        else:
            family.append(rng.integers(0, 2**63, size=(rows, 3), dtype=np.uint64).view(np.float64))
    return family


def test_every_magnitude_is_accepted_in_range_or_refused_with_invalid_input():
    family = placed_tetrahedra() + random_bit_patterns()
    outcomes = [_accepted(points) for points in family]
    for points, accepted in zip(family, outcomes, strict=True):
        assert accepted == _in_range(points), points
    # The family holds both outcomes, so the test can tell a check that refuses everything.
    assert 0 < sum(outcomes) < len(outcomes)


def test_mesh_validation_applies_the_same_range():
    for points in placed_tetrahedra():
        mesh = ObjectMesh(points, TETRAHEDRON_FACES)
        try:
            mesh.validate()
        except GbcError as error:
            assert error.code is ErrorCode.INVALID_INPUT
            assert not _in_range(points), (points, error)
        else:
            assert _in_range(points), points


@pytest.mark.parametrize(
    ("scale", "offset", "message"),
    [
        (1e37, 0.0, "outside the sane range"),
        (3e38, 0.0, "outside the sane range"),
        (1e-3, 2e4, "outside the sane range"),
        (200.0, 0.0, "exceeds the 100 m"),
        (1e-9, 0.0, "below the 1e-06 m"),
        (0.0, 1.0, "below the 1e-06 m"),
    ],
)
def test_absurd_meshes_are_refused_naming_the_problem(scale, offset, message):
    mesh = ObjectMesh(offset + scale * UNIT_TETRAHEDRON, TETRAHEDRON_FACES)
    with pytest.raises(GbcError, match=message) as error:
        mesh.validate()
    assert error.value.code is ErrorCode.INVALID_INPUT


def test_a_millimetre_mesh_read_as_metres_is_refused_with_the_units_hint():
    mug = make_object("mug", target_vertices=700).mesh
    in_millimetres = ObjectMesh(mug.vertices * 1000.0, mug.faces)
    with pytest.raises(GbcError, match="--units mm"):
        in_millimetres.validate()
    # A mesh that is absurd in millimetres too gets no such hint.
    with pytest.raises(GbcError) as error:
        ObjectMesh(mug.vertices * 1e9, mug.faces).validate()
    assert "--units mm" not in str(error.value)


def test_nan_coordinates_are_still_named():
    with pytest.raises(GbcError, match="NaN or inf"):
        check_extent(np.array([[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0]]), "points")


def test_no_points_is_left_to_the_caller():
    check_extent(np.zeros((0, 3)), "points")


def test_every_library_object_is_in_range():
    for name in catalog():
        make_object(name, target_vertices=700).mesh.validate()


@pytest.mark.skipif(not SHARED.is_dir(), reason="shared data not present")
def test_every_real_mesh_is_in_range():
    paths = sorted(glob.glob(str(SHARED / "objects" / "*.npz")))
    meshes = [load_labelled(path).mesh for path in paths]
    meshes += [load_mesh(path) for path in sorted(glob.glob(str(SHARED / "psb-dev" / "*.ply")))]
    assert len(meshes) >= 30
    for mesh in meshes:
        mesh.validate()
