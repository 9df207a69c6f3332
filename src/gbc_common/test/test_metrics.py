"""The shared segmentation scores against brute-force definitions."""

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gbc_common.metrics import best_part_iou, face_iou, part_precision, rand_error


def brute_rand_error(predicted, truth) -> float:
    pairs = list(itertools.combinations(range(len(predicted)), 2))
    disagree = sum((predicted[i] == predicted[j]) != (truth[i] == truth[j]) for i, j in pairs)
    return disagree / len(pairs)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), min_size=2, max_size=25))
def test_rand_error_counts_disagreeing_pairs(labels):
    predicted, truth = (np.array(column) for column in zip(*labels, strict=True))
    assert abs(rand_error(predicted, truth) - brute_rand_error(predicted, truth)) < 1e-12


def test_rand_error_ignores_label_names():
    assert rand_error(np.array([0, 0, 1, 1]), np.array([5, 5, 7, 7])) == 0.0
    assert rand_error(np.array([0, 0, 0, 0]), np.array([0, 1, 2, 3])) == 1.0


def test_ious_and_precision():
    a = np.array([True, True, False, False])
    assert abs(face_iou(a, np.array([True, False, True, False])) - 1 / 3) < 1e-12
    assert face_iou(a, a) == 1.0 and face_iou(a & ~a, a & ~a) == 0.0
    labels = np.array([0, 0, 1, 1, 1])
    handle = np.array([False, False, True, True, False])
    assert abs(best_part_iou(labels, handle) - 2 / 3) < 1e-12
    assert abs(part_precision(labels, 1, handle) - 2 / 3) < 1e-12
    assert part_precision(labels, 7, handle) == 0.0
