"""Grasp databases on Ray (issue 20): objects/s of `gbc batch` with 1 and 2 local Ray
workers against a plain sequential loop over the same objects in the same run, peak
memory per worker, and the time a resume of a complete table takes.

Objects: the procedural library at seeds 0, 1, ... (PLY files) plus the shared real meshes,
200 in all (20 quick); point-contact grasps (hand none), the batch's default settings.
Each configuration runs once over all objects into its own table (the 200 objects are the
repeats; the machine is shared, so the ratios are what to read).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

TITLE = "Grasp databases: batch planning on Ray"
OBJECTS = 200
QUICK_OBJECTS = 20


def _export(folder: Path, count: int) -> None:
    from gbc_common.meshio import save_mesh
    from gbc_objects import make_object
    from gbc_objects.catalog import catalog, default_shared_directory, shared_objects

    real = shared_objects() if default_shared_directory().is_dir() else []
    names, seed, written = catalog(), 0, 0
    for labelled in real[: count // 40]:
        save_mesh(labelled.mesh, folder / f"{labelled.mesh.object_id}.ply")
        written += 1
    while written < count:
        for name in names:
            if written == count:
                break
            save_mesh(make_object(name, seed=seed).mesh, folder / f"{name}_{seed}.ply")
            written += 1
        seed += 1


def run(report) -> None:
    from gbc_tools.batch.manifest import read_items
    from gbc_tools.batch.results import ResultsTable
    from gbc_tools.batch.runner import run_batch, run_sequential
    from gbc_tools.batch.task import BatchSettings

    count = QUICK_OBJECTS if report.quick else OBJECTS
    settings = BatchSettings()
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        inputs = scratch / "objects"
        inputs.mkdir()
        _export(inputs, count)
        items = read_items(inputs)
        runs = {}
        report.progress(f"sequential loop over {len(items)} objects")
        runs["sequential loop"] = run_sequential(items, settings, scratch / "sequential")
        for workers in (1, 2):
            report.progress(f"Ray, {workers} worker(s)")
            runs[f"Ray, {workers} worker(s)"] = run_batch(items, settings, scratch / f"ray{workers}",
                                                        workers=workers)
        start = time.perf_counter()
        resumed = run_batch(items, settings, scratch / "ray2", workers=2)
        resume_seconds = time.perf_counter() - start
        peaks = {}
        for name in ("ray1", "ray2"):
            rows = ResultsTable(scratch / name).read().select(["worker_pid", "worker_peak_mib"]).to_pylist()
            by_worker: dict[int, float] = {}
            for row in rows:
                pid = row["worker_pid"]
                by_worker[pid] = max(by_worker.get(pid, 0.0), row["worker_peak_mib"])
            peaks[name] = by_worker
        successes = {name: sum(r["success"] for r in ResultsTable(scratch / name).read().to_pylist())
                     for name in ("sequential", "ray1", "ray2")}
    rates = {name: run.objects_per_second for name, run in runs.items()}
    sequential, one, two = rates["sequential loop"], rates["Ray, 1 worker(s)"], rates["Ray, 2 worker(s)"]
    report.table(
        ["run", "objects", "seconds", "objects/s", "against the loop", "grasps found"],
        [[name, run.planned, run.seconds, run.objects_per_second, run.objects_per_second / sequential, found]
         for (name, run), found in zip(runs.items(), successes.values(), strict=True)],
        caption=f"{len(items)} objects (library at seeds 0+, shared real meshes), hand none, "
        "default settings; each run once over all objects",
    )
    worker_peaks = [p for by_worker in peaks.values() for p in by_worker.values()]
    report.text(
        f"Ray overhead at 1 worker: the loop is {sequential / one:.2f}x as fast as Ray with one worker "
        f"(Ray's start-up included). Scaling efficiency at 2 workers: {two / (2 * one):.0%} "
        f"({two:.2f} objects/s against 2 x {one:.2f}). Peak resident memory per worker process: "
        f"median {statistics.median(worker_peaks):.0f} MiB, max {max(worker_peaks):.0f} MiB over "
        f"{len(worker_peaks)} workers. Resume of the complete 2-worker table (every input hashed, "
        f"nothing run, Ray not started): {resume_seconds:.2f} s, {resumed.planned} objects planned."
    )
    report.result("objects", len(items))
    report.result("objects_per_s_sequential", sequential)
    report.result("objects_per_s_ray_1", one)
    report.result("objects_per_s_ray_2", two)
    report.result("ray_overhead_1_worker", sequential / one)
    report.result("scaling_efficiency_2_workers", two / (2 * one))
    report.result("worker_peak_mib_max", max(worker_peaks))
    report.result("resume_seconds", resume_seconds)
