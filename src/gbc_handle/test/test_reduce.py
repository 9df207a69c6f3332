"""Many-part reduction: both methods find the top of a known order; round robin ignores order."""

import numpy as np
import pytest

from gbc_common.coding import E1  # the code column the ranking model ranks by
from gbc_common.errors import GbcError
from gbc_handle.reduce import pairwise_reduction, reduce_parts, round_robin


@pytest.mark.parametrize("count", [2, 3, 7, 20])
def test_both_reductions_pick_the_top_of_a_transitive_order(make_ranking_model, make_codes, count):
    model = make_ranking_model(E1)
    codes = make_codes(count, count)
    expected = int(np.argmax(codes[:, E1]))
    assert round_robin(codes, model)[0] == expected
    for seed in range(5):
        winner, scores = pairwise_reduction(codes, model, seed)
        assert winner == expected
        assert scores[winner] > 0.5 and np.all(scores[np.arange(count) != winner] < 0.5)


def test_round_robin_scores_are_mean_win_probabilities(make_ranking_model, make_codes):
    model = make_ranking_model(E1)
    codes = make_codes(4, 0)
    _, scores = round_robin(codes, model)
    expected = [
        np.mean([model.first_is_handle(codes[i], codes[j])[0] for j in range(4) if j != i])
        for i in range(4)
    ]
    np.testing.assert_allclose(scores, expected)
    # each comparison hands out probability 1 in total
    assert scores.sum() * 3 == pytest.approx(6.0)


def test_round_robin_is_independent_of_part_order(make_random_model, make_codes):
    model = make_random_model(3)
    codes = make_codes(9, 1)
    winner, scores = round_robin(codes, model)
    permutation = np.random.default_rng(0).permutation(9)
    permuted_winner, permuted_scores = round_robin(codes[permutation], model)
    assert permutation[permuted_winner] == winner
    np.testing.assert_allclose(permuted_scores, scores[permutation])


def test_pairwise_reduction_is_seeded(make_random_model, make_codes):
    model = make_random_model(5)
    codes = make_codes(12, 2)
    runs = {seed: pairwise_reduction(codes, model, seed) for seed in range(20)}
    for seed, (winner, scores) in runs.items():
        again = pairwise_reduction(codes, model, seed)
        assert again[0] == winner
        np.testing.assert_array_equal(again[1], scores)


def test_single_part_and_bad_input(make_ranking_model, make_codes):
    model = make_ranking_model(E1)
    for method in ("round_robin", "pairwise"):
        winner, scores = reduce_parts(make_codes(1, 0), model, method, 0)
        assert winner == 0 and scores.tolist() == [1.0]
    with pytest.raises(GbcError):
        reduce_parts(make_codes(3, 0), model, "tournament", 0)
    with pytest.raises(GbcError):
        round_robin(np.zeros((0, 8)), model)
