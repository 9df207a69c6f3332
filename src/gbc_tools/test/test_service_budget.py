"""The service's time budget covers the whole answer: it runs from the request's arrival,
time to send the segmented object's parts is kept back from the stages, and a failure
whose parts could no longer be sent within the budget is answered without them (a
3,922-part answer took 0.2-0.4 s to build and deliver after a 0.25 s budget)."""

from __future__ import annotations

import dataclasses
import logging
import time

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import Header

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode
from gbc_objects import make_object
from gbc_tools import service
from gbc_tools.client import GraspRequest, build_request
from gbc_tools.pipeline import PipelineConfig


class _Node:
    """What plan_from_request asks of the service node: its config and its logger."""

    def __init__(self, budget: float) -> None:
        self.budget = budget

    def config(self, request) -> PipelineConfig:
        config = PipelineConfig(seed=0)
        config.grasp = dataclasses.replace(config.grasp, hand="none", fingers=4, time_budget=self.budget)
        return config

    def get_logger(self) -> logging.Logger:
        return logging.getLogger("plan_grasp_service")


@pytest.fixture(scope="module")
def mug_request():
    return build_request(GraspRequest(), make_object("mug", seed=0, target_vertices=400).mesh,
                         header=Header(frame_id="world"))


def test_the_budget_runs_from_the_request_s_arrival(mug_request):
    result = service.plan_from_request(_Node(5.0), mug_request, started=time.monotonic() - 6.0)
    assert result.status.code is ErrorCode.TIMEOUT and result.status.stage == "segmentation"


def test_a_failure_whose_parts_cannot_be_sent_in_time_leaves_them_out(monkeypatch, mug_request):
    monkeypatch.setattr(service, "ANSWER_S_PER_PART", 10.0)  # more than the budget: no part fits
    result = service.plan_from_request(_Node(5.0), mug_request)
    status = result.status
    assert status.code is ErrorCode.TIMEOUT and status.stage == "superquadric"
    assert result.segmented is None and "parts left out of the answer" in status.message


def test_the_time_for_the_parts_is_kept_back_from_the_stages(monkeypatch, mug_request):
    kept: list[float] = []
    keep_back = Deadline.keep_back
    monkeypatch.setattr(Deadline, "keep_back", lambda self, seconds: kept.append(seconds) or
                        keep_back(self, seconds))
    result = service.plan_from_request(_Node(30.0), mug_request)
    assert result.status.success and result.segmented is not None
    parts = len(result.segmented.parts)
    assert kept[-1] == pytest.approx(service.answer_seconds(parts)) and parts >= 2


def test_keep_back_moves_the_end_and_leaves_earlier_sub_deadlines():
    deadline = Deadline(10.0)
    child = deadline.within(10.0)
    deadline.keep_back(9.9)
    assert deadline.remaining() < 0.2 and child.remaining() > 9.0
    deadline.keep_back(-5.0)  # nothing given back
    assert deadline.remaining() < 0.2
