"""The offline pipeline: failures come back as statuses, parameter YAML maps onto stages."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh
from gbc_tools.pipeline import load_config, run_pipeline


def test_bad_mesh_is_a_failure_status_not_an_exception():
    result = run_pipeline(ObjectMesh(np.full((3, 3), np.nan), [[0, 1, 2]]))
    assert not result.status.success and result.status.code is ErrorCode.INVALID_INPUT
    assert "NaN" in result.status.message and result.grasp is None


def test_unknown_stage_is_rejected():
    with pytest.raises(GbcError, match="until must be one of"):
        run_pipeline(ObjectMesh(np.eye(3), [[0, 1, 2]]), until="everything")


def test_load_config_reads_the_yaml_sections(tmp_path):
    path = tmp_path / "gbc.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    grasp:\n      fingers: 5\n    superquadric:\n      seed: 3\n"
    )
    config = load_config(path, seed=7)
    assert config.grasp.fingers == 5 and config.fit.seed == 3 and config.seed == 7
    path.write_text("/**:\n  ros__parameters:\n    grasp:\n      fingers: 50\n")
    with pytest.raises(GbcError, match="fingers = 50"):
        load_config(path)
    path.write_text("/**:\n  ros__parameters:\n    gripper:\n      fingers: 5\n")
    with pytest.raises(GbcError, match="unknown section"):
        load_config(path)
