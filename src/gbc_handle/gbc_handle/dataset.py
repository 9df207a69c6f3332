"""The training set as feature arrays, and its cache file.

The library only sees codes and labels: the driver that makes them (segmentation and
fitting of the archetype meshes) lives in the composition root,
`gbc_tools.handle_data`, because no stage imports another. The cache is an NPZ with the
arrays below plus the generator's seed and data version, and the versions/parameters of
the stages that produced the features, so a stale cache is recognised.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.errors import ErrorCode, GbcError

# Bump when archetypes, their variation ranges or the mesh resolution change.
DATA_VERSION = "archetypes-v1"
DATA_SEED = 0
SHIPPED_FEATURES = Path(__file__).resolve().parent / "weights" / "training_features.npz"

_ARRAYS = ("pairs", "first_is_handle", "archetype", "variation", "segmented_parts",
           "ground_truth_fallback", "model_classes")


@dataclass
class TrainingSet:
    """One row per two-part example.

    pairs (N, 2, 8): the two parts' codes; first_is_handle (N,): 1 when part 0 is the
    handle; archetype, variation (N,): which object; segmented_parts (N,): how many parts
    segmentation found; ground_truth_fallback (N,): True when the ground-truth split was
    fitted instead (segmentation did not give two parts matching the labelled ones);
    model_classes (N, 2): fitted ModelClass of each part.
    """

    pairs: np.ndarray
    first_is_handle: np.ndarray
    archetype: np.ndarray
    variation: np.ndarray
    segmented_parts: np.ndarray
    ground_truth_fallback: np.ndarray
    model_classes: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.first_is_handle.shape[0])

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        np.savez_compressed(path, metadata=np.array(json.dumps(self.metadata, sort_keys=True)),
                            **arrays)
        return path


def load_training_set(path: str | Path) -> TrainingSet:
    path = Path(path)
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"training features not found: {path}")
    with np.load(path, allow_pickle=False) as data:
        missing = set(_ARRAYS) - set(data.files)
        if missing or "metadata" not in data.files:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{path} lacks {sorted(missing)}")
        arrays = {name: np.array(data[name]) for name in _ARRAYS}
        metadata = json.loads(str(data["metadata"]))
    count = arrays["first_is_handle"].shape[0]
    if arrays["pairs"].shape != (count, 2, 8):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: pairs must be ({count}, 2, 8)")
    return TrainingSet(**arrays, metadata=metadata)
