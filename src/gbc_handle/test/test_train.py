"""Training: learns a rule it was not told, deterministically; cross-validation bookkeeping."""

import dataclasses

import numpy as np
import pytest

from gbc_common.coding import A1, A2, A3, BEND, CODE_LENGTH, EXPONENT_COLUMNS, SIZE_COLUMNS, TAPER_COLUMNS
from gbc_common.errors import GbcError
from gbc_handle.train import TrainConfig, accuracy, average_models, cross_validate, train

FAST = TrainConfig(hidden_units=5, epochs=400, learning_rate=0.05, seed=3)


def _thinner_is_handle(random_codes, count: int, seed: int):
    """Pairs where the part with the smaller cross-section (a1 * a2) relative to its length
    is the handle: a stand-in for "the elongated part" that the net must discover."""
    a, b = random_codes(count, seed), random_codes(count, seed + 100)
    slenderness = lambda c: c[:, A3] / np.sqrt(c[:, A1] * c[:, A2])  # noqa: E731
    return np.stack([a, b], axis=1), (slenderness(a) > slenderness(b)).astype(float)


def test_training_learns_a_held_out_rule(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 1000, 0)
    test_pairs, test_labels = _thinner_is_handle(make_codes, 300, 50)
    model = train(pairs, labels, FAST)
    assert accuracy(model, pairs, labels) > 0.93
    assert accuracy(model, test_pairs, test_labels) > 0.9


def test_training_is_deterministic_for_a_seed_and_differs_across_seeds(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 100, 1)
    config = TrainConfig(epochs=50, seed=11)
    first, second = train(pairs, labels, config), train(pairs, labels, config)
    np.testing.assert_array_equal(first.hidden_weight, second.hidden_weight)
    assert first.output_bias == second.output_bias
    other = train(pairs, labels, TrainConfig(epochs=50, seed=12))
    assert not np.array_equal(first.hidden_weight, other.hidden_weight)
    assert first.metadata["train_config"]["seed"] == 11


def test_cross_validation_tests_every_example_exactly_once(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 60, 2)
    result = cross_validate(pairs, labels, TrainConfig(epochs=30), folds=10, seed=4)
    assert len(result.test_accuracy) == 10
    assert np.bincount(result.fold_of_example).tolist() == [6] * 10
    # per-fold test accuracy is over both orders of 6 examples: wrong count must agree
    wrong_from_folds = sum(round((1 - acc) * 12) for acc in result.test_accuracy)
    assert wrong_from_folds == 2 * len(result.wrong_test_examples)


def test_grouped_cross_validation_holds_out_whole_groups(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 30, 3)
    groups = np.repeat([5, 9, 2], 10)
    result = cross_validate(pairs, labels, TrainConfig(epochs=20), groups=groups)
    assert len(result.test_accuracy) == 3
    for group in (5, 9, 2):
        assert len(set(result.fold_of_example[groups == group])) == 1


def test_an_ensemble_scores_the_mean_of_its_separately_trained_members(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 80, 4)
    config = TrainConfig(epochs=40, seed=7, members=3)
    ensemble = train(pairs, labels, config)
    members = [
        train(pairs, labels, dataclasses.replace(config, members=1, seed=7 + k)) for k in range(3)
    ]
    a, b = make_codes(25, 9), make_codes(25, 10)
    expected = np.mean([m.pair_score(a, b) for m in members], axis=0)
    np.testing.assert_allclose(ensemble.pair_score(a, b), expected, rtol=1e-12, atol=1e-12)
    assert ensemble.hidden_units == 3 * config.hidden_units
    # a one-member "ensemble" is the single net, bit for bit
    np.testing.assert_array_equal(
        average_models(members[:1]).hidden_weight, members[0].hidden_weight
    )
    assert average_models(members[:1]).output_bias == members[0].output_bias


def test_averaging_needs_one_standardisation_and_bad_configs_are_rejected(
    make_codes, make_random_model
):
    with pytest.raises(GbcError, match="standardisation"):
        average_models([make_random_model(0), make_random_model(1)])
    with pytest.raises(GbcError):
        average_models([])
    pairs, labels = _thinner_is_handle(make_codes, 10, 5)
    with pytest.raises(GbcError, match="members"):
        train(pairs, labels, TrainConfig(epochs=5, members=0))


def test_jittered_copies_keep_labels_and_valid_codes_and_are_seeded(make_codes):
    from gbc_handle.train import MAX_TAPER, MIN_EXPONENT, jitter_pairs

    pairs, labels = _thinner_is_handle(make_codes, 40, 5)
    more, more_labels = jitter_pairs(pairs, labels, 3, 0.2, seed=7)
    assert more.shape == (160, 2, CODE_LENGTH)
    np.testing.assert_array_equal(more[:40], pairs)
    np.testing.assert_array_equal(more_labels, np.tile(labels, 4))
    assert (more[..., SIZE_COLUMNS] > 0).all() and (more[..., EXPONENT_COLUMNS] >= MIN_EXPONENT).all()
    assert (np.abs(more[..., TAPER_COLUMNS]) <= MAX_TAPER).all() and (more[..., BEND] >= 0).all()
    assert not np.allclose(more[40:80], pairs)
    again, _ = jitter_pairs(pairs, labels, 3, 0.2, seed=7)
    np.testing.assert_array_equal(again, more)


def test_training_on_jittered_copies_still_learns_and_rejects_bad_settings(make_codes):
    pairs, labels = _thinner_is_handle(make_codes, 300, 6)
    test_pairs, test_labels = _thinner_is_handle(make_codes, 300, 60)
    model = train(pairs, labels, dataclasses.replace(FAST, augment_copies=3, augment_noise=0.1))
    assert accuracy(model, test_pairs, test_labels) > 0.85
    with pytest.raises(GbcError):
        train(pairs, labels, dataclasses.replace(FAST, augment_copies=-1))
    with pytest.raises(GbcError):
        train(pairs, labels, dataclasses.replace(FAST, augment_noise=5.0))
