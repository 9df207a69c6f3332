"""cloud_to_mesh refuses absurd coordinates before open3d sees them (its Poisson
reconstruction segfaulted on points spanning 3e38), and takes every uint32 seed."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.params import SEED_MAX
from gbc_segmentation import CloudToMeshParams, cloud_to_mesh

# Run in a child process: a regression would crash the interpreter, not raise.
_ABSURD_CLOUDS = textwrap.dedent(
    """
    import numpy as np
    from gbc_common.errors import GbcError
    from gbc_segmentation import cloud_to_mesh

    rng = np.random.default_rng(5)
    directions = rng.normal(size=(3000, 3))
    sphere = 0.05 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    little_endian = np.ascontiguousarray(sphere, dtype="<f4").tobytes()
    with np.errstate(invalid="ignore"):
        flagged_big_endian = np.frombuffer(little_endian, dtype=">f4").astype(np.float64)
    flagged_big_endian = flagged_big_endian.reshape(-1, 3)
    flagged_big_endian = flagged_big_endian[np.isfinite(flagged_big_endian).all(axis=1)]
    clouds = {
        "big-endian flag": flagged_big_endian,
        "float32 1e30": (sphere * 2e31).astype(np.float32),
        "float64 1e200": sphere * 1e200,
        "3e38": sphere / 0.05 * 3e38,
    }
    for name, points in clouds.items():
        try:
            cloud_to_mesh(points)
        except GbcError as error:
            print(name, error.code.name, error, flush=True)
        else:
            print(name, "ACCEPTED", flush=True)
    """
)


def test_absurd_clouds_are_refused_without_crashing():
    run = subprocess.run(
        [sys.executable, "-c", _ABSURD_CLOUDS], capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-2000:]}"
    lines = run.stdout.splitlines()
    assert len(lines) == 4, run.stdout
    for line in lines:
        assert " INVALID_INPUT " in line and "outside the sane range" in line, line


def test_a_cloud_too_large_for_any_object_is_refused():
    directions = np.random.default_rng(1).normal(size=(500, 3))
    with pytest.raises(GbcError, match="exceeds") as error:
        cloud_to_mesh(200.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True))
    assert error.value.code is ErrorCode.INVALID_INPUT


def test_every_uint32_seed_is_taken_and_derives_open3d_seed_deterministically():
    directions = np.random.default_rng(2).normal(size=(2000, 3))
    points = 0.05 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    fast = CloudToMeshParams(visibility_views=4, outward_offset=0.0, fine_poisson_depth=0)
    largest = cloud_to_mesh(points, None, fast.replace(seed=SEED_MAX))
    again = cloud_to_mesh(points, None, fast.replace(seed=SEED_MAX))
    assert largest.face_count > 100
    np.testing.assert_array_equal(largest.vertices, again.vertices)
    np.testing.assert_array_equal(largest.faces, again.faces)
    with pytest.raises(GbcError) as error:
        fast.replace(seed=SEED_MAX + 1)
    assert error.value.code is ErrorCode.INVALID_PARAMETER
