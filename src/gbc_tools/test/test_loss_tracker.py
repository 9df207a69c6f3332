"""The watchdog's rules, on a clock of our own: which inputs a dead stage swallowed."""

from __future__ import annotations

import pytest

from gbc_tools.loss_tracker import LossTracker, ViewObjects

CHAIN = ("cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp")
ENTRIES = {"gbc/cloud": "cloud_to_mesh", "gbc/mesh": "segmentation"}


def key(n: int):
    return (f"obj_{n}", n, 0, "world")


@pytest.fixture
def tracker() -> LossTracker:
    tracker = LossTracker(CHAIN, ENTRIES, take_timeout=5.0, lease=3.0)
    for stage in CHAIN[1:]:
        tracker.alive(stage, f"{stage}#1", 0.0)
    return tracker


def heartbeats(tracker: LossTracker, until: float, skip: str = "") -> None:
    t = 0.0
    while t <= until:
        for instance, stage in list(tracker.instance_stage.items()):
            if instance != skip:
                tracker.alive(stage, instance, t)
        t += 0.5


def through(tracker: LossTracker, n: int, now: float, upto: str = "grasp") -> None:
    """Input n sent and carried through the stages up to `upto` (taken there, not answered)."""
    tracker.sent("gbc/mesh", key(n), None, now)
    for stage in CHAIN[1:]:
        tracker.taken(stage, f"{stage}#1", key(n), None, now)
        if stage == upto:
            return
        tracker.answered(stage, f"{stage}#1", key(n), None, now)


def test_inputs_the_stages_answer_are_never_due(tracker):
    for n in range(5):
        through(tracker, n, 1.0)
        tracker.answered("grasp", "grasp#1", key(n), None, 1.0)
    heartbeats(tracker, 100.0)
    assert tracker.due(100.0) == [] and not tracker.tracked


def test_a_slow_live_stage_is_not_a_dead_one(tracker):
    through(tracker, 0, 1.0, upto="superquadric")
    heartbeats(tracker, 500.0)
    assert tracker.due(500.0) == []


def test_inputs_taken_by_a_node_that_went_silent_are_due_once(tracker):
    for n in range(3):
        through(tracker, n, 1.0, upto="handle")
    through(tracker, 3, 1.0, upto="grasp")
    heartbeats(tracker, 10.0, skip="handle#1")
    lost = tracker.due(10.0)
    assert sorted(item.key for item in lost) == [key(0), key(1), key(2)]
    assert {item.stage for item in lost} == {"handle"}
    assert "died" in lost[0].reason
    assert tracker.due(11.0) == []  # answered once


def test_inputs_sent_while_no_node_of_the_stage_listened_are_due_after_the_timeout(tracker):
    through(tracker, 0, 1.0, upto="segmentation")
    tracker.answered("segmentation", "segmentation#1", key(0), None, 2.0)  # superquadric is down
    tracker.sent("gbc/mesh", key(1), None, 2.0)  # segmentation never takes this one
    heartbeats(tracker, 6.9)
    assert tracker.due(6.9) == []
    lost = {item.key: item for item in tracker.due(7.1)}
    assert lost[key(0)].stage == "superquadric" and lost[key(1)].stage == "segmentation"
    assert "within 5 s" in lost[key(0)].reason


def test_an_input_queued_behind_a_busy_live_node_waits_for_it(tracker):
    through(tracker, 0, 1.0, upto="segmentation")  # a long segmentation: held until 20 s
    tracker.sent("gbc/mesh", key(1), None, 1.5)  # queued behind it, not taken
    heartbeats(tracker, 20.0)
    assert tracker.due(20.0) == []
    tracker.answered("segmentation", "segmentation#1", key(0), None, 20.0)
    tracker.taken("superquadric", "superquadric#1", key(0), None, 20.0)
    heartbeats(tracker, 24.9)
    assert tracker.due(24.9) == []  # the node is free, but not for 5 s yet
    lost = tracker.due(25.1)  # free for 5 s and still not taken: it never got it
    assert [item.key for item in lost] == [key(1)] and lost[0].stage == "segmentation"


def test_a_stage_never_seen_is_not_judged(tracker):
    tracker.sent("gbc/cloud", key(0), None, 1.0)  # no cloud_to_mesh node runs
    heartbeats(tracker, 100.0)
    assert tracker.due(100.0) == []


def test_a_repeat_the_stage_drops_is_not_due(tracker):
    through(tracker, 0, 1.0)
    tracker.answered("grasp", "grasp#1", key(0), None, 1.0)
    tracker.sent("gbc/mesh", key(0), None, 2.0)  # a sensor repeating itself
    tracker.dropped("segmentation", "segmentation#1", key(0), 2.0)
    heartbeats(tracker, 60.0)
    assert tracker.due(60.0) == []


def test_events_crossing_the_answer_do_not_revive_an_input(tracker):
    through(tracker, 0, 1.0)
    tracker.finish(key(0))  # gbc/grasp arrived first
    tracker.answered("handle", "handle#1", key(0), None, 1.1)  # a late event of another node
    heartbeats(tracker, 60.0)
    assert tracker.due(60.0) == []


def test_a_later_stage_event_wins_over_an_earlier_one_arriving_late(tracker):
    tracker.sent("gbc/mesh", key(0), None, 1.0)
    tracker.taken("superquadric", "superquadric#1", key(0), None, 1.2)
    tracker.answered("segmentation", "segmentation#1", key(0), None, 1.3)  # crossed
    heartbeats(tracker, 60.0)
    assert tracker.due(60.0) == []  # held by a live superquadric node


def test_a_restarted_node_serves_while_its_predecessors_inputs_are_answered(tracker):
    through(tracker, 0, 1.0, upto="segmentation")
    heartbeats(tracker, 3.0, skip="segmentation#1")
    tracker.alive("segmentation", "segmentation#2", 3.0)
    tracker.sent("gbc/mesh", key(1), None, 3.5)
    tracker.taken("segmentation", "segmentation#2", key(1), None, 3.5)
    heartbeats(tracker, 10.0, skip="segmentation#1")
    lost = tracker.due(10.0)
    assert [item.key for item in lost] == [key(0)]


def test_memory_is_bounded_whatever_never_gets_answered():
    tracker = LossTracker(CHAIN, ENTRIES, capacity=1000)
    for n in range(5000):
        tracker.sent("gbc/cloud", key(n), None, float(n))  # no cloud_to_mesh node: never judged
        tracker.finish(key(n + 100_000))
    assert len(tracker.tracked) == 1000 and len(tracker.finished) == 1000
    assert key(4999) in tracker.tracked and key(0) not in tracker.tracked


def test_a_views_objects_are_named_whatever_order_the_topics_deliver_them_in():
    views = ViewObjects()
    views.published("view_7_000000000/object_0")  # read before the view's cloud
    views.sent("view_7_000000000")
    views.published("view_7_000000000/object_1")
    views.published("view_8_000000000/object_0")
    views.published("scanner_object")  # not a view's
    assert views.answered("view_7_000000000") == ["view_7_000000000/object_0", "view_7_000000000/object_1"]
    assert views.answered("view_7_000000000") == []  # forgotten once answered
    assert views.answered("view_9_000000000") == []
    assert list(views.views) == ["view_8_000000000"]


def test_a_mesh_read_after_its_views_answer_is_not_kept_until_the_view_is_sent_again():
    views = ViewObjects()
    views.sent("view_7_000000000")
    views.published("view_7_000000000/object_0")
    assert views.answered("view_7_000000000") == ["view_7_000000000/object_0"]
    views.published("view_7_000000000/object_1")  # late: its summary was read first
    assert "view_7_000000000" not in views.views
    views.sent("view_7_000000000")  # sent again: publishes the same ids once each
    views.published("view_7_000000000/object_0")
    views.published("view_7_000000000/object_0")
    assert views.answered("view_7_000000000") == ["view_7_000000000/object_0"]


def test_view_memory_is_bounded():
    views = ViewObjects(capacity=100)
    for n in range(1000):
        views.published(f"view_{n}_000000000/object_0")
    assert len(views.views) == 100 and "view_999_000000000" in views.views
    for n in range(1000):
        views.answered(f"view_{n}_000000000")
    assert len(views.done) == 100 and not views.views
