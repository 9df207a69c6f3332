"""One seed feeds every stage and PlanGrasp.seed is a uint32: every stage's seed takes the
whole range [0, 2^32 - 1], through the parameters and through the pipeline."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.params import SEED_MAX
from gbc_grasp import GraspParams
from gbc_handle import HandleParams
from gbc_objects import make_object
from gbc_segmentation import CloudToMeshParams, SegmentationParams
from gbc_superquadric import FitParams
from gbc_tools.pipeline import PipelineConfig, run_pipeline

PARAMS = [SegmentationParams, CloudToMeshParams, FitParams, HandleParams, GraspParams]


@pytest.mark.parametrize("params", PARAMS, ids=lambda cls: cls.__name__)
def test_every_stage_seed_spans_uint32(params):
    assert SEED_MAX == 2**32 - 1
    for seed in (0, 2**31, SEED_MAX):
        assert params(seed=seed).validate().seed == seed
    for seed in (-1, SEED_MAX + 1):
        with pytest.raises(GbcError) as error:
            params(seed=seed).validate()
        assert error.value.code is ErrorCode.INVALID_PARAMETER


@pytest.fixture(scope="module")
def mug():
    return make_object("mug", target_vertices=700).mesh


@pytest.mark.parametrize("reduction", ["round_robin", "pairwise"])
def test_the_largest_seed_runs_the_whole_pipeline_deterministically(mug, reduction):
    config = PipelineConfig(seed=SEED_MAX, handle=HandleParams(reduction=reduction))
    first, again = run_pipeline(mug, config), run_pipeline(mug, config)
    assert first.status.success, first.status.message
    assert first.grasp.force_closure
    np.testing.assert_array_equal(first.segmented.face_labels, again.segmented.face_labels)
    assert [c.face for c in first.grasp.contacts] == [c.face for c in again.grasp.contacts]
