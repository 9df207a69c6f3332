"""Scores of a segmentation or a chosen part against human labels, one definition each,
shared by tests, benchmarks and the training-data tools (no rclpy)."""

from __future__ import annotations

import numpy as np


def face_iou(first: np.ndarray, second: np.ndarray) -> float:
    """Intersection over union of two boolean face masks (0 when both are empty)."""
    union = np.logical_or(first, second).sum()
    return float(np.logical_and(first, second).sum() / union) if union else 0.0


def best_part_iou(labels: np.ndarray, mask: np.ndarray) -> float:
    """IoU of `mask` (e.g. the human handle faces) with the best-matching predicted part."""
    return max(face_iou(labels == label, mask) for label in np.unique(labels))


def part_precision(labels: np.ndarray, label: int, mask: np.ndarray) -> float:
    """Share of part `label`'s faces inside `mask` (0 for a part with no faces)."""
    chosen = labels == label
    return float(mask[chosen].mean()) if chosen.any() else 0.0


def rand_error(predicted: np.ndarray, truth: np.ndarray) -> float:
    """1 - Rand index over all face pairs (Chen, Golovinskiy and Funkhouser 2009), from
    the contingency table of the two labellings; 0 for fewer than two faces."""
    _, p = np.unique(predicted, return_inverse=True)
    _, t = np.unique(truth, return_inverse=True)
    table = np.zeros((p.max() + 1, t.max() + 1))
    np.add.at(table, (p.reshape(-1), t.reshape(-1)), 1)
    n = predicted.size
    total = n * (n - 1) / 2
    if total == 0:
        return 0.0

    def pairs(counts: np.ndarray) -> float:
        return float((counts * (counts - 1) / 2).sum())

    agree = total - pairs(table.sum(1)) - pairs(table.sum(0)) + 2 * pairs(table)
    return 1.0 - agree / total
