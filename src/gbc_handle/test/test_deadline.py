"""The handle stage keeps to a deadline, classifies many parts in bounded batches and names
at most a few labels in its errors."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric
from gbc_handle import reduce as reduce_module
from gbc_handle.classify import choose_handle
from gbc_handle.params import HandleParams
from gbc_handle.reduce import pairwise_reduction, reduce_parts, round_robin


def expired() -> Deadline:
    deadline = Deadline(1e-6)
    time.sleep(1e-3)
    return deadline


def _object(codes, degenerate=False) -> SegmentedObject:
    parts = [Part(label=i, face_count=1, superquadric=Superquadric(*code, degenerate=degenerate))
             for i, code in enumerate(codes)]
    mesh = ObjectMesh(np.eye(3), np.zeros((len(codes), 3), dtype=int))
    return SegmentedObject(mesh, np.arange(len(codes)), parts)


def test_round_robin_in_small_batches_gives_the_same_scores(monkeypatch, make_random_model, make_codes):
    model = make_random_model(5)
    codes = make_codes(9, 2)
    winner, scores = round_robin(codes, model)
    monkeypatch.setattr(reduce_module, "PAIR_BATCH", 5)  # one first part per batch
    batched_winner, batched = round_robin(codes, model)
    assert batched_winner == winner
    np.testing.assert_allclose(batched, scores, rtol=1e-12)


@pytest.mark.parametrize("method", ["round_robin", "pairwise"])
def test_an_expired_deadline_stops_the_reduction(make_random_model, make_codes, method):
    with pytest.raises(GbcError) as error:
        reduce_parts(make_codes(4, 0), make_random_model(0), method, 0, expired())
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "handle"
    # A far deadline changes nothing.
    codes, model = make_codes(6, 1), make_random_model(1)
    far = Deadline(60.0)
    assert round_robin(codes, model, far)[0] == round_robin(codes, model)[0]
    assert pairwise_reduction(codes, model, 3, far)[0] == pairwise_reduction(codes, model, 3)[0]


def test_choose_handle_with_an_expired_deadline_is_a_timeout(make_codes):
    with pytest.raises(GbcError) as error:
        choose_handle(_object(make_codes(3, 0)), HandleParams(), expired())
    assert error.value.code is ErrorCode.TIMEOUT and error.value.stage == "handle"


def test_no_usable_part_among_many_names_a_few_labels(make_codes):
    with pytest.raises(GbcError) as error:
        choose_handle(_object(make_codes(500, 0), degenerate=True))
    message = str(error.value)
    assert error.value.code is ErrorCode.NO_HANDLE and "none of the 500 parts" in message
    assert "19, ..." in message and len(message) < 300
