"""Features of the handle classifier's training set: archetype meshes -> segment -> fit -> codes.

Composition code (it runs two stages and feeds a third), so it lives in the bringup package;
gbc_handle itself only sees the resulting arrays (gbc_handle.dataset.TrainingSet).

Per example: build the labelled two-part mesh, segment it with the project's segmentation,
and when that gives exactly two parts, each overlapping one ground-truth part with IoU >= 0.5,
fit those parts; otherwise fit the ground-truth split instead and record the fallback. The
handle is the segmented part with the larger IoU with the ground-truth handle faces.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.coding import CODING_VERSION, object_coding
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_areas
from gbc_common.meshio import LabelledMesh
from gbc_common.metrics import face_iou
from gbc_common.model import Part, SegmentedObject
from gbc_handle.dataset import (
    DATA_SEED,
    DATA_VERSION,
    SHIPPED_FEATURES,
    TrainingSet,
    load_training_set,
)
from gbc_tools.archetypes import ARCHETYPE_NAMES, ARCHETYPES, EDGE_FRACTION, VARIATIONS, build_variation

MATCH_IOU = 0.5
Progress = Callable[[int, int, str], None]


def _stage_params() -> tuple[Any, Any]:
    from gbc_segmentation import SegmentationParams
    from gbc_superquadric.params import FitParams

    return SegmentationParams(), FitParams()


def ground_truth_segmentation(labelled: LabelledMesh) -> SegmentedObject:
    """The labelled split as a SegmentedObject (labels = indices into part_names)."""
    areas = face_areas(labelled.mesh)
    parts = [
        Part(
            label=label,
            face_count=int(np.sum(labelled.face_part == label)),
            area=float(areas[labelled.face_part == label].sum()),
        )
        for label in range(len(labelled.part_names))
    ]
    return SegmentedObject(labelled.mesh, labelled.face_part, parts)


def match_two_parts(segmented: SegmentedObject, labelled: LabelledMesh) -> int | None:
    """Index (in segmented.parts) of the handle when the split matches the labels, else None."""
    if len(segmented.parts) != 2:
        return None
    handle_mask = labelled.handle_face_mask()
    ious = [face_iou(segmented.face_labels == part.label, handle_mask) for part in segmented.parts]
    handle = int(np.argmax(ious))
    other = 1 - handle
    other_iou = face_iou(segmented.face_labels == segmented.parts[other].label, ~handle_mask)
    return handle if min(ious[handle], other_iou) >= MATCH_IOU else None


def example_features(labelled: LabelledMesh, segmentation_params: Any, fit_params: Any) -> dict:
    """codes (2, 8), handle index, number of segmented parts, fallback flag, model classes."""
    from gbc_segmentation import segment
    from gbc_superquadric.fit import fit_parts

    segmented = segment(labelled.mesh, segmentation_params)
    segmented_parts = len(segmented.parts)
    handle = match_two_parts(segmented, labelled)
    fallback = handle is None
    if fallback:
        segmented = ground_truth_segmentation(labelled)
        handle = labelled.handle_labels[0]
    fitted = fit_parts(segmented, fit_params)
    return {
        "codes": object_coding(fitted),
        "handle": handle,
        "segmented_parts": segmented_parts,
        "fallback": fallback,
        "classes": [int(part.superquadric.model_class) for part in fitted.parts],
    }


def expected_metadata(seed: int, variations: int) -> dict[str, Any]:
    """What a cache must record to be reused: generator seed/version and stage parameters."""
    segmentation_params, fit_params = _stage_params()
    return {
        "data_version": DATA_VERSION,
        "coding_version": CODING_VERSION,
        "data_seed": seed,
        "variations": variations,
        "archetypes": list(ARCHETYPE_NAMES),
        "edge_fraction": EDGE_FRACTION,
        "segmentation_params": dataclasses.asdict(segmentation_params),
        "fit_params": dataclasses.asdict(fit_params),
    }


def build_training_set(
    seed: int = DATA_SEED, variations: int = VARIATIONS, progress: Progress | None = None
) -> TrainingSet:
    """Generate, segment and fit every example (minutes for the full 12 x 72)."""
    segmentation_params, fit_params = _stage_params()
    rows: dict[str, list] = {
        key: []
        for key in (
            "pairs",
            "first_is_handle",
            "archetype",
            "variation",
            "segmented_parts",
            "ground_truth_fallback",
            "model_classes",
        )
    }
    total = len(ARCHETYPES) * variations
    for index, kind in enumerate(ARCHETYPES):
        for variation in range(variations):
            labelled = build_variation(index, variation, seed)
            features = example_features(labelled, segmentation_params, fit_params)
            if features["codes"].shape != (2, 8) or not np.isfinite(features["codes"]).all():
                raise GbcError(
                    ErrorCode.INTERNAL_ERROR, f"{labelled.mesh.object_id}: fitting gave no usable codes"
                )
            rows["pairs"].append(features["codes"])
            rows["first_is_handle"].append(1.0 if features["handle"] == 0 else 0.0)
            rows["archetype"].append(index)
            rows["variation"].append(variation)
            rows["segmented_parts"].append(features["segmented_parts"])
            rows["ground_truth_fallback"].append(features["fallback"])
            rows["model_classes"].append(features["classes"])
            if progress is not None:
                progress(index * variations + variation + 1, total, kind.name)
    arrays = {key: np.asarray(value) for key, value in rows.items()}
    arrays["pairs"] = arrays["pairs"].astype(np.float64)
    arrays["ground_truth_fallback"] = arrays["ground_truth_fallback"].astype(bool)
    return TrainingSet(**arrays, metadata=expected_metadata(seed, variations))


def stale_entries(data: TrainingSet, seed: int = DATA_SEED, variations: int = VARIATIONS) -> list[str]:
    """Metadata keys on which a cached training set differs from the current generator and
    stage parameters (empty when the cache is what a rebuild would produce)."""
    expected = expected_metadata(seed, variations)
    return sorted(key for key, value in expected.items() if data.metadata.get(key) != value)


def training_set(
    path: str | Path | None = None,
    rebuild: bool = False,
    seed: int = DATA_SEED,
    variations: int = VARIATIONS,
    progress: Progress | None = None,
) -> tuple[TrainingSet, bool]:
    """The cached features at `path` (default: the shipped file), or, when it is missing or
    `rebuild` is set, freshly built and written there. Returns (training set, rebuilt).

    A cache made with other stage parameters is still returned (the shipped weights were
    trained on it, so reproducing them needs it); `stale_entries` says whether it is.
    """
    path = Path(path) if path else SHIPPED_FEATURES
    if not rebuild and path.is_file():
        return load_training_set(path), False
    built = build_training_set(seed, variations, progress)
    built.save(path)
    return built, True
