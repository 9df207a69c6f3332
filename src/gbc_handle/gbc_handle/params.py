"""Parameters of the handle classifier."""

from __future__ import annotations

from dataclasses import dataclass

from gbc_common.params import SEED_MAX, StageParams, param
from gbc_handle.reduce import REDUCTIONS


@dataclass(frozen=True)
class HandleParams(StageParams):
    reduction: str = param(
        "round_robin",
        "how parts of a many-part object are compared: round_robin (every pair, mean win "
        "probability; order-independent) or pairwise (the paper's reduction in random order)",
        choices=REDUCTIONS,
    )
    seed: int = param(0, "seed of the random order of the pairwise reduction", 0, SEED_MAX)
    weights_path: str = param(
        "", "classifier weights JSON file; empty means the weights shipped with gbc_handle"
    )
