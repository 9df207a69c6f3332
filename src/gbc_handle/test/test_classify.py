"""choose_handle on segmented objects, including the awkward inputs of the issue."""

import numpy as np
import pytest

from gbc_common.coding import E1, E2
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Part, SegmentedObject, Superquadric
from gbc_handle.classify import choose_handle
from gbc_handle.params import HandleParams


def _object(codes, labels=None, degenerate=()):
    """A segmented object whose part i has a superquadric with code row i (None -> no fit)."""
    count = len(codes)
    labels = list(range(count)) if labels is None else labels
    parts = []
    for i, code in enumerate(codes):
        sq = None if code is None else Superquadric(*code, degenerate=i in degenerate)
        parts.append(Part(label=labels[i], face_count=1, superquadric=sq))
    mesh = ObjectMesh(np.eye(3), np.zeros((count, 3), dtype=int))
    return SegmentedObject(mesh, np.array(labels), parts)


@pytest.fixture
def params(tmp_path, make_ranking_model):
    path = make_ranking_model(E1).save(tmp_path / "ranking.json")
    return HandleParams(weights_path=str(path))


def test_handle_is_a_label_value_and_input_is_untouched(params, make_codes):
    codes = make_codes(5, 3)
    labels = [10, 4, 7, 2, 30]
    segmented = _object(codes, labels)
    result = choose_handle(segmented, params)
    assert result.handle_part == labels[int(np.argmax(codes[:, E1]))]
    assert all(np.isnan(part.handle_score) for part in segmented.parts)
    assert segmented.handle_part == -1
    scores = [part.handle_score for part in result.parts]
    assert result.part(result.handle_part).handle_score == max(scores)
    assert all(0.0 <= s <= 1.0 for s in scores)


def test_both_reductions_agree_on_a_consistent_classifier(params, make_codes):
    codes = make_codes(6, 4)
    for reduction in ("round_robin", "pairwise"):
        for seed in range(3):
            chosen = choose_handle(_object(codes), params.replace(reduction=reduction, seed=seed))
            assert chosen.handle_part == int(np.argmax(codes[:, E1]))


def test_one_part_object_is_its_own_handle_even_without_a_fit(params):
    result = choose_handle(_object([None], labels=[3]), params)
    assert result.handle_part == 3 and result.parts[0].handle_score == 1.0


def test_degenerate_and_nan_parts_are_left_out(params, make_codes):
    codes = make_codes(4, 5)
    codes[:, E1] = [0.5, 1.9, 1.8, 0.2]  # part 1 would win, part 2 next
    nan_codes = [list(row) for row in codes]
    nan_codes[2][E2] = float("nan")
    result = choose_handle(_object(nan_codes, degenerate={1}), params)
    assert result.handle_part == 0
    assert result.parts[1].handle_score == 0.0 and result.parts[2].handle_score == 0.0
    assert all(np.isfinite(part.handle_score) for part in result.parts)


def test_single_usable_part_wins(params, make_codes):
    codes = [list(row) for row in make_codes(3, 6)]
    result = choose_handle(_object([codes[0], None, codes[2]], degenerate={2}), params)
    assert result.handle_part == 0 and result.parts[0].handle_score == 1.0


def test_no_usable_part_is_a_no_handle_error(params):
    with pytest.raises(GbcError) as error:
        choose_handle(_object([None, None]), params)
    assert error.value.code == ErrorCode.NO_HANDLE


def test_twenty_parts(params, make_codes):
    codes = make_codes(20, 7)
    result = choose_handle(_object(codes), params)
    assert result.handle_part == int(np.argmax(codes[:, E1]))
    assert len({part.handle_score for part in result.parts}) == 20


def test_bad_input_and_parameters(params, make_codes):
    with pytest.raises(GbcError) as error:
        choose_handle(_object([]), params)
    assert error.value.code == ErrorCode.INVALID_INPUT
    with pytest.raises(GbcError):
        choose_handle(_object(make_codes(2, 0), labels=[1, 1]), params)
    with pytest.raises(GbcError) as error:
        HandleParams(reduction="vote").validate()
    assert error.value.code == ErrorCode.INVALID_PARAMETER
