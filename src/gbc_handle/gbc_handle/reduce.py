"""From a pair classifier to the handle of a many-part object.

`pairwise_reduction` is the paper's section 5.3: parts taken two by two in a random
(seeded) order, the winner of each comparison meets the next part. Its answer can depend on
the order when the pair decisions are not transitive. `round_robin` compares every pair
once and scores each part by its mean probability of being the handle against all others,
which does not depend on any order.

Both take the (V, 8) codes of the V usable parts and return (index of the handle among
those rows, per-row score in [0, 1]).
"""

from __future__ import annotations

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_handle.model import HandleModel

REDUCTIONS = ("round_robin", "pairwise")


def _check(codes: np.ndarray) -> np.ndarray:
    codes = np.asarray(codes, dtype=np.float64)
    if codes.ndim != 2 or codes.shape[0] == 0:
        message = f"need a non-empty (V, 8) code array, got {codes.shape}"
        raise GbcError(ErrorCode.INVALID_INPUT, message)
    return codes


def round_robin(codes: np.ndarray, model: HandleModel) -> tuple[int, np.ndarray]:
    """Every ordered pair once; score = mean P(part beats the other); ties -> lower index."""
    codes = _check(codes)
    count = codes.shape[0]
    if count == 1:
        return 0, np.ones(1)
    first, second = np.nonzero(~np.eye(count, dtype=bool))
    probability = model.first_is_handle(codes[first], codes[second])
    wins = np.zeros((count, count))
    wins[first, second] = probability
    scores = wins.sum(axis=1) / (count - 1)
    return int(np.argmax(scores)), scores


def pairwise_reduction(codes: np.ndarray, model: HandleModel, seed: int) -> tuple[int, np.ndarray]:
    """The paper's reduction in a seeded random order.

    A part's score is its probability of being the handle in the last comparison it took
    part in, so the winner's score is >= 0.5 and every loser's is < 0.5 against whoever
    beat it.
    """
    codes = _check(codes)
    count = codes.shape[0]
    if count == 1:
        return 0, np.ones(1)
    order = np.random.default_rng(seed).permutation(count)
    scores = np.zeros(count)
    champion = int(order[0])
    for challenger in order[1:]:
        challenger = int(challenger)
        p_challenger = float(model.first_is_handle(codes[challenger], codes[champion])[0])
        scores[challenger], scores[champion] = p_challenger, 1.0 - p_challenger
        if p_challenger > 0.5:
            champion = challenger
    return champion, scores


def reduce_parts(
    codes: np.ndarray, model: HandleModel, method: str, seed: int
) -> tuple[int, np.ndarray]:
    """Dispatch on the method name of HandleParams.reduction."""
    if method == "round_robin":
        return round_robin(codes, model)
    if method == "pairwise":
        return pairwise_reduction(codes, model, seed)
    message = f"reduction must be one of {REDUCTIONS}, got {method!r}"
    raise GbcError(ErrorCode.INVALID_PARAMETER, message)
