"""Real meshes nobody here made: the handle a person holds, segmentation, and speed.

Objects: the 27 Princeton benchmark meshes of ../shared/data/psb-dev (9 cups, 10 pliers,
8 vases, per-face human labels) and the 5 labelled meshes of ../shared/data/objects; for
the segmentation time also meshes reconstructed from point clouds of the latter.

psb-dev is split in two halves by id (alternate meshes of each category, in id order):
DEV_SPLIT may be used while choosing (it trains the "+ real pairs" row), HELD_OUT never
is, and its rows are the honest figure for real meshes of these kinds.

Per object, the default pipeline (4-finger grasp, hand none), median of REPEATS runs:
- handle right: the chosen part's faces are >= 50 % human handle faces (precision), and
  segmentation gave at least two parts (every object here has two or more labels);
- contacts on the handle: every contact's face is a human handle face;
- 1 - Rand index of the segmentation against the human labels (faces, Chen et al. 2009);
- segmentation seconds per 10,000 faces (target <= 0.1 on every mesh);
- speed-up of the whole pipeline over the paper's Tables 1-2 at the same vertex count
  (linear between the table's sizes, extended linearly below 629 vertices; target >= 20x).
Classifier rows: the shipped ensemble; the paper's network (one 5-unit net, seed 0, same
training pairs) as the baseline; the shipped recipe trained with the pairs of DEV_SPLIT's
segmented real meshes added (x REAL_COPIES), scored on HELD_OUT only.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_pipeline import PAPER_SECONDS
from psb_meshes import psb_meshes
from timing import median_time

from gbc_common.coding import object_coding
from gbc_common.geometry import sample_surface
from gbc_common.metrics import part_precision, rand_error
from gbc_handle import HandleParams, choose_handle
from gbc_handle.classify import usable_parts
from gbc_handle.dataset import SHIPPED_FEATURES, load_training_set
from gbc_handle.train import SHIPPED_CONFIG, TrainConfig, train
from gbc_objects.catalog import shared_objects
from gbc_segmentation import CloudToMeshParams, cloud_to_mesh, segment
from gbc_tools.pipeline import PipelineConfig, load_config, run_pipeline
from gbc_tools.suite import default_params_file

TITLE = "Real meshes: the handle a person holds, segmentation and speed"
REPEATS = 3
REAL_COPIES = 3
CATEGORIES = ("Cup", "Plier", "Vase")
CLOUD_POINTS = 20000
CLOUD_NOISE = 0.005  # of the bounding-box diagonal


def split(names: list[str]) -> tuple[list[str], list[str]]:
    """(DEV_SPLIT, HELD_OUT): alternate meshes of each category in id order."""
    dev, held = [], []
    for category in CATEGORIES:
        members = sorted(n for n in names if n.startswith(category))
        dev += members[0::2]
        held += members[1::2]
    return dev, held


def paper_seconds(vertices: int) -> float:
    """The paper's Tables 1-2 total time at `vertices` (linear; below the smallest size the
    first segment is extended, which is kinder to the paper than holding its value)."""
    sizes = sorted(PAPER_SECONDS)
    if vertices < sizes[0]:
        (x0, x1), (y0, y1) = sizes[:2], (PAPER_SECONDS[sizes[0]], PAPER_SECONDS[sizes[1]])
        return y0 + (vertices - x0) * (y1 - y0) / (x1 - x0)
    return float(np.interp(vertices, sizes, [PAPER_SECONDS[s] for s in sizes]))


def real_objects() -> list[tuple[str, str, object, np.ndarray, np.ndarray]]:
    """(name, group, mesh, human labels per face, handle mask) of every real mesh."""
    found = [(p.name, "psb", p.mesh, p.labels, p.handle_mask) for p in psb_meshes()]
    for labelled in shared_objects():
        found.append((labelled.mesh.object_id, "objects", labelled.mesh, labelled.face_part,
                      labelled.handle_face_mask()))
    return found


def handle_right(segmented, part: int, handle: np.ndarray) -> tuple[bool, float]:
    precision = part_precision(segmented.face_labels, part, handle)
    return len(segmented.parts) >= 2 and precision >= 0.5, precision


def real_pairs(results: dict, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Training pairs (handle part, other part) of segmented real meshes: parts that are
    >= 50 % human handle faces against every part that is not."""
    pairs = []
    for name in names:
        segmented, handle = results[name]["segmented"], results[name]["handle_mask"]
        if len(segmented.parts) < 2:
            continue
        codes = object_coding(segmented)
        usable = usable_parts(segmented, codes)
        share = np.array([part_precision(segmented.face_labels, p.label, handle)
                          for p in segmented.parts])
        for first in np.flatnonzero(usable & (share >= 0.5)):
            pairs += [codes[[first, second]] for second in np.flatnonzero(usable & (share < 0.5))]
    pairs = np.array(pairs).reshape(-1, 2, 8)
    return pairs, np.ones(pairs.shape[0])


def _weights(model, directory: Path, name: str) -> HandleParams:
    return HandleParams(weights_path=str(model.save(directory / f"{name}.json")))


def _run_object(name, group, mesh, labels, handle, config, service_config) -> dict:
    runs = [run_pipeline(mesh, config) for _ in range(REPEATS)]
    result = runs[0]
    timings = {key: statistics.median(r.timings.get(key, float("nan")) for r in runs)
               for key in ("segmentation", "superquadric", "handle", "grasp", "total")}
    service_total = statistics.median(run_pipeline(mesh, service_config).timings["total"]
                                      for _ in range(REPEATS))
    row = {"name": name, "group": group, "faces": mesh.face_count, "vertices": mesh.vertex_count,
           "success": result.status.success, "status": result.status.message, "timings": timings,
           "service_total": service_total, "segmented": result.segmented, "handle_mask": handle}
    if result.segmented is None:
        return row
    row["parts"] = len(result.segmented.parts)
    row["rand_error"] = rand_error(result.segmented.face_labels, labels)
    row["right"], row["precision"] = handle_right(result.segmented, result.segmented.handle_part,
                                                  handle)
    row["classes"] = "/".join(p.superquadric.model_class.label for p in result.segmented.parts)
    contacts = result.grasp.contacts if result.grasp is not None else []
    row["contacts_on_handle"] = bool(contacts) and all(handle[c.face] for c in contacts)
    return row


def _category(name: str, group: str) -> str:
    if group == "objects":
        return "shared objects"
    return next(c for c in CATEGORIES if name.startswith(c)) + "s"


def run(report) -> None:
    objects = real_objects()
    if not any(group == "psb" for _, group, *_ in objects):
        report.text("psb-dev is not available here (../shared/data/psb-dev): section skipped.")
        return
    if report.quick:
        objects = [o for o in objects if o[0] in ("Cup_22", "Plier_202", "Vase_362", "hammer")]
    names = [o[0] for o in objects if o[1] == "psb"]
    dev, held = split(names)
    config = PipelineConfig()
    service_config = load_config(default_params_file())
    results = {}
    for index, (name, group, mesh, labels, handle) in enumerate(objects, 1):
        results[name] = _run_object(name, group, mesh, labels, handle, config, service_config)
        report.progress(f"real {index}/{len(objects)} {name}")

    data = load_training_set(SHIPPED_FEATURES)
    with tempfile.TemporaryDirectory() as scratch:
        directory = Path(scratch)
        paper = _weights(train(data.pairs, data.first_is_handle, TrainConfig()), directory, "paper")
        real = real_pairs(results, [n for n in dev if n in results])
        with_real = _weights(
            train(np.concatenate([data.pairs] + [real[0]] * REAL_COPIES),
                  np.concatenate([data.first_is_handle] + [real[1]] * REAL_COPIES), SHIPPED_CONFIG),
            directory, "with_real",
        )
        for row in results.values():
            segmented = row["segmented"]
            if segmented is None:
                row["paper_right"] = row["real_right"] = False
                continue
            for key, params in (("paper_right", paper), ("real_right", with_real)):
                chosen = choose_handle(segmented, params).handle_part
                row[key] = handle_right(segmented, chosen, row["handle_mask"])[0]

    rows = list(results.values())
    table = []
    for row in rows:
        t = row["timings"]
        table.append([
            row["name"], "held out" if row["name"] in held else ("dev" if row["group"] == "psb" else "-"),
            row["faces"], row.get("parts", 0), row.get("classes", "-"),
            "yes" if row.get("right") else "NO", round(row.get("precision", 0.0), 2),
            "yes" if row.get("paper_right") else "NO",
            "yes" if row.get("contacts_on_handle") else "NO",
            row.get("rand_error", float("nan")), t["segmentation"],
            1e4 * t["segmentation"] / row["faces"], t["total"],
            paper_seconds(row["vertices"]) / t["total"], row["service_total"],
            paper_seconds(row["vertices"]) / row["service_total"],
        ])
    report.table(
        ["object", "split", "faces", "parts", "fitted classes", "handle right (shipped)",
         "chosen part's handle share", "handle right (paper's net)", "contacts on the handle",
         "1 - Rand index", "segmentation (s)", "segmentation per 10k faces (s)",
         "pipeline (s)", "speed-up over the paper", "pipeline, the suite's parameters (s)",
         "speed-up, the suite's parameters"],
        table,
        caption=f"Default pipeline (4 fingers), median of {REPEATS} runs per object. The suite's "
        "parameters: the pipeline as the full-grasp service and the topic pipeline run it "
        "(src/gbc_bringup/config/gbc.yaml: 8 certified grasps ranked and 2 refined, against the "
        "library's 32 and 4; the whole-pipeline benchmark's setting): the same parts and handle, "
        "the grasp search stopped after 8 certified grasps.",
    )

    def share(selected: list[dict], key: str) -> str:
        hits = sum(bool(r.get(key)) for r in selected)
        return f"{hits}/{len(selected)} ({100.0 * hits / max(len(selected), 1):.0f} %)"

    summary = []
    for category in ("Cups", "Pliers", "Vases", "shared objects"):
        for part_name, members in (("all", None), ("held out", held), ("dev", dev)):
            selected = [r for r in rows if _category(r["name"], r["group"]) == category
                        and (members is None or r["name"] in members)]
            if not selected or (category == "shared objects" and members is not None):
                continue
            seg = [1e4 * r["timings"]["segmentation"] / r["faces"] for r in selected]
            speed = [paper_seconds(r["vertices"]) / r["timings"]["total"] for r in selected]
            service_speed = [paper_seconds(r["vertices"]) / r["service_total"] for r in selected]
            summary.append([
                category, part_name, len(selected), share(selected, "right"),
                share(selected, "paper_right"),
                share(selected, "real_right") if members is held else "-",
                share(selected, "contacts_on_handle"),
                float(np.mean([r.get("rand_error", 1.0) for r in selected])),
                max(seg), min(speed), min(service_speed),
            ])
    report.table(
        ["category", "objects", "n", "handle right: shipped", "paper's net (baseline)",
         f"shipped recipe + dev-split real pairs x{REAL_COPIES}", "contacts all on the handle",
         "mean 1 - Rand index", "worst segmentation per 10k faces (s)",
         "smallest speed-up over the paper", "the same, the suite's parameters"],
        summary,
        caption="Targets: handle right >= 85 % on cups, vases and the shared objects; "
        "segmentation <= 0.1 s per 10k faces on every mesh; speed-up >= 20x on every real mesh.",
    )

    clouds = []
    for labelled in shared_objects() if not report.quick else shared_objects()[:1]:
        samples = sample_surface(labelled.mesh, CLOUD_POINTS, seed=0)
        noise = CLOUD_NOISE * labelled.mesh.bounding_box_diagonal()
        points = samples.points + np.random.default_rng(0).normal(0.0, noise, samples.points.shape)
        mesh = cloud_to_mesh(points, None, CloudToMeshParams())
        seconds = median_time(lambda mesh=mesh: segment(mesh), repeats=REPEATS, warmup=0)
        clouds.append([labelled.mesh.object_id, mesh.face_count, seconds,
                       1e4 * seconds / mesh.face_count])
    report.table(
        ["reconstructed from a cloud", "faces", "segmentation (s)", "per 10k faces (s)"],
        clouds,
        caption=f"{CLOUD_POINTS} points, noise {CLOUD_NOISE} of the diagonal, normals estimated.",
    )

    held_rows = [r for r in rows if r["name"] in held and not r["name"].startswith("Plier")]
    report.result("held_out_cups_vases_handle_right", sum(r.get("right", False) for r in held_rows))
    report.result("held_out_cups_vases", len(held_rows))
    report.result("worst_segmentation_per_10k_faces",
                  max([1e4 * r["timings"]["segmentation"] / r["faces"] for r in rows]
                      + [c[3] for c in clouds]))
    report.result("smallest_real_speedup",
                  min(paper_seconds(r["vertices"]) / r["timings"]["total"] for r in rows))
    report.result("smallest_real_speedup_suite_parameters",
                  min(paper_seconds(r["vertices"]) / r["service_total"] for r in rows))

