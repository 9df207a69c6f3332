"""Hand grasps (issue 15, paper 7.4.2): per real hand, how often the handle gets a feasible,
collision-free grasp, how exactly the fingers reach their contacts, and how fast.

Objects: the procedural library at seeds 0 and 1, the five labelled real meshes
(../shared/data/objects) and the 27 Princeton benchmark meshes (../shared/data/psb-dev),
each segmented, fitted and given a handle once by the pipeline, then grasped by every
hand. "On the handle" means on the part the pipeline chose as handle (no fallback).
The multi-finger search is also run with reachability pruning off (RLG off: every
contact offered to every finger, IK from the open posture) on the library at seed 0, in
the same run, as a ratio. Nothing here was tuned on these objects: the search's
constants were set on the library at the development seeds (bench/dev_set.py).
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

TITLE = "Hand grasps: real hands on real meshes (paper 7.4.2)"
SEEDS = (0, 1)
BUDGET = 2.0  # s per object and hand for the hand search
SPEED_VERTICES = 7613
SPEED_REPEATS = 3


def _objects(quick: bool) -> list[tuple[str, object]]:
    from gbc_objects import make_object
    from gbc_objects.catalog import catalog, default_shared_directory, shared_objects

    names = catalog()[:6] if quick else catalog()
    objects = [(f"library/{n}@{s}", make_object(n, seed=s).mesh) for s in SEEDS[: 1 if quick else 2]
               for n in names]
    shared = default_shared_directory()
    if shared.is_dir():
        objects += [(f"objects/{o.mesh.object_id}", o.mesh) for o in shared_objects()]
        from bench.psb_meshes import psb_meshes

        objects += [(f"psb/{p.name}", p.mesh) for p in psb_meshes(4 if quick else None)]
    return objects


def _segment_all(report, objects):
    from gbc_tools.pipeline import run_pipeline

    segmented = []
    for index, (name, mesh) in enumerate(objects):
        if index % 10 == 0:
            report.progress(f"segmenting {index + 1}/{len(objects)}")
        result = run_pipeline(mesh, until="handle")
        segmented.append((name, result.segmented if result.status.success else None))
    return segmented


def _grasp_rows(report, hand_name: str, segmented, pruning: bool = True) -> list[dict]:
    from gbc_common.errors import GbcError
    from gbc_grasp.hand_planner import plan_hand_grasps
    from gbc_grasp.params import GraspParams

    rows = []
    params = GraspParams(hand=hand_name, time_budget=BUDGET)
    for index, (name, item) in enumerate(segmented):
        if index % 10 == 0:
            report.progress(f"{hand_name}{'' if pruning else ' (RLG off)'}: {index + 1}/{len(segmented)}")
        row = {"object": name, "hand": hand_name, "ok": False, "on_handle": False}
        if item is None:
            row["status"] = "pipeline failed before the grasp"
            rows.append(row)
            continue
        start = time.perf_counter()
        try:
            plan = plan_hand_grasps(item, dataclasses.replace(params, seed=0), reachability_pruning=pruning)
        except GbcError as error:
            row.update(status=error.code.name, seconds=time.perf_counter() - start)
            rows.append(row)
            continue
        seconds = time.perf_counter() - start
        row.update(
            ok=True, on_handle=plan.part == item.handle_part, status="OK", seconds=seconds,
            first=plan.search.time_to_first, grasps=len(plan.grasps),
            residuals=[float(r) for c in plan.candidates for r in c.ik_residuals],
            penetration=max(c.penetration for c in plan.candidates),
            clearance=min(c.clearance for c in plan.candidates),
            verification_failures=plan.search.verification_failures,
        )
        rows.append(row)
    return rows


def _pipeline_speed(hand_name: str) -> dict:
    """Segmentation to the ranked hand grasps on the 7,613-vertex mug, median of repeats."""
    from gbc_common.errors import GbcError
    from gbc_grasp.hand_planner import plan_hand_grasps
    from gbc_grasp.params import GraspParams
    from gbc_objects import make_object
    from gbc_tools.pipeline import run_pipeline

    mesh = make_object("mug", seed=0, target_vertices=SPEED_VERTICES).mesh
    params = GraspParams(hand=hand_name, time_budget=BUDGET, seed=0)
    totals, firsts, lists, status = [], [], [], "OK"
    for _ in range(SPEED_REPEATS + 1):  # the first run warms caches (hand load, imports)
        start = time.perf_counter()
        result = run_pipeline(mesh, until="handle")
        before = time.perf_counter() - start
        try:
            plan = plan_hand_grasps(result.segmented, params)
        except GbcError as error:
            status = error.code.name
            totals.append(time.perf_counter() - start)
            firsts.append(float("nan"))
            lists.append(0)
            continue
        totals.append(time.perf_counter() - start)
        firsts.append(before + plan.search.time_to_first)
        lists.append(len(plan.grasps))
    return {
        "vertices": mesh.vertex_count,
        "status": status,
        "whole_pipeline_s": statistics.median(totals[1:]),
        "to_first_hand_grasp_s": statistics.median(firsts[1:]),
        "grasps": lists[-1],
    }


def _share(rows: list[dict], key: str) -> float:
    return 100.0 * sum(r[key] for r in rows) / max(len(rows), 1)


def run(report) -> None:
    from gbc_hands import hand_names, load_hand

    objects = _objects(report.quick)
    segmented = _segment_all(report, objects)
    targets = {"franka_hand": 90, "robotiq_2f85": 90, "barrett_bh282": 90, "allegro_right": 80}
    summary, all_rows, ratios = [], {}, []
    for hand_name in hand_names():
        start = time.perf_counter()
        load_hand(hand_name)
        load_s = time.perf_counter() - start
        rows = _grasp_rows(report, hand_name, segmented)
        all_rows[hand_name] = rows
        report.progress(f"{hand_name}: {_share(rows, 'on_handle'):.1f} % on the handle")
        done = [r for r in rows if r["ok"]]
        residuals = np.array([x for r in done for x in r["residuals"]]) * 1e3
        speed = _pipeline_speed(hand_name)
        groups = {g: [r for r in rows if r["object"].startswith(g)] for g in ("library", "objects", "psb")}
        summary.append([
            hand_name, load_hand(hand_name).spec.kind, len(rows),
            f"{_share(rows, 'on_handle'):.1f} %", f">= {targets.get(hand_name, 80)} %",
            " / ".join(f"{_share(groups[g], 'on_handle'):.0f}" for g in groups),
            f"{_share(rows, 'ok'):.1f} %",
            f"{np.median(residuals):.3f} / {np.percentile(residuals, 95):.3f}" if residuals.size else "-",
            f"{max((r['penetration'] for r in done), default=0) * 1e3:.2f}",
            f"{min((r['clearance'] for r in done), default=float('nan')) * 1e3:.2f}",
            f"{statistics.median([r['first'] for r in done]):.3f}" if done else "-",
            f"{statistics.median([r['seconds'] for r in done]):.3f}" if done else "-",
            f"{speed['whole_pipeline_s']:.3f}" + ("" if speed["status"] == "OK" else f" ({speed['status']})"),
            f"{speed['to_first_hand_grasp_s']:.3f}",
            sum(r.get("verification_failures", 0) for r in done),
            f"{load_s:.2f}",
        ])
        report.result(f"{hand_name}_speed", speed)
        report.result(f"{hand_name}_rows", rows)
        if not load_hand(hand_name).spec.parallel_jaw:
            subset = [s for s, (name, _) in zip(segmented, objects, strict=True) if name.endswith("@0")]
            off = _grasp_rows(report, hand_name, subset, pruning=False)
            on = [r for r in rows if r["object"].endswith("@0")]
            first_on = [r["first"] for r in on if r["ok"]]
            first_off = [r["first"] for r in off if r["ok"]]
            ratios.append([
                hand_name, len(on), f"{_share(on, 'ok'):.0f} %", f"{_share(off, 'ok'):.0f} %",
                f"{statistics.median(first_on):.3f}" if first_on else "-",
                f"{statistics.median(first_off):.3f}" if first_off else "-",
                f"{statistics.median(first_off) / statistics.median(first_on):.1f}x"
                if first_on and first_off else "-",
            ])
            report.result(f"{hand_name}_rlg_off_rows", off)
    report.table(
        ["hand", "kind", "objects", "grasp on the handle", "target", "library / objects / psb (%)",
         "a grasp (any part)", "IK residual median / p95 (mm)", "deepest pad penetration (mm, bound)",
         "smallest link clearance (mm, bound)", "median time to first (s)", "median time to list (s)",
         f"whole pipeline at {SPEED_VERTICES} vertices, to the list (s)", "to the first (s)",
         "LP rejections", "hand load (s)"],
        summary,
        caption=f"Hand search budget {BUDGET} s per object; list = up to 8 ranked grasps. Whole "
                f"pipeline: segmentation to the ranked list on the {SPEED_VERTICES}-vertex mug, "
                f"median of {SPEED_REPEATS} after a warm-up. Penetration is the certified bound "
                "(the smallest back-off that clears the fingertip link); clearance is fcl's exact "
                "distance, or for a link whose bounding spheres keep the clearance, their lower bound.",
    )
    if ratios:
        report.table(
            ["hand", "objects (library @0)", "success RLG on", "success RLG off",
             "median time to first, on (s)", "off (s)", "off / on"],
            ratios,
            caption="Reachability pruning (RLG workspace spheres + sampled workspace) against the "
                    "same search offering every contact to every finger, same run.",
        )
    failures = [[r["hand"], r["object"], r["status"]] for rows in all_rows.values() for r in rows
                if not r["on_handle"]]
    if failures:
        report.table(["hand", "object", "status"], failures,
                     caption="Objects without a hand grasp on the handle (OK: grasped another part).")
