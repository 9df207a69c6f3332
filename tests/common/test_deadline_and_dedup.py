"""Deadlines that stages check, and the duplicate-delivery keys of the stage nodes."""

from __future__ import annotations

import math
import time

import pytest

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.dedup import RecentKeys
from gbc_common.errors import ErrorCode, GbcError


def test_deadline_expires_and_names_the_stage():
    deadline = Deadline(0.05)
    deadline.check("segmentation")  # not yet
    assert 0.0 < deadline.remaining() <= 0.05
    time.sleep(0.06)
    assert deadline.expired()
    with pytest.raises(GbcError) as info:
        deadline.check("superquadric")
    assert info.value.code is ErrorCode.TIMEOUT and info.value.stage == "superquadric"
    assert "0.05 s" in str(info.value)
    assert deadline.capped(10.0) == 0.0


def test_no_deadline_never_expires():
    deadline = as_deadline(None)
    assert deadline.remaining() == math.inf and not deadline.expired()
    deadline.check("grasp")
    assert deadline.capped(3.0) == 3.0


@pytest.mark.parametrize("seconds", [0.0, -1.0, math.nan])
def test_a_budget_must_be_positive(seconds):
    with pytest.raises(GbcError) as info:
        Deadline(seconds)
    assert info.value.code is ErrorCode.INVALID_PARAMETER


def test_recent_keys_remember_the_last_capacity_keys():
    recent = RecentKeys(3)
    assert [recent.seen(k) for k in ("a", "b", "a", "c", "d")] == [False, False, True, False, False]
    assert not recent.seen("b")  # pushed out by c and d ("a" was refreshed)
    assert recent.seen("d") and recent.seen("b")
    off = RecentKeys(0)
    assert not off.seen("a") and not off.seen("a")


def test_a_repeat_long_after_the_first_copy_is_a_new_request():
    recent = RecentKeys(10, seconds=30.0)
    assert not recent.seen("bag object", now=0.0)
    assert recent.seen("bag object", now=29.0)  # a second suite's copy
    assert not recent.seen("bag object", now=31.0)  # the bag replayed again
    assert recent.seen("bag object", now=32.0)


def test_input_keys_tell_geometry_stamp_and_id_apart():
    pytest.importorskip("rclpy")
    from std_msgs.msg import Header

    from gbc_common.dedup import input_key
    from gbc_objects.hostile import small_sphere
    from gbc_ros import convert

    def message(index: int, sec: int, object_id: str | None = None):
        header = Header(frame_id="world")
        header.stamp.sec = sec
        msg = convert.mesh_to_msg(small_sphere(index), header)
        if object_id is not None:
            msg.object_id = object_id
        return msg

    same = input_key(message(0, 1)), input_key(message(0, 1))
    assert same[0] == same[1]
    assert input_key(message(0, 2)) != same[0]  # new stamp: a new request
    assert input_key(message(1, 1, "sphere_0")) != same[0]  # same id and stamp, other geometry
