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


class PairMLPStack(torch.nn.Module):
    """K independent PairMLPs trained side by side (one batched forward pass per step).

    Member k starts from exactly the weights PairMLP gets after torch.manual_seed(seeds[k]).
    Its loss term depends on its own weights only, so the summed loss hands every member
    its own gradient and Adam (elementwise) moves each as if it were trained alone, at the
    cost of one training instead of K.
    """

    def __init__(
        self, hidden_units: int, feature_mean: np.ndarray, feature_scale: np.ndarray,
        seeds: list[int],
    ):
        super().__init__()
        nets = []
        for seed in seeds:
            torch.manual_seed(seed)
            nets.append(PairMLP(hidden_units, feature_mean, feature_scale))
        stack = torch.stack
        self.hidden_weight = torch.nn.Parameter(stack([n.hidden.weight.detach() for n in nets]))
        self.hidden_bias = torch.nn.Parameter(stack([n.hidden.bias.detach() for n in nets]))
        self.output_weight = torch.nn.Parameter(stack([n.output.weight.detach()[0] for n in nets]))
        self.output_bias = torch.nn.Parameter(stack([n.output.bias.detach()[0] for n in nets]))
        self.register_buffer("feature_mean", torch.as_tensor(feature_mean, dtype=torch.float64))
        self.register_buffer("feature_scale", torch.as_tensor(feature_scale, dtype=torch.float64))

    def f(self, first: torch.Tensor, second: torch.Tensor) -> torch.Tensor:
        inputs = torch.cat([first, second], dim=1)  # (N, 16)
        hidden = torch.tanh(torch.einsum("khi,ni->knh", self.hidden_weight, inputs)
                            + self.hidden_bias[:, None, :])
        return torch.einsum("knh,kh->kn", hidden, self.output_weight) + self.output_bias[:, None]

    def forward(self, codes_a: torch.Tensor, codes_b: torch.Tensor) -> torch.Tensor:
        """(K, N) pair scores, one row per member."""
        a = (codes_a - self.feature_mean) / self.feature_scale
        b = (codes_b - self.feature_mean) / self.feature_scale
        return self.f(a, b) - self.f(b, a)

    def to_models(self) -> list[HandleModel]:
        with torch.no_grad():
            return [
                HandleModel(
                    hidden_weight=self.hidden_weight[k].numpy().copy(),
                    hidden_bias=self.hidden_bias[k].numpy().copy(),
                    output_weight=self.output_weight[k].numpy().copy(),
                    output_bias=float(self.output_bias[k].item()),
                    feature_mean=self.feature_mean.numpy().copy(),
                    feature_scale=self.feature_scale.numpy().copy(),
                )
                for k in range(self.hidden_weight.shape[0])
            ]
