"""Replays the committed bag of 12 objects through the running pipeline (every stage its
own process) and fails on a regression: a changed handle or segmentation, lost force
closure, epsilon more than 5 % below the recording, a changed outcome.
After an intended change: `./gbc bag rebase tests/regression/data/objects_bag`."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from gbc_tools.regression import compare, expected_outputs, inputs_of, replay

pytestmark = [pytest.mark.ros, pytest.mark.slow]
BAG = Path(__file__).parent / "data" / "objects_bag"


def test_committed_bag_replays_without_regression(suite, test_node):
    expected = expected_outputs(BAG)
    inputs = inputs_of(BAG)
    assert len(inputs) >= 10 and len(expected) == len(inputs)
    actual = replay(test_node, inputs, timeout=300)
    assert compare(expected, actual) == []
