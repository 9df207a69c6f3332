"""Handle classifier: 10-fold validation, two generalisation tests, classifier time.

- 10-fold cross-validation on the 864 two-part training examples (12 archetypes x 72), for
  the paper's 5 hidden units and other widths, plus leave-one-archetype-out.
- Generalisation test 1: catalogue objects of the training categories, made by the object
  library's own builders (new shapes and sizes, up to 3 parts), at seeds never trained on.
- Generalisation test 2: catalogue objects outside the 12 archetypes and every real mesh of
  shared/data/objects.
Success: the faces of the chosen part overlap the ground-truth handle faces with IoU >= 0.5.
Both reductions are scored: round robin, and the paper's pairwise order (seed 0, and the
mean over 10 seeds). An ablation table scores classifier variants (single nets of several
seeds, the shipped 5-net average, size normalisation per pair or per object, weighted and
log-odds round robins) on the same segmented and fitted test objects.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dev_set import DEV_SEEDS
from timing import median_time

from gbc_common.coding import object_coding
from gbc_common.meshio import LabelledMesh
from gbc_common.metrics import face_iou
from gbc_handle import HandleParams, choose_handle, load_model
from gbc_handle.classify import usable_parts
from gbc_handle.model import HandleModel
from gbc_handle.train import SHIPPED_CONFIG, TrainConfig, cross_validate, train, train_members
from gbc_objects.catalog import make_object, shared_objects
from gbc_tools.archetypes import ARCHETYPE_NAMES
from gbc_tools.handle_data import stale_entries, training_set
from gbc_tools.pipeline import PipelineConfig, run_pipeline

TITLE = "Handle classifier (natural grasping component, paper section 5)"

TRAINING_CATEGORIES = (
    "mug",
    "bucket",
    "pan",
    "hammer",
    "screwdriver",
    "knife",
    "spoon",
    "bottle",
    "wine_glass",
    "brandy_glass",
)
NOVEL_CATEGORIES = (
    "jug",
    "saucepan",
    "kettle",
    "teapot",
    "watering_can",
    "champagne_flute",
    "axe",
    "wrench",
    "ladle",
    "spatula",
    "toothbrush",
    "paintbrush",
    "flashlight",
)
VERTICES = 2000
PAIRWISE_SEEDS = 10


def _test1_objects(quick: bool) -> list[tuple[str, int]]:
    seeds = (101,) if quick else (101, 102)
    objects = [(name, seed) for seed in seeds for name in TRAINING_CATEGORIES]
    if not quick:  # more of the categories that have 3 parts in the library
        objects += [(name, 103) for name in ("bucket", "wine_glass", "brandy_glass", "bottle", "screwdriver")]
    return objects


def _test2_objects(quick: bool) -> list[tuple[str, int]]:
    seeds = (201,) if quick else (201, 202, 203)
    return [(name, seed) for seed in seeds for name in NOVEL_CATEGORIES]


# First net seeds of independent ensembles of the shipped recipe (0: the shipped one).
RECIPE_SEEDS = tuple(k * SHIPPED_CONFIG.members for k in range(5))
_TRAINED: dict[TrainConfig, HandleModel] = {}


def _trained(data, config: TrainConfig) -> HandleModel:
    """The model of `config` on the training set; trained once per benchmark run (training
    is deterministic, and recipe selection and the ablation need the same ensembles)."""
    if config not in _TRAINED:
        _TRAINED[config] = train(data.pairs, data.first_is_handle, config)
    return _TRAINED[config]


def _dev_objects() -> list[LabelledMesh]:
    names = TRAINING_CATEGORIES + NOVEL_CATEGORIES
    return [make_object(name, seed, VERTICES) for seed in DEV_SEEDS for name in names]


def _recipe_selection(report, data) -> None:
    """Training recipes scored on the development set, the basis of SHIPPED_CONFIG's epochs.

    The development set is every catalogue category at seeds no test uses, so choosing on
    it looks at no test object; each recipe is trained from several seeds because one
    ensemble's score moves by a few objects with its seed.
    """
    meshes = _dev_objects()
    config = PipelineConfig()
    rows = []
    for index, labelled in enumerate(meshes, 1):
        fitted = run_pipeline(labelled.mesh, config, until="fit")
        rows.append({"segmented": fitted.segmented if fitted.status.success else None})
        if index % 10 == 0:
            report.progress(f"development set: fitted {index}/{len(meshes)}")
    candidates = [
        ("paper's data only, 2000 epochs",
         dataclasses.replace(SHIPPED_CONFIG, epochs=2000, augment_copies=0)),
        ("jittered copies, 2000 epochs", dataclasses.replace(SHIPPED_CONFIG, epochs=2000)),
        ("jittered copies, 1000 epochs", dataclasses.replace(SHIPPED_CONFIG, epochs=1000)),
        ("jittered copies, 500 epochs", dataclasses.replace(SHIPPED_CONFIG, epochs=500)),
    ]
    table, results = [], {}
    for label, candidate in candidates:
        got = []
        for seed in RECIPE_SEEDS:
            report.progress(f"development set: {label}, seed {seed}")
            model = _trained(data, dataclasses.replace(candidate, seed=seed))
            got.append(_successes(rows, meshes, lambda s, m=model: _variant_handle(s, m)))
        shipped = " (shipped)" if candidate == SHIPPED_CONFIG else ""
        spread = f"{min(got)}-{max(got)}"
        table.append([label + shipped, float(np.mean(got)), spread, " ".join(map(str, got))])
        results[label] = got
    report.table(
        ["recipe (5 x 5-unit nets)", f"mean handles found (of {len(meshes)})", "min-max", "per seed"],
        table,
        caption=f"Recipe selection on the development set: the {len(meshes)} catalogue objects at "
        f"seeds {DEV_SEEDS[0]}-{DEV_SEEDS[-1]} (no test object), round robin, IoU >= 0.5, "
        f"ensembles from first seeds {', '.join(map(str, RECIPE_SEEDS))}",
    )
    report.result("recipe_selection", results)
    # The default reduction is chosen on the same set, with the shipped weights.
    round_robin = _successes(
        rows, meshes, lambda s: choose_handle(s, HandleParams(reduction="round_robin")).handle_part
    )
    pairwise = [
        _successes(rows, meshes,
                   lambda s, k=k: choose_handle(s, HandleParams(reduction="pairwise", seed=k)).handle_part)
        for k in range(PAIRWISE_SEEDS)
    ]
    report.table(
        ["many-part reduction (shipped weights)", f"handles found (of {len(meshes)})"],
        [["round robin (default)", round_robin],
         [f"paper's pairwise, mean of {PAIRWISE_SEEDS} orders [min-max]",
          f"{np.mean(pairwise):.1f} [{min(pairwise)}-{max(pairwise)}]"]],
        caption="Default reduction, chosen on the development set",
    )
    report.result("reduction_selection", {"round_robin": round_robin, "pairwise": pairwise})
    if np.mean(pairwise) <= round_robin:
        report.text("Round robin stays the default: it is at least as good here, does not depend "
                    "on an order, and ranks every part (the grasp stage falls back along that "
                    "ranking when a handle cannot carry a grasp). The generalisation tests below "
                    "score both reductions but choose nothing.")
    else:
        report.text("The paper's pairwise reduction finds more handles here than round robin, "
                    "which is the default: switch HandleParams.reduction.")


def _cross_validation(report, data) -> None:
    widths = (5,) if report.quick else (2, 3, 5, 8, 16)
    configs = [(f"{w}", TrainConfig(hidden_units=w)) for w in widths]
    shipped_name = f"{SHIPPED_CONFIG.members} x {SHIPPED_CONFIG.hidden_units} (shipped)"
    configs.append((shipped_name, SHIPPED_CONFIG))
    rows, results = [], {}
    for name, config in configs:
        start = time.perf_counter()
        cv = cross_validate(data.pairs, data.first_is_handle, config, folds=10, seed=0)
        wall = time.perf_counter() - start
        rows.append(
            [
                name,
                100 * cv.mean_train,
                100 * cv.mean_test,
                100 * min(cv.test_accuracy),
                len(cv.wrong_test_examples),
                wall,
            ]
        )
        results[name] = {"train": cv.mean_train, "test": cv.mean_test, "wrong": cv.wrong_test_examples}
        report.progress(f"10-fold CV, {name} hidden: test {100 * cv.mean_test:.2f} %")
        if config == SHIPPED_CONFIG:
            wrong = [
                f"{ARCHETYPE_NAMES[data.archetype[i]]}#{data.variation[i]}" for i in cv.wrong_test_examples
            ]
            report.result("cv10_wrong_examples", wrong)
            report.result("cv10_shipped", {"train": cv.mean_train, "test": cv.mean_test})
    report.table(
        ["hidden units", "train %", "test %", "worst fold test %", "wrong test examples", "time (s)"],
        rows,
        caption="10-fold cross-validation on the 864 two-part examples (paper: 99.45 % train, "
        "98.97 % test, 5 hidden units; accuracy over both part orders). Single nets of each "
        "width (seed 0), and the shipped mean of 5 five-unit nets (seeds 0-4)",
    )
    report.result("cv10", results)
    if not report.quick:
        single = cross_validate(data.pairs, data.first_is_handle, TrainConfig(), groups=data.archetype)
        shipped = cross_validate(data.pairs, data.first_is_handle, SHIPPED_CONFIG, groups=data.archetype)
        rows = [
            [ARCHETYPE_NAMES[i], 100 * a, 100 * b]
            for i, (a, b) in enumerate(zip(single.test_accuracy, shipped.test_accuracy, strict=True))
        ]
        rows.append(["mean", 100 * single.mean_test, 100 * shipped.mean_test])
        report.table(
            ["held-out archetype", "test % (one 5-unit net)", f"test % ({shipped_name})"],
            rows,
            caption="Leave one archetype out: each archetype is classified by nets that never "
            "saw it (harder than the paper's CV)",
        )
        report.result(
            "leave_one_archetype_out",
            {
                "single": dict(zip(ARCHETYPE_NAMES, single.test_accuracy, strict=True)),
                "shipped": dict(zip(ARCHETYPE_NAMES, shipped.test_accuracy, strict=True)),
            },
        )


def _evaluate(labelled: LabelledMesh, config: PipelineConfig) -> dict:
    fitted = run_pipeline(labelled.mesh, config, until="fit")
    row = {
        "object": labelled.mesh.object_id,
        "gt_parts": len(labelled.part_names),
        "handle": "+".join(labelled.handle_parts),
    }
    if not fitted.status.success:
        row.update(
            error=fitted.status.message,
            parts=0,
            iou_rr=0.0,
            ok_rr=False,
            ok_pw=False,
            pw_mean=0.0,
            segmented=None,
            handle_part=-1,
        )
        return row
    segmented = fitted.segmented
    truth = labelled.handle_face_mask()

    def iou_of(params: HandleParams) -> tuple[float, int]:
        handled = choose_handle(segmented, params)
        return face_iou(segmented.face_labels == handled.handle_part, truth), handled.handle_part

    iou_rr, handle_rr = iou_of(HandleParams(reduction="round_robin"))
    pairwise = [iou_of(HandleParams(reduction="pairwise", seed=s))[0] for s in range(PAIRWISE_SEEDS)]
    row.update(
        parts=len(segmented.parts),
        iou_rr=iou_rr,
        ok_rr=iou_rr >= 0.5,
        ok_pw=pairwise[0] >= 0.5,
        pw_mean=float(np.mean([iou >= 0.5 for iou in pairwise])),
        segmented=segmented,
        handle_part=handle_rr,
        fit_s=fitted.timings.get("segmentation", 0.0) + fitted.timings.get("superquadric", 0.0),
        classify_s=median_time(lambda: choose_handle(segmented, HandleParams()), repeats=7),
        classes="/".join(p.superquadric.model_class.label for p in segmented.parts),
    )
    return row


def _generalisation(report, name: str, caption: str, meshes: list[LabelledMesh]) -> list[dict]:
    config = PipelineConfig()
    rows = []
    for index, labelled in enumerate(meshes, 1):
        rows.append(_evaluate(labelled, config))
        report.progress(f"{name}: {index}/{len(meshes)} {labelled.mesh.object_id}")
    table = [
        [
            r["object"],
            r["gt_parts"],
            r["handle"],
            r["parts"],
            r.get("classes", "-"),
            r["iou_rr"],
            "yes" if r["ok_rr"] else "NO",
            "yes" if r["ok_pw"] else "NO",
            100 * r["pw_mean"],
            1e3 * r.get("classify_s", float("nan")),
            r.get("fit_s", float("nan")),
        ]
        for r in rows
    ]
    report.table(
        [
            "object",
            "GT parts",
            "GT handle",
            "segmented parts",
            "fitted classes",
            "IoU (round robin)",
            "ok round robin",
            "ok pairwise seed 0",
            "ok pairwise, % of 10 seeds",
            "classifier (ms)",
            "segment+fit (s)",
        ],
        table,
        caption=caption,
    )
    count = len(rows)
    summary = {
        "objects": count,
        "round_robin": sum(r["ok_rr"] for r in rows) / count,
        "pairwise_seed0": sum(r["ok_pw"] for r in rows) / count,
        "pairwise_mean_over_seeds": float(np.mean([r["pw_mean"] for r in rows])),
        "failures_round_robin": [r["object"] for r in rows if not r["ok_rr"]],
    }
    report.text(
        f"**{name}**: round robin {sum(r['ok_rr'] for r in rows)}/{count} "
        f"({100 * summary['round_robin']:.1f} %), pairwise (seed 0) "
        f"{sum(r['ok_pw'] for r in rows)}/{count} ({100 * summary['pairwise_seed0']:.1f} %), "
        f"pairwise mean over {PAIRWISE_SEEDS} orders {100 * summary['pairwise_mean_over_seeds']:.1f} %."
    )
    report.result(name, summary)
    return rows


def _sheet(report, rows: list[dict], meshes: list[LabelledMesh]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gbc_tools.render import render_object

    columns = 10
    lines = -(-len(rows) // columns)
    figure = plt.figure(figsize=(2.0 * columns, 2.2 * lines), dpi=60)
    for index, (row, labelled) in enumerate(zip(rows, meshes, strict=True)):
        axes = figure.add_subplot(lines, columns, index + 1, projection="3d")
        segmented = row["segmented"]
        labels = segmented.face_labels if segmented is not None else None
        mark = "ok" if row["ok_rr"] else "WRONG"
        render_object(
            None, labelled.mesh, labels, row["handle_part"], axes=axes, title=f"{row['object']} {mark}"
        )
    figure.tight_layout()
    figure.savefig(report.plot_path("generalisation_sheet"))
    plt.close(figure)


ABLATION_SEEDS = 10


def _variant_handle(segmented, model, per_pair_sizes=True, weighting="none", log_odds=False) -> int:
    """Label chosen by a round-robin variant (the shipped classifier's rule when all defaults)."""
    if len(segmented.parts) == 1:
        return segmented.parts[0].label
    codes = object_coding(segmented)
    usable = np.flatnonzero(usable_parts(segmented, codes))
    if usable.size == 1:
        return segmented.parts[int(usable[0])].label
    codes = codes[usable]
    count = len(usable)
    first, second = np.nonzero(~np.eye(count, dtype=bool))
    logit = np.zeros((count, count))
    logit[first, second] = model.pair_score(codes[first], codes[second], per_pair_sizes)
    value = logit if log_odds else 1.0 / (1.0 + np.exp(-np.clip(logit, -60.0, 60.0)))
    area = np.array([segmented.parts[i].area for i in usable], dtype=np.float64)
    opponent = area / area.sum() if weighting == "area" else np.ones(count)
    weights = np.tile(opponent, (count, 1))
    np.fill_diagonal(weights, 0.0)
    scores = (value * weights).sum(axis=1) / weights.sum(axis=1)
    if weighting == "strength":  # a win counts by the loser's own score (fixed point)
        for _ in range(20):
            strong = weights * scores[None, :]
            scores = (value * strong).sum(axis=1) / np.maximum(strong.sum(axis=1), 1e-12)
    return segmented.parts[int(usable[int(np.argmax(scores))])].label


def _successes(rows: list[dict], meshes: list[LabelledMesh], choose) -> int:
    count = 0
    for row, labelled in zip(rows, meshes, strict=True):
        segmented = row["segmented"]
        if segmented is None:
            continue
        label = choose(segmented)
        count += face_iou(segmented.face_labels == label, labelled.handle_face_mask()) >= 0.5
    return int(count)


def _ablation(report, data, shipped, rows1, rows2, test1, test2) -> None:
    """Classifier variants on the same fitted test objects (segmentation and fitting fixed)."""
    def score(choose) -> tuple[int, int]:
        return _successes(rows1, test1, choose), _successes(rows2, test2, choose)

    singles, _ = train_members(data.pairs, data.first_is_handle, TrainConfig(members=ABLATION_SEEDS))
    single_scores = [score(lambda s, m=m: _variant_handle(s, m)) for m in singles]
    t1 = [a for a, _ in single_scores]
    t2 = [b for _, b in single_scores]
    n1, n2 = len(test1), len(test2)
    table = [
        ["one 5-unit net, seed 0 (the paper's classifier)", "round robin", *single_scores[0]],
        [f"one 5-unit net, mean of seeds 0-{ABLATION_SEEDS - 1} [min-max]", "round robin",
         f"{np.mean(t1):.1f} [{min(t1)}-{max(t1)}]", f"{np.mean(t2):.1f} [{min(t2)}-{max(t2)}]"],
    ]
    variants = [
        ("round robin (shipped default)", {}),
        ("round robin, sizes normalised per object, not per pair", {"per_pair_sizes": False}),
        ("round robin, opponents weighted by area", {"weighting": "area"}),
        ("round robin, opponents weighted by their own score", {"weighting": "strength"}),
        ("round robin on mean log-odds (Bradley-Terry strength)", {"log_odds": True}),
    ]
    name = f"mean of {SHIPPED_CONFIG.members} 5-unit nets (shipped)"
    results = {"single_seed_t1": t1, "single_seed_t2": t2}
    for label, options in variants:
        got = score(lambda s, o=options: _variant_handle(s, shipped, **o))
        table.append([name, label, *got])
        results[label] = got
    # The same ensemble trained on the 864 pairs alone: what the jittered copies add.
    plain = train(data.pairs, data.first_is_handle, dataclasses.replace(SHIPPED_CONFIG, augment_copies=0))
    got = score(lambda s: _variant_handle(s, plain))
    table.append([f"mean of {SHIPPED_CONFIG.members} 5-unit nets, no jittered copies", "round robin", *got])
    results["no jittered copies"] = got
    # The same recipe from other seeds (nets and jitter): how much of a test score is luck.
    recipe = [score(lambda s: _variant_handle(s, shipped))]
    for repeat, seed in enumerate(RECIPE_SEEDS[1:], 2):
        report.progress(f"ablation: shipped recipe, repeat {repeat}/{len(RECIPE_SEEDS)}")
        model = _trained(data, dataclasses.replace(SHIPPED_CONFIG, seed=seed))
        recipe.append(score(lambda s, m=model: _variant_handle(s, m)))
    r1, r2 = [a for a, _ in recipe], [b for _, b in recipe]
    table.append([f"shipped recipe, {len(RECIPE_SEEDS)} seeds (0 shipped) mean [min-max]", "round robin",
                  f"{np.mean(r1):.1f} [{min(r1)}-{max(r1)}]", f"{np.mean(r2):.1f} [{min(r2)}-{max(r2)}]"])
    results["shipped recipe t1"], results["shipped recipe t2"] = r1, r2
    pairwise = score(
        lambda s: choose_handle(s, HandleParams(reduction="pairwise", seed=0)).handle_part
    )
    table.append([name, "paper's pairwise reduction, seed 0", *pairwise])
    results["pairwise seed 0"] = pairwise
    report.table(
        ["classifier", "many-part reduction", f"test 1 (of {n1})", f"test 2 (of {n2})"],
        table,
        caption="Ablation on the same segmented and fitted test objects (successes, IoU >= 0.5); "
        "segmentation failures (one part, or the handle merged into another part) count as "
        "failures in every row",
    )
    report.result("ablation", results)


def run(report) -> None:
    data, rebuilt = training_set()
    stale = stale_entries(data)
    if rebuilt:
        report.progress("no training features were cached: rebuilt them")
    if stale:
        report.text(f"**Note:** the shipped training features were made with other {stale} "
                    "than the pipeline now uses; `gbc train-handle --rebuild` refreshes them.")
    model = load_model()
    fallbacks = int(data.ground_truth_fallback.sum())
    trained = model.metadata.get("train_config", {})
    report.text(
        f"Training set `{data.metadata['data_version']}` (seed {data.metadata['data_seed']}): "
        f"{len(data)} two-part examples; segmentation gave other than two matching parts for "
        f"{fallbacks} ({100 * fallbacks / len(data):.1f} %), which were fitted on the "
        f"ground-truth split instead. Shipped weights: mean of "
        f"{model.metadata.get('train_config', {}).get('members', 1)} nets of "
        f"{model.metadata.get('train_config', {}).get('hidden_units', model.hidden_units)} hidden units, "
        f"trained for {trained.get('epochs', '?')} epochs on the examples plus "
        f"{trained.get('augment_copies', 0)} "
        f"jittered copies of each (noise {trained.get('augment_noise', 0.0)}), "
        f"train accuracy {100 * model.metadata.get('train_accuracy', float('nan')):.2f} %."
    )
    per_archetype = [
        [
            name,
            int(np.sum(data.ground_truth_fallback[data.archetype == i])),
            " ".join(
                f"{k}:{v}"
                for k, v in zip(
                    *np.unique(data.segmented_parts[data.archetype == i], return_counts=True), strict=True
                )
            ),
        ]
        for i, name in enumerate(ARCHETYPE_NAMES)
    ]
    report.table(
        ["archetype", "ground-truth fallbacks (of 72)", "segmented part counts"],
        per_archetype,
        caption="Segmentation of the training meshes",
    )
    report.result("training_examples", len(data))
    report.result("training_fallbacks", fallbacks)
    _cross_validation(report, data)
    if not report.quick:
        _recipe_selection(report, data)

    test1 = [make_object(name, seed, VERTICES) for name, seed in _test1_objects(report.quick)]
    test2 = [make_object(name, seed, VERTICES) for name, seed in _test2_objects(report.quick)]
    test2 += shared_objects()
    rows1 = _generalisation(
        report,
        "generalisation_1",
        "Generalisation test 1: training categories, new shapes and sizes (paper 17/17; target 100 %)",
        test1,
    )
    rows2 = _generalisation(
        report,
        "generalisation_2",
        "Generalisation test 2: objects outside the training archetypes and "
        "the real meshes (paper 81 %; target >= 85 %)",
        test2,
    )
    rows = rows1 + rows2
    classify = [r["classify_s"] for r in rows if "classify_s" in r]
    fit = [r["fit_s"] for r in rows if "fit_s" in r]
    report.text(
        f"Classifier time per object (median over objects of per-object medians, shipped "
        f"weights, round robin): {1e3 * float(np.median(classify)):.3f} ms; segmentation + "
        f"fitting of the same objects: {float(np.median(fit)):.2f} s (ratio "
        f"{float(np.median(fit)) / float(np.median(classify)):.0f}x)."
    )
    report.result("classifier_time_s_median", float(np.median(classify)))
    report.result("segment_fit_time_s_median", float(np.median(fit)))
    _ablation(report, data, model, rows1, rows2, test1, test2)
    _sheet(report, rows, test1 + test2)
