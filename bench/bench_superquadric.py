"""Superquadric fitting: recovery of random shapes of the 7 classes, parts of real objects,
and speed against the point budget (issue 4)."""

from __future__ import annotations

import glob
import os
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from gbc_common.meshio import load_labelled
from gbc_common.model import ModelClass, ObjectMesh, Part, SegmentedObject
from gbc_superquadric import FitParams, fit_parts, superquadric_mesh, surface_points
from gbc_superquadric.classes import sample_class
from gbc_superquadric.fit import fit_report, part_points

TITLE = "Superquadric fitting (tapering and bending)"
OBJECTS = Path("/work/shared/data/objects")


def chamfer_to_points(sq, points: np.ndarray) -> float:
    """Symmetric Chamfer distance (mean of both mean nearest-neighbour distances) between
    a fitted superquadric and a reference point set; dense side 20,000 samples."""
    dense, _ = surface_points(sq, 20000, seed=4)
    sparse, _ = surface_points(sq, 2000, seed=2)
    return 0.5 * (cKDTree(dense).query(points[:2000])[0].mean() + cKDTree(points).query(sparse)[0].mean())


def recovery(report, count: int, noise: float, seed: int):
    rng = np.random.default_rng(seed)
    chamfers, correct = [], []
    confusion = np.zeros((7, 7), dtype=int)
    for i in range(count):
        truth_class = ModelClass(i % 7)
        truth = sample_class(truth_class, rng)
        points, _ = surface_points(truth, 1000, seed=i)
        diagonal = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        noisy = points + rng.normal(size=points.shape) * noise * diagonal
        fitted = fit_report(noisy).superquadric
        reference, _ = surface_points(truth, 20000, seed=i + 1)
        chamfers.append(chamfer_to_points(fitted, reference) / diagonal)
        correct.append(fitted.model_class == truth_class)
        confusion[truth_class, fitted.model_class] += 1
        if i % 50 == 0:
            report.progress(f"recovery noise {noise:.0%}: {i}/{count}")
    return np.array(chamfers), np.array(correct), confusion


def object_parts(report):
    rows, ratios = [], []
    for path in sorted(glob.glob(str(OBJECTS / "*.npz"))):
        labelled = load_labelled(path)
        labels = np.unique(labelled.face_part)
        segmented = SegmentedObject(labelled.mesh, labelled.face_part, [Part(int(label)) for label in labels])
        fitted = fit_parts(segmented)
        for part in fitted.parts:
            reference = part_points(fitted, part.label, FitParams(point_count=20000, seed=9))
            diagonal = float(np.linalg.norm(reference.max(axis=0) - reference.min(axis=0)))
            ratio = chamfer_to_points(part.superquadric, reference) / diagonal
            ratios.append(ratio)
            rows.append(
                [
                    Path(path).stem,
                    labelled.part_names[part.label],
                    part.superquadric.model_class.label,
                    f"{100 * ratio:.2f}",
                    f"{100 * part.superquadric.residual / diagonal:.2f}",
                ]
            )
    return rows, np.array(ratios)


def speed(report, budgets, repeats):
    rng = np.random.default_rng(5)
    shapes = [sample_class(ModelClass(i % 7), rng) for i in range(7)]
    rows, per_part = [], {}
    for budget in budgets:
        params = FitParams(point_count=budget)
        samples = []
        for sq in shapes:
            points, _ = surface_points(sq, budget, seed=1)
            for _ in range(repeats):
                samples.append(fit_report(points, params).time_s)
        # A 4-part object: four shapes meshed together, fit_parts end to end (sampling too).
        vertices, faces, labels = [], [], []
        for label, sq in enumerate(shapes[:4]):
            v, f = superquadric_mesh(sq, 16)
            faces.append(f + sum(len(x) for x in vertices))
            vertices.append(v)
            labels.append(np.full(len(f), label))
        segmented = SegmentedObject(
            ObjectMesh(np.concatenate(vertices), np.concatenate(faces)),
            np.concatenate(labels),
            [Part(i) for i in range(4)],
        )
        object_times = []
        for _ in range(repeats):
            start = time.perf_counter()
            fit_parts(segmented, params)
            object_times.append(time.perf_counter() - start)
        per_part[budget] = float(np.median(samples))
        rows.append(
            [
                budget,
                f"{1000 * np.median(samples):.1f}",
                f"{1000 * np.percentile(samples, 90):.1f}",
                f"{1000 * np.median(object_times):.1f}",
            ]
        )
        report.progress(f"speed {budget} points done")
    return rows, per_part


def run(report) -> None:
    count = 70 if report.quick else 500
    report.text(
        f"Recovery: {count} random superquadrics (`classes.sample_class`, the 7 classes in turn; "
        "full sizes 1-30 cm, e1, e2 in [0.1, 1.9] with a 0.15 margin around the class threshold "
        "0.6, |kx|, |ky| <= 0.8 with the larger in [0.3, 0.8], bends 20-60 degrees, random "
        "poses), 1,000 area-uniform surface samples, Gaussian noise of 0 % and 1 % of the "
        "bounding-box diagonal per coordinate. Chamfer = symmetric mean nearest-neighbour "
        "distance between 20,000-point samples of the fitted and true surfaces, over the true "
        "shape's bounding-box diagonal."
    )
    summary = []
    for noise in (0.0, 0.01):
        chamfers, correct, confusion = recovery(report, count, noise, seed=123)
        median, p95 = 100 * np.median(chamfers), 100 * np.percentile(chamfers, 95)
        summary.append([f"{noise:.0%}", count, f"{median:.2f}", f"{p95:.2f}", f"{100 * correct.mean():.1f}"])
        report.result(
            f"recovery_noise{int(noise * 100)}",
            {
                "count": count,
                "chamfer_median_pct": median,
                "chamfer_p95_pct": p95,
                "class_correct_pct": 100 * correct.mean(),
                "confusion": confusion.tolist(),
            },
        )
        names = [c.label for c in ModelClass]
        report.table(
            ["true \\ fitted", *names],
            [[names[i], *confusion[i].tolist()] for i in range(7)],
            caption=f"Class confusion, noise {noise:.0%}",
        )
    report.table(
        ["noise", "shapes", "Chamfer median %", "Chamfer p95 %", "class correct %"],
        summary,
        caption="Recovery (targets: median <= 1 %, p95 <= 3 %, class >= 90 %)",
    )

    rows, ratios = object_parts(report)
    report.table(
        ["object", "part", "class", "Chamfer % of part diagonal", "RMS residual %"],
        rows,
        caption=f"Parts of the labelled objects (ground-truth segmentation); median "
        f"Chamfer {100 * np.median(ratios):.2f} % (target <= 3 %)",
    )
    report.result("object_parts_chamfer_median_pct", float(100 * np.median(ratios)))

    budgets = (250, 1000, 5000) if report.quick else (250, 500, 1000, 2000, 5000)
    load_before = os.getloadavg()[0]
    rows, per_part = speed(report, budgets, repeats=2 if report.quick else 5)
    report.table(
        ["points", "per part median ms", "per part p90 ms", "4-part object ms"],
        rows,
        caption="Speed (7 shapes, one per class, 5 repeats each; object = 4 of them, sampling "
        "included, median of 5; targets: 20 ms per part at 1,000 points, 100 ms per 4-part "
        f"object); 1-minute load average {load_before:.2f} before, "
        f"{os.getloadavg()[0]:.2f} after, on 2 cores shared with other work",
    )
    report.result("speed_ms_per_part", {str(k): 1000 * v for k, v in per_part.items()})
