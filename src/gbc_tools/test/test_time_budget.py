"""run_pipeline keeps to its time budget on pathological inputs and never raises for a bug
inside a stage (the outside tester's report: a 2 s budget answered after 15-124 s)."""

from __future__ import annotations

import time

import pytest

# The stage libraries are imported here, so the timed calls do not pay for first imports.
import gbc_grasp.hand_planner
import gbc_handle
import gbc_segmentation
import gbc_superquadric
from gbc_common.errors import ErrorCode, GbcError
from gbc_objects import make_object
from gbc_tools.pipeline import STAGES, run_pipeline

# Generous enough that machine noise cannot make it flaky: each stage checks the deadline
# at least every ~0.1 s on these inputs, the bound allows 0.2 s.
BUDGET = 2.0


@pytest.mark.parametrize("fixture", ["fragmented_mug_mesh", "random_triangle_mesh"])
def test_pathological_inputs_answer_within_the_budget(request, fixture):
    mesh = request.getfixturevalue(fixture)
    started = time.perf_counter()
    result = run_pipeline(mesh, time_budget=BUDGET)
    elapsed = time.perf_counter() - started
    status = result.status
    assert elapsed <= 1.1 * BUDGET, (elapsed, status)
    assert status.code is not ErrorCode.INTERNAL_ERROR, status.message
    if status.code is ErrorCode.TIMEOUT:
        assert status.stage in STAGES and status.message.startswith(status.stage)
    timings = status.timings
    assert "segmentation" in timings and timings["total"] == pytest.approx(elapsed, abs=0.05)


def test_a_budget_used_up_in_segmentation_names_it(random_triangle_mesh):
    result = run_pipeline(random_triangle_mesh, time_budget=0.02)
    status = result.status
    assert status.code is ErrorCode.TIMEOUT and status.stage == "segmentation"
    assert result.segmented is None and {"segmentation", "total"} <= set(status.timings)


def test_the_cap_keeps_the_unbudgeted_random_triangles_short(random_triangle_mesh):
    # Every part of random triangles is flat (degenerate): no handle, but an answer.
    result = run_pipeline(random_triangle_mesh, until="handle")
    assert result.status.code is ErrorCode.NO_HANDLE and result.status.stage == "handle"
    parts = result.segmented.parts
    assert len(parts) > 3000 and all(part.superquadric.degenerate for part in parts)
    assert "..." in result.status.message and len(result.status.message) < 300


@pytest.fixture(scope="module")
def mug():
    return make_object("mug").mesh


@pytest.mark.parametrize(
    ("module", "function", "stage"),
    [
        (gbc_segmentation, "segment", "segmentation"),
        (gbc_superquadric, "fit_parts", "superquadric"),
        (gbc_handle, "choose_handle", "handle"),
        (gbc_grasp.hand_planner, "plan_grasps", "grasp"),
    ],
)
def test_a_bug_in_a_stage_is_an_internal_error_naming_it(monkeypatch, mug, module, function, stage):
    def broken(*args, **kwargs):
        raise ValueError("boom")

    monkeypatch.setattr(module, function, broken)
    result = run_pipeline(mug)
    status = result.status
    assert not status.success and status.code is ErrorCode.INTERNAL_ERROR
    assert status.stage == stage and status.message == "ValueError: boom"
    assert stage in status.timings and "total" in status.timings


def test_a_stage_error_without_a_stage_gets_the_failing_stage(monkeypatch, mug):
    def flat(*args, **kwargs):
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "flat")

    monkeypatch.setattr(gbc_superquadric, "fit_parts", flat)
    status = run_pipeline(mug).status
    assert status.code is ErrorCode.DEGENERATE_GEOMETRY and status.stage == "superquadric"
    assert status.message == "flat"


def test_bad_parameters_fail_as_their_stage(mug):
    import dataclasses

    from gbc_tools.pipeline import PipelineConfig

    config = PipelineConfig()
    config.grasp = dataclasses.replace(config.grasp, fingers=50)  # replace() would validate
    status = run_pipeline(mug, config).status
    assert status.code is ErrorCode.INVALID_PARAMETER and status.stage == "grasp"


def test_a_budget_the_stages_keep_to_still_grasps(mug):
    result = run_pipeline(mug, time_budget=30.0)
    assert result.status.success and result.grasp is not None and result.status.stage == ""
