"""The trained pair classifier as plain numpy, and its versioned weights file.

Inference runs here without torch (the network has 91 weights; a numpy forward pass costs
microseconds and keeps torch's import time out of every run). Training lives in
`gbc_handle.network` / `gbc_handle.train` and produces a `HandleModel`.

The network scores an ordered pair of part codes (a, b):
    f(a, b) = w2 . tanh(W1 [s(a), s(b)] + b1) + b2          (16 inputs, h hidden, 1 output)
    score(a, b) = f(a, b) - f(b, a),   P(a is the handle) = sigmoid(score(a, b))
so swapping the two parts swaps the answer exactly (score(b, a) = -score(a, b)).
s(.) standardises a code with one mean and scale for both halves of the input, after the
pair's sizes are divided by the pair's largest size (as for the two-part training objects).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.coding import CODE_LENGTH, SIZE_COLUMNS
from gbc_common.errors import ErrorCode, GbcError

WEIGHTS_FORMAT = "gbc_handle.pair_mlp"
WEIGHTS_FORMAT_VERSION = 1
SHIPPED_WEIGHTS = Path(__file__).resolve().parent / "weights" / "handle_mlp.json"


def pair_inputs(codes_a: np.ndarray, codes_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both codes of each pair with sizes divided by that pair's largest size."""
    codes_a = np.asarray(codes_a, dtype=np.float64).reshape(-1, CODE_LENGTH)
    codes_b = np.asarray(codes_b, dtype=np.float64).reshape(-1, CODE_LENGTH)
    if codes_a.shape != codes_b.shape:
        raise GbcError(ErrorCode.INVALID_INPUT, "pair codes must have the same number of rows")
    if not (np.isfinite(codes_a).all() and np.isfinite(codes_b).all()):
        raise GbcError(ErrorCode.INVALID_INPUT, "part codes contain NaN or inf")
    if (codes_a[:, SIZE_COLUMNS] <= 0).any() or (codes_b[:, SIZE_COLUMNS] <= 0).any():
        raise GbcError(ErrorCode.INVALID_INPUT, "part sizes a1 a2 a3 must be positive")
    largest = np.maximum(codes_a[:, SIZE_COLUMNS].max(axis=1), codes_b[:, SIZE_COLUMNS].max(axis=1))[:, None]
    out_a, out_b = codes_a.copy(), codes_b.copy()
    out_a[:, SIZE_COLUMNS] /= largest
    out_b[:, SIZE_COLUMNS] /= largest
    return out_a, out_b


@dataclass
class HandleModel:
    """Weights of the antisymmetric pair MLP plus the input standardisation and metadata."""

    hidden_weight: np.ndarray  # (h, 16)
    hidden_bias: np.ndarray  # (h,)
    output_weight: np.ndarray  # (h,)
    output_bias: float
    feature_mean: np.ndarray  # (8,)
    feature_scale: np.ndarray  # (8,)
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def hidden_units(self) -> int:
        return int(self.hidden_weight.shape[0])

    def _half(self, codes: np.ndarray) -> np.ndarray:
        return (codes - self.feature_mean) / self.feature_scale

    def _f(self, first: np.ndarray, second: np.ndarray) -> np.ndarray:
        inputs = np.concatenate([first, second], axis=1)
        hidden = np.tanh(inputs @ self.hidden_weight.T + self.hidden_bias)
        return hidden @ self.output_weight + self.output_bias

    def pair_score(
        self, codes_a: np.ndarray, codes_b: np.ndarray, per_pair_sizes: bool = True
    ) -> np.ndarray:
        """score(a, b) per row: > 0 means part a is the handle rather than part b.

        per_pair_sizes=False keeps the sizes as given (e.g. normalised over the whole
        object) instead of dividing them by the pair's largest size; the two agree on
        two-part objects, and the benchmark compares them on many-part ones.
        """
        a, b = pair_inputs(codes_a, codes_b)
        if not per_pair_sizes:
            a = np.asarray(codes_a, dtype=np.float64).reshape(-1, CODE_LENGTH)
            b = np.asarray(codes_b, dtype=np.float64).reshape(-1, CODE_LENGTH)
        a, b = self._half(a), self._half(b)
        return self._f(a, b) - self._f(b, a)

    def first_is_handle(self, codes_a: np.ndarray, codes_b: np.ndarray) -> np.ndarray:
        """P(part a is the handle of the pair (a, b)) per row, in [0, 1]."""
        score = np.clip(self.pair_score(codes_a, codes_b), -60.0, 60.0)
        return 1.0 / (1.0 + np.exp(-score))

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": WEIGHTS_FORMAT,
            "format_version": WEIGHTS_FORMAT_VERSION,
            "metadata": self.metadata,
            "feature_mean": self.feature_mean.tolist(),
            "feature_scale": self.feature_scale.tolist(),
            "hidden_weight": self.hidden_weight.tolist(),
            "hidden_bias": self.hidden_bias.tolist(),
            "output_weight": self.output_weight.tolist(),
            "output_bias": float(self.output_bias),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "weights") -> HandleModel:
        if data.get("format") != WEIGHTS_FORMAT:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{source} is not a {WEIGHTS_FORMAT} file")
        if data.get("format_version") != WEIGHTS_FORMAT_VERSION:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"{source} has format_version {data.get('format_version')}, "
                f"this code reads {WEIGHTS_FORMAT_VERSION}",
            )
        try:
            model = cls(
                hidden_weight=np.asarray(data["hidden_weight"], dtype=np.float64),
                hidden_bias=np.asarray(data["hidden_bias"], dtype=np.float64),
                output_weight=np.asarray(data["output_weight"], dtype=np.float64),
                output_bias=float(data["output_bias"]),
                feature_mean=np.asarray(data["feature_mean"], dtype=np.float64),
                feature_scale=np.asarray(data["feature_scale"], dtype=np.float64),
                metadata=dict(data.get("metadata", {})),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{source} is malformed: {error}") from error
        hidden = model.hidden_bias.shape[0]
        shapes_ok = (
            model.hidden_weight.shape == (hidden, 2 * CODE_LENGTH)
            and model.output_weight.shape == (hidden,)
            and model.feature_mean.shape == (CODE_LENGTH,)
            and model.feature_scale.shape == (CODE_LENGTH,)
        )
        arrays = (model.hidden_weight, model.hidden_bias, model.output_weight,
                  model.feature_mean, model.feature_scale)
        if not shapes_ok or not all(np.isfinite(a).all() for a in arrays):
            raise GbcError(ErrorCode.INVALID_INPUT, f"{source} has wrong shapes or NaN weights")
        if (model.feature_scale <= 0).any():
            raise GbcError(ErrorCode.INVALID_INPUT, f"{source} has non-positive feature scales")
        return model

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1, sort_keys=True) + "\n")
        return path


def load_model(path: str | Path | None = None) -> HandleModel:
    """The weights at `path`, or the shipped ones; read once per path and cached."""
    resolved = SHIPPED_WEIGHTS if path in (None, "") else Path(path).expanduser().resolve()
    return _load_cached(str(resolved))


@lru_cache(maxsize=8)
def _load_cached(path: str) -> HandleModel:
    file = Path(path)
    if not file.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"handle weights file not found: {file}")
    try:
        data = json.loads(file.read_text())
    except (OSError, json.JSONDecodeError) as error:
        message = f"cannot read handle weights {file}: {error}"
        raise GbcError(ErrorCode.INVALID_INPUT, message) from error
    return HandleModel.from_dict(data, source=str(file))
