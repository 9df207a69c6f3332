"""Timing helpers shared by the benchmarks: medians of repeated runs, peak memory."""

from __future__ import annotations

import statistics
import time
import tracemalloc
from collections.abc import Callable
from typing import Any


def median_time(function: Callable[[], Any], repeats: int = 5, warmup: int = 1) -> float:
    """Median wall time in seconds of `function()` over `repeats` runs after `warmup`."""
    for _ in range(warmup):
        function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def peak_python_memory(function: Callable[[], Any]) -> tuple[Any, int]:
    """Result and peak bytes allocated through Python (numpy included) during one call."""
    tracemalloc.start()
    try:
        result = function()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return result, peak


def reference_workload_ms(repeats: int = 7) -> float:
    """Median ms of a fixed CPU workload like the pipeline's (numpy transcendental
    element-wise passes, a k-d tree query, 6-D hulls), measured beside each benchmark:
    the shared machine's speed changes by more than 2x within a day, so times of two runs
    compare only scaled by their reference."""
    import numpy as np
    from scipy.spatial import ConvexHull, cKDTree

    rng = np.random.default_rng(0)
    values = rng.uniform(0.1, 2.0, (64, 2048))
    points = rng.normal(size=(8000, 3))
    wrenches = rng.normal(size=(8, 24, 6))

    def work() -> None:
        for _ in range(10):
            np.logaddexp(np.log(values), np.exp(-values)).sum()
        cKDTree(points).query(points[:2000])
        for wrench in wrenches:
            ConvexHull(wrench, qhull_options="QJ")

    return 1e3 * median_time(work, repeats=repeats)
