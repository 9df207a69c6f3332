"""Hand-built classifiers with a known answer, shared by the tests."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.coding import BEND, CODE_LENGTH, EXPONENT_COLUMNS, SIZE_COLUMNS, TAPER_COLUMNS
from gbc_handle.model import HandleModel


def ranking_model(column: int, sign: float = 1.0) -> HandleModel:
    """A 1-hidden-unit model with score(a, b) = tanh(sign x_a) - tanh(sign x_b), x = code[column].

    Its decisions follow one total order (larger sign * code[column] is the handle), so the
    right answer for any object is an argmax the test can compute independently.
    """
    hidden_weight = np.zeros((1, 2 * CODE_LENGTH))
    hidden_weight[0, column] = sign
    return HandleModel(
        hidden_weight=hidden_weight,
        hidden_bias=np.zeros(1),
        output_weight=np.ones(1),
        output_bias=0.3,
        feature_mean=np.zeros(CODE_LENGTH),
        feature_scale=np.ones(CODE_LENGTH),
        metadata={"purpose": "test"},
    )


def random_model(seed: int, hidden: int = 5) -> HandleModel:
    rng = np.random.default_rng(seed)
    return HandleModel(
        hidden_weight=rng.normal(size=(hidden, 2 * CODE_LENGTH)),
        hidden_bias=rng.normal(size=hidden),
        output_weight=rng.normal(size=hidden),
        output_bias=float(rng.normal()),
        feature_mean=rng.normal(size=CODE_LENGTH) * 0.1,
        feature_scale=rng.uniform(0.5, 2.0, size=CODE_LENGTH),
    )


def random_codes(count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    codes = np.empty((count, CODE_LENGTH))
    codes[:, SIZE_COLUMNS] = rng.uniform(0.05, 1.0, size=(count, 3))
    codes[:, EXPONENT_COLUMNS] = rng.uniform(0.1, 1.9, size=(count, 2))
    codes[:, TAPER_COLUMNS] = rng.uniform(-0.5, 0.5, size=(count, 2))
    codes[:, BEND] = rng.uniform(0.0, 1.5, size=count)
    return codes


@pytest.fixture
def make_ranking_model():
    return ranking_model


@pytest.fixture
def make_random_model():
    return random_model


@pytest.fixture
def make_codes():
    return random_codes
