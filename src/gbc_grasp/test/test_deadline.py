"""plan_grasp under a request deadline: min(time_budget, what is left); TIMEOUT when the
deadline cut the search short with nothing found, or passed before it."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_grasp import GraspParams, plan_grasp

FAST = GraspParams(time_budget=30.0, grasps_to_rank=3, candidate_count=600)


def test_an_expired_deadline_is_a_timeout_naming_the_grasp(two_part):
    deadline = Deadline(1e-6)
    time.sleep(1e-3)
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST, deadline)
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "grasp"


def test_a_deadline_that_cuts_a_fruitless_search_short_is_a_timeout(two_part):
    # No basis reaches Q = 1, so nothing is ever found; the 30 s budget would run out.
    started = time.perf_counter()
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST.replace(threshold=1.0), Deadline(0.5))
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "grasp"
    assert time.perf_counter() - started < 0.5 * 1.1 + 0.1


def test_the_own_budget_still_answers_no_force_closure(two_part):
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST.replace(threshold=1.0, time_budget=0.05), Deadline(60.0))
    assert error.value.code is ErrorCode.NO_FORCE_CLOSURE


def test_a_far_deadline_gives_the_same_grasp(two_part):
    plain = plan_grasp(two_part, FAST)
    timed = plan_grasp(two_part, FAST, Deadline(60.0))
    assert [c.face for c in timed.contacts] == [c.face for c in plain.contacts]
    np.testing.assert_array_equal([c.position for c in timed.contacts],
                                  [c.position for c in plain.contacts])
    assert timed.epsilon == plain.epsilon
