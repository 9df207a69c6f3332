"""The pair classifier as a torch module, for training (inference uses gbc_handle.model).

16 inputs (two part codes) -> one hidden tanh layer (5 units in the paper) -> 1 output,
made antisymmetric by construction: score(a, b) = f(a, b) - f(b, a), so the answer for the
swapped pair is exactly the swapped answer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from gbc_common.coding import CODE_LENGTH
from gbc_handle.model import HandleModel


class PairMLP(torch.nn.Module):
    """f: R^16 -> R with one hidden layer; forward returns the antisymmetric pair score."""

    def __init__(self, hidden_units: int, feature_mean: np.ndarray, feature_scale: np.ndarray):
        super().__init__()
        self.hidden = torch.nn.Linear(2 * CODE_LENGTH, hidden_units, dtype=torch.float64)
        self.output = torch.nn.Linear(hidden_units, 1, dtype=torch.float64)
        self.register_buffer("feature_mean", torch.as_tensor(feature_mean, dtype=torch.float64))
        self.register_buffer("feature_scale", torch.as_tensor(feature_scale, dtype=torch.float64))

    def f(self, first: torch.Tensor, second: torch.Tensor) -> torch.Tensor:
        inputs = torch.cat([first, second], dim=1)
        return self.output(torch.tanh(self.hidden(inputs))).squeeze(1)

    def forward(self, codes_a: torch.Tensor, codes_b: torch.Tensor) -> torch.Tensor:
        a = (codes_a - self.feature_mean) / self.feature_scale
        b = (codes_b - self.feature_mean) / self.feature_scale
        return self.f(a, b) - self.f(b, a)

    def to_model(self, metadata: dict[str, Any]) -> HandleModel:
        """The numpy inference model with these weights."""
        with torch.no_grad():
            return HandleModel(
                hidden_weight=self.hidden.weight.detach().numpy().copy(),
                hidden_bias=self.hidden.bias.detach().numpy().copy(),
                output_weight=self.output.weight.detach().numpy()[0].copy(),
                output_bias=float(self.output.bias.item()),
                feature_mean=self.feature_mean.numpy().copy(),
                feature_scale=self.feature_scale.numpy().copy(),
                metadata=metadata,
            )
