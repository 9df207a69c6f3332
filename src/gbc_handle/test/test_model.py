"""The numpy inference model: antisymmetry, agreement with torch, weights file round trip."""

import json

import numpy as np
import pytest
import torch

from gbc_common.coding import E2, SIZE_COLUMNS
from gbc_common.errors import ErrorCode, GbcError
from gbc_handle.model import SHIPPED_WEIGHTS, HandleModel, load_model, pair_inputs
from gbc_handle.network import PairMLP


def test_swapping_the_parts_swaps_the_answer_exactly(make_codes, make_random_model):
    model = make_random_model(1)
    a, b = make_codes(50, 2), make_codes(50, 3)
    np.testing.assert_array_equal(model.pair_score(a, b), -model.pair_score(b, a))
    np.testing.assert_allclose(model.first_is_handle(a, b) + model.first_is_handle(b, a), 1.0)


def test_pair_score_ignores_the_objects_scale(make_codes, make_random_model):
    model = make_random_model(4)
    a, b = make_codes(20, 5), make_codes(20, 6)
    scaled_a, scaled_b = a.copy(), b.copy()
    scaled_a[:, SIZE_COLUMNS] *= 7.5
    scaled_b[:, SIZE_COLUMNS] *= 7.5
    np.testing.assert_allclose(model.pair_score(a, b), model.pair_score(scaled_a, scaled_b))


def test_pair_inputs_divide_by_the_pairs_largest_size():
    a = np.array([[2.0, 1.0, 4.0, 1, 1, 0, 0, 0]])
    b = np.array([[1.0, 1.0, 8.0, 1, 1, 0, 0, 0]])
    na, nb = pair_inputs(a, b)
    np.testing.assert_allclose(na[0, :3], [0.25, 0.125, 0.5])
    np.testing.assert_allclose(nb[0, :3], [0.125, 0.125, 1.0])


def test_numpy_forward_pass_matches_the_torch_network(make_codes):
    torch.manual_seed(0)
    net = PairMLP(7, np.full(8, 0.2), np.full(8, 1.5))
    model = net.to_model({})
    a, b = pair_inputs(make_codes(30, 7), make_codes(30, 8))
    with torch.no_grad():
        expected = net(torch.from_numpy(a), torch.from_numpy(b)).numpy()
    np.testing.assert_allclose(model.pair_score(a, b), expected, rtol=1e-12, atol=1e-12)


def test_weights_file_round_trips(tmp_path, make_codes, make_random_model):
    model = make_random_model(9, hidden=3)
    model.metadata = {"seed": 3, "data_version": "x"}
    path = model.save(tmp_path / "w.json")
    loaded = load_model(path)
    assert loaded.metadata == model.metadata and loaded.hidden_units == 3
    a, b = make_codes(10, 1), make_codes(10, 2)
    np.testing.assert_array_equal(loaded.pair_score(a, b), model.pair_score(a, b))


@pytest.mark.parametrize(
    "change",
    [
        {"format": "other"},
        {"format_version": 99},
        {"hidden_weight": [[0.0] * 15]},
        {"feature_scale": [0.0] * 8},
        {"output_bias": "nan-ish"},
    ],
)
def test_malformed_weights_are_rejected(tmp_path, change, make_random_model):
    data = make_random_model(2).to_dict()
    data.update(change)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(GbcError) as error:
        HandleModel.from_dict(json.loads(path.read_text()))
    assert error.value.code == ErrorCode.INVALID_INPUT


def test_missing_weights_file_is_a_clear_error(tmp_path):
    with pytest.raises(GbcError, match="not found"):
        load_model(tmp_path / "absent.json")


def test_nan_codes_are_rejected(make_codes, make_random_model):
    a = make_codes(2, 1)
    a[1, E2] = np.nan
    with pytest.raises(GbcError, match="NaN"):
        make_random_model(0).pair_score(a, make_codes(2, 2))


@pytest.mark.skipif(not SHIPPED_WEIGHTS.is_file(), reason="weights not trained yet")
def test_shipped_weights_load_and_carry_their_provenance():
    model = load_model()
    for key in ("train_config", "data_version", "data_seed"):
        assert key in model.metadata
    config = model.metadata["train_config"]
    assert model.hidden_units == config["hidden_units"] * config.get("members", 1)


def test_sizes_per_pair_or_as_given_agree_when_the_pair_holds_the_largest_size(
    make_codes, make_random_model
):
    model = make_random_model(4)
    a, b = make_codes(30, 6), make_codes(30, 7)
    largest = np.maximum(a[:, SIZE_COLUMNS].max(axis=1), b[:, SIZE_COLUMNS].max(axis=1))[:, None]
    a[:, SIZE_COLUMNS] /= largest
    b[:, SIZE_COLUMNS] /= largest
    np.testing.assert_allclose(model.pair_score(a, b, per_pair_sizes=False), model.pair_score(a, b))
    # halving both pairs' sizes changes the as-given score but not the per-pair one
    a2, b2 = a.copy(), b.copy()
    a2[:, SIZE_COLUMNS] *= 0.5
    b2[:, SIZE_COLUMNS] *= 0.5
    np.testing.assert_allclose(model.pair_score(a2, b2), model.pair_score(a, b))
    assert not np.allclose(model.pair_score(a2, b2, per_pair_sizes=False), model.pair_score(a, b))
