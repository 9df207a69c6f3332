"""From a pair classifier to the handle of a many-part object.

`pairwise_reduction` is the paper's section 5.3: parts taken two by two in a random
(seeded) order, the winner of each comparison meets the next part. Its answer can depend on
the order when the pair decisions are not transitive. `round_robin` compares every pair
once and scores each part by its mean probability of being the handle against all others,
which does not depend on any order.

Both take the (V, 8) codes of the V usable parts and return (index of the handle among
those rows, per-row score in [0, 1]). The V (V - 1) pairs of the round robin are classified
in batches of about PAIR_BATCH rows (bounded memory); an optional deadline is checked
before every batch (round robin) or every CHECK_EVERY comparisons (pairwise).
"""

from __future__ import annotations

import numpy as np

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_handle.model import HandleModel

REDUCTIONS = ("round_robin", "pairwise")
STAGE = "handle"  # the stage name a TIMEOUT names
PAIR_BATCH = 65536  # round-robin pairs per forward pass (one pass up to 256 parts)
CHECK_EVERY = 64  # pairwise comparisons between deadline checks


def _check(codes: np.ndarray) -> np.ndarray:
    codes = np.asarray(codes, dtype=np.float64)
    if codes.ndim != 2 or codes.shape[0] == 0:
        message = f"need a non-empty (V, 8) code array, got {codes.shape}"
        raise GbcError(ErrorCode.INVALID_INPUT, message)
    return codes


def round_robin(
    codes: np.ndarray, model: HandleModel, deadline: Deadline | None = None
) -> tuple[int, np.ndarray]:
    """Every ordered pair once; score = mean P(part beats the other); ties -> lower index."""
    codes = _check(codes)
    deadline = as_deadline(deadline)
    count = codes.shape[0]
    if count == 1:
        return 0, np.ones(1)
    scores = np.zeros(count)
    rows = max(1, PAIR_BATCH // (count - 1))  # first parts per batch
    for begin in range(0, count, rows):
        deadline.check(STAGE)
        end = min(begin + rows, count)
        others = np.ones((end - begin, count), dtype=bool)
        others[np.arange(end - begin), np.arange(begin, end)] = False
        first, second = np.nonzero(others)
        wins = np.zeros((end - begin, count))
        wins[first, second] = model.first_is_handle(codes[first + begin], codes[second])
        scores[begin:end] = wins.sum(axis=1)
    scores /= count - 1
    return int(np.argmax(scores)), scores


def pairwise_reduction(
    codes: np.ndarray, model: HandleModel, seed: int, deadline: Deadline | None = None
) -> tuple[int, np.ndarray]:
    """The paper's reduction in a seeded random order.

    A part's score is its probability of being the handle in the last comparison it took
    part in, so the winner's score is >= 0.5 and every loser's is < 0.5 against whoever
    beat it.
    """
    codes = _check(codes)
    deadline = as_deadline(deadline)
    count = codes.shape[0]
    if count == 1:
        return 0, np.ones(1)
    order = np.random.default_rng(seed).permutation(count)
    scores = np.zeros(count)
    champion = int(order[0])
    for step, challenger in enumerate(order[1:]):
        if step % CHECK_EVERY == 0:
            deadline.check(STAGE)
        challenger = int(challenger)
        p_challenger = float(model.first_is_handle(codes[challenger], codes[champion])[0])
        scores[challenger], scores[champion] = p_challenger, 1.0 - p_challenger
        if p_challenger > 0.5:
            champion = challenger
    return champion, scores


def reduce_parts(
    codes: np.ndarray, model: HandleModel, method: str, seed: int,
    deadline: Deadline | None = None,
) -> tuple[int, np.ndarray]:
    """Dispatch on the method name of HandleParams.reduction."""
    if method == "round_robin":
        return round_robin(codes, model, deadline)
    if method == "pairwise":
        return pairwise_reduction(codes, model, seed, deadline)
    message = f"reduction must be one of {REDUCTIONS}, got {method!r}"
    raise GbcError(ErrorCode.INVALID_PARAMETER, message)
