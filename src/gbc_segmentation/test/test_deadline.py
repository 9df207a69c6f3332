"""segment keeps to a deadline: it checks it between steps and every merge round."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_objects.catalog import make_object
from gbc_segmentation import segment


class ExpiresAfter(Deadline):
    """A deadline that passes after `checks` checks (counts where a stage looks)."""

    def __init__(self, checks: float) -> None:
        super().__init__(None)
        self.checks, self.stages = checks, []

    def check(self, stage: str) -> None:
        self.stages.append(stage)
        if len(self.stages) > self.checks:
            raise GbcError(ErrorCode.TIMEOUT, f"{stage}: expired", stage=stage)


@pytest.fixture(scope="module")
def mug():
    return make_object("mug", 0, 1000).mesh


def test_an_expired_deadline_is_a_timeout_naming_segmentation(mug):
    deadline = Deadline(1e-6)
    time.sleep(1e-3)
    with pytest.raises(GbcError) as error:
        segment(mug, deadline=deadline)
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "segmentation"


def test_every_check_can_stop_it_and_a_far_deadline_changes_nothing(mug):
    counter = ExpiresAfter(float("inf"))
    reference = segment(mug, deadline=counter)
    assert set(counter.stages) == {"segmentation"} and len(counter.stages) >= 6  # merge rounds too
    np.testing.assert_array_equal(segment(mug).face_labels, reference.face_labels)
    np.testing.assert_array_equal(segment(mug, deadline=Deadline(60.0)).face_labels, reference.face_labels)
    for checks in range(len(counter.stages)):
        with pytest.raises(GbcError) as error:
            segment(mug, deadline=ExpiresAfter(checks))
        assert error.value.code is ErrorCode.TIMEOUT
