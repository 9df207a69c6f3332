"""choose_handle: per-part handle scores and the chosen handle of a fitted segmented object.

Defined behaviour for awkward input:
- no parts: GbcError(INVALID_INPUT);
- one part: it is the handle, score 1;
- parts whose superquadric is missing, flagged degenerate, or whose code is not finite
  (NaN features) take no part in the comparison and score 0; the others are compared as
  usual (one usable part: it is the handle, score 1);
- no usable part among several: GbcError(NO_HANDLE) naming the parts;
- any number of parts (20 and more): every pair is one row of a vectorised forward pass
  (in batches: reduce.PAIR_BATCH);
- a `deadline` that passes before the answer: GbcError(TIMEOUT, stage="handle").

Only usable parts are compared, so the cost follows the fitted parts: the superquadric
stage fits at most `superquadric.max_parts` and flags the others degenerate.
"""

from __future__ import annotations

import copy

import numpy as np

from gbc_common.coding import SIZE_COLUMNS, object_coding
from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import SegmentedObject
from gbc_handle.model import load_model
from gbc_handle.params import HandleParams
from gbc_handle.reduce import STAGE, reduce_parts


def usable_parts(segmented: SegmentedObject, codes: np.ndarray) -> np.ndarray:
    """True for each part (in `segmented.parts` order) that the classifier can score."""
    usable = np.isfinite(codes).all(axis=1) & (codes[:, SIZE_COLUMNS] > 0).all(axis=1)
    for index, part in enumerate(segmented.parts):
        if part.superquadric is None or part.superquadric.degenerate:
            usable[index] = False
    return usable


DEFAULT_PARAMS = HandleParams()
SHOWN_LABELS = 20  # an error message names at most this many part labels


def choose_handle(
    segmented: SegmentedObject, params: HandleParams = DEFAULT_PARAMS,
    deadline: Deadline | None = None,
) -> SegmentedObject:
    """A copy of `segmented` with `handle_score` on every part and `handle_part` set."""
    params.validate()
    deadline = as_deadline(deadline)
    deadline.check(STAGE)
    if not segmented.parts:
        raise GbcError(ErrorCode.INVALID_INPUT, "segmented object has no parts")
    labels = [part.label for part in segmented.parts]
    if len(set(labels)) != len(labels):
        raise GbcError(ErrorCode.INVALID_INPUT, f"part labels are not unique: {labels}")
    scores = np.zeros(len(segmented.parts))
    if len(segmented.parts) == 1:
        scores[0] = 1.0
        chosen = 0
    else:
        codes = object_coding(segmented)
        usable = np.flatnonzero(usable_parts(segmented, codes))
        if usable.size == 0:
            shown = labels if len(labels) <= SHOWN_LABELS else [*labels[:SHOWN_LABELS], "..."]
            named = ", ".join(str(label) for label in shown)
            raise GbcError(
                ErrorCode.NO_HANDLE,
                f"none of the {len(labels)} parts (labels [{named}]) has a usable superquadric "
                "(missing, degenerate or non-finite)",
            )
        deadline.check(STAGE)
        model = load_model(params.weights_path)
        winner, usable_scores = reduce_parts(
            codes[usable], model, params.reduction, params.seed, deadline
        )
        scores[usable] = usable_scores
        chosen = int(usable[winner])
    deadline.check(STAGE)
    result = copy.deepcopy(segmented)  # last: on a many-part object the copy is the cost
    for part, score in zip(result.parts, scores, strict=True):
        part.handle_score = float(score)
    result.handle_part = int(result.parts[chosen].label)
    return result
