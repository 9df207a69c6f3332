"""Property tests of the one-depth-view entry points that need no ROS: the depth image to
points conversion the gbc/view/depth node and the plan_view_grasps service use
(gbc_common.camera.depth_image_points, through CameraIntrinsics), and `gbc view DEPTH`'s
reading of its files (.npy, .png, a camera YAML or --intrinsics).

The invariant: for ANY image, encoding and camera the conversion returns an organized
cloud (H, W, 3) of float64 whose z is the image's depth in metres where there is a
reading and NaN elsewhere, or raises GbcError(INVALID_INPUT / INVALID_PARAMETER) with a
message (one line, but for PyYAML's own); never another exception.
Runs are derandomized, as the other property tests.
"""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path

import numpy as np
import pytest
from hostile_inputs import any_dtypes, fuzz_settings
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as npst

from gbc_common.camera import MAX_PIXELS, CameraIntrinsics, depth_image_points, depth_in_metres
from gbc_common.errors import ErrorCode, GbcError

CODES = (ErrorCode.INVALID_INPUT, ErrorCode.INVALID_PARAMETER)
HOSTILE_DEPTHS = (math.nan, math.inf, -math.inf, -1.0, 0.0, -0.0, 1e-45, 1e30, 3.4e38, 1e300, 0.7, 1.2)
HOSTILE_CAMERA = (0.0, -1.0, math.nan, math.inf, -math.inf, 1e-300, 1e300, 525.0, 319.5)
depths = st.one_of(st.floats(0.2, 3.0), st.sampled_from(HOSTILE_DEPTHS), st.floats())
shapes = st.one_of(npst.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=8),
                   npst.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5))


@st.composite
def images(draw, encoding: str) -> np.ndarray:
    """A depth image as a node decodes it by its encoding (16UC1: uint16 mm, 32FC1: float32
    m; any other: either, or float64), any shape."""
    dtype = {"16UC1": np.uint16, "32FC1": np.float32}.get(encoding) or draw(
        st.sampled_from([np.uint16, np.float32, np.float64]))
    shape = draw(shapes)
    if dtype is np.uint16:
        return draw(npst.arrays(dtype, shape))
    with np.errstate(over="ignore"):
        return draw(npst.arrays(np.float64, shape, elements=depths)).astype(dtype)


def _side(draw, real: int):
    return draw(st.one_of(st.just(real), st.just(real), st.just(real), st.integers(-2, 10),
                          st.sampled_from([2**31, MAX_PIXELS + 1, 4097]), st.just(float(real))))


def _value(draw, usual: float) -> float:
    return draw(st.one_of(st.just(usual), st.just(usual), st.sampled_from(HOSTILE_CAMERA), st.floats()))


@st.composite
def cameras(draw, image: np.ndarray) -> dict:
    """Intrinsics mostly matching the image, now and then any size, focal length, centre."""
    height, width = image.shape[:2] if image.ndim >= 2 else (1, 1)
    return {"width": _side(draw, width), "height": _side(draw, height), "fx": _value(draw, 525.0),
            "fy": _value(draw, 525.0), "cx": _value(draw, (width - 1) / 2),
            "cy": _value(draw, (height - 1) / 2)}


def _outcome(call, one_line: bool = True):
    """call()'s result, or None when it raised a proper GbcError (on one line if asked)."""
    try:
        return call()
    except GbcError as error:
        assert error.code in CODES, f"{error.code!r}: {error}"
        assert str(error).strip() and not (one_line and "\n" in str(error)), repr(str(error))
    return None


def _assert_organized_cloud(points: np.ndarray, image: np.ndarray, encoding: str) -> None:
    assert points.dtype == np.float64 and points.shape == (*image.shape, 3)
    metres = depth_in_metres(image, encoding)
    reading = np.isfinite(metres)
    assert np.all(metres[reading] > 0.0)
    np.testing.assert_array_equal(points[..., 2][reading], metres[reading])
    assert np.all(np.isnan(points[~reading]))
    assert not np.isnan(points[reading]).any(), "a depth reading gave a NaN x or y"


@fuzz_settings(max_examples=150)
@given(data=st.data(), encoding=st.sampled_from(["16UC1", "32FC1", "32FC1", "16UC1", "mono8", ""]))
def test_depth_image_points_gives_an_organized_cloud_or_refuses(data, encoding):
    image = data.draw(images(encoding))
    camera = data.draw(cameras(image))
    points = _outcome(lambda: depth_image_points(image, encoding, CameraIntrinsics(**camera)))
    if points is not None:
        assert encoding in ("16UC1", "32FC1")
        _assert_organized_cloud(points, image, encoding)


@st.composite
def depth_files(draw) -> tuple[str, bytes]:
    """(suffix, bytes): .npy of any dtype and shape (pickled objects among them), 16-bit or
    other PNGs, cut or flipped, and random bytes."""
    kind = draw(st.sampled_from(["npy", "npy", "png", "cut", "random", "other suffix"]))
    if kind in ("npy", "cut"):
        dtype = draw(st.one_of(st.sampled_from([np.dtype(np.uint16), np.dtype(np.float32)]), any_dtypes))
        array = draw(npst.arrays(dtype, draw(shapes)))
        if draw(st.integers(0, 9)) == 0:
            array = np.array([object(), 1.5], dtype=object)
        buffer = io.BytesIO()
        np.lib.format.write_array(buffer, array, allow_pickle=True)
        data = buffer.getvalue()
        if kind == "cut":
            data = data[: draw(st.integers(0, len(data)))]
        return ".npy", data
    if kind == "png":
        from PIL import Image

        mode = draw(st.sampled_from(["I;16", "I;16", "L", "RGB", "F"]))
        width, height = draw(st.integers(1, 8)), draw(st.integers(1, 8))
        buffer = io.BytesIO()
        Image.new(mode, (width, height)).save(buffer, format="TIFF" if mode == "F" else "PNG")
        data = bytearray(buffer.getvalue())
        for _ in range(draw(st.integers(0, 2))):
            position = draw(st.integers(0, len(data) - 1))
            data[position] ^= draw(st.integers(1, 255))
        return ".png", bytes(data)
    if kind == "random":
        return draw(st.sampled_from([".npy", ".png"])), draw(st.binary(max_size=200))
    return draw(st.sampled_from([".tif", ".exr", ""])), draw(st.binary(max_size=20))


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("view_files")


def _view_points(path: Path, camera: argparse.Namespace):
    """What `gbc view DEPTH` does with its files before the pipeline."""
    from gbc_tools.commands.view import read_camera, read_depth

    image, encoding = read_depth(path)
    points = depth_image_points(image, encoding, read_camera(camera, image.shape[1], image.shape[0]))
    return image, encoding, points


CAMERA_YAMLS = (
    "image_width: {w}\nimage_height: {h}\ncamera_matrix:\n  data: [525, 0, 3.5, 0, 525, 3.5, 0, 0, 1]\n",
    "image_width: {w}\nimage_height: {h}\ncamera_matrix:\n  data: [0, 0, 0, 0, 0, 0, 0, 0, 0]\n",
    "image_width: {w}\nimage_height: {h}\ncamera_matrix:\n  data: [525, 0, 3.5]\n",
    "image_width: -{w}\nimage_height: {h}\ncamera_matrix:\n  data: [525, 0, 3.5, 0, 525, 3.5, 0, 0, 1]\n",
    "image_width: 8\nimage_height: 8\ncamera_matrix:\n  data: [525, 0, 3.5, 0, 525, 3.5, 0, 0, 1]\n",
    "image_width: abc\ncamera_matrix: 7\n",
    "!!python/object/apply:os.system ['touch {canary}']\n",
    "[unclosed\n",
)


@fuzz_settings(max_examples=100)
@given(file=depth_files(), data=st.data())
def test_gbc_view_files_give_points_or_refuse(workdir, file, data):
    canary = workdir / "UNSAFE_YAML"
    suffix, content = file
    path = workdir / f"depth{suffix}"
    path.write_bytes(content)
    if data.draw(st.booleans()):
        camera = argparse.Namespace(camera_info=None, intrinsics=[data.draw(st.sampled_from(HOSTILE_CAMERA))
                                                                  for _ in range(4)])
    else:
        yaml_path = workdir / "camera.yaml"
        yaml_path.write_text(data.draw(st.sampled_from(CAMERA_YAMLS)).format(w=4, h=4, canary=canary))
        camera = argparse.Namespace(camera_info=yaml_path, intrinsics=None)
    # A YAML parser error keeps PyYAML's several lines (where in the file): not one_line.
    result = _outcome(lambda: _view_points(path, camera), one_line=False)  # None: refused
    assert not canary.exists(), "the camera YAML ran code"
    if result is not None:
        image, encoding, points = result
        assert image.ndim == 2 and image.dtype.kind in "uf"
        _assert_organized_cloud(points, image, encoding)


def test_gbc_view_refuses_an_empty_npy(workdir):
    from gbc_tools.commands.view import read_depth

    path = workdir / "empty.npy"
    path.write_bytes(b"")
    with pytest.raises(GbcError) as error:
        read_depth(path)
    assert error.value.code is ErrorCode.INVALID_INPUT


def test_gbc_view_refuses_a_depth_image_larger_than_any_camera_before_reading_it(workdir):
    from gbc_tools.commands.view import MAX_DEPTH_PIXELS, read_depth

    side = int(np.sqrt(MAX_DEPTH_PIXELS)) + 1
    header = workdir / "header_only.npy"
    with open(header, "wb") as file:  # a header claiming side x side floats, and no data
        np.lib.format.write_array_header_1_0(file, {"descr": "<f4", "fortran_order": False,
                                                    "shape": (side, side)})
    big = workdir / "big.npy"
    np.save(big, np.zeros((side, side), dtype=np.uint16))
    for path in (header, big):
        with pytest.raises(GbcError) as refused:
            read_depth(path)
        assert refused.value.code is ErrorCode.INVALID_INPUT and str(path) in str(refused.value)
