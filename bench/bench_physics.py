"""Physics (issue 16 item 3): does the best grasp hold in MuJoCo, and is it on the handle?

Objects: the procedural library at seeds 0 and 1, the labelled real meshes
(../shared/data/objects) and the Princeton benchmark meshes (../shared/data/psb-dev), and
point clouds sampled from the library at seed 0 and the real meshes (CLOUD_POINTS points
with their normals, seed 0, no noise) rebuilt by the pipeline's cloud_to_mesh. Each input
is segmented, fitted and given a handle once by the pipeline; then, per shipped hand:
- ours: the hand planner on the pipeline's handle (fallback parts allowed), grasps[0];
- ours + validate: the same list re-ranked by gbc_physics.validate_grasps within
  VALIDATE_BUDGET s of trials (meshes only: cloud_to_mesh's surface is in general not closed, so the
  simulator cannot give it a mass; validating on the true mesh would use what a robot
  with a cloud does not have);
- (a) the hand planner on the whole object as one part (no segmentation, no handle);
- (b) parallel jaws only, mesh inputs only (for time): Dex-Net-style random antipodal pairs
  on the whole mesh ranked by Ferrari-Canny epsilon, the jaw on the best pair that passes
  the placement check;
- (c) contacts on the handle with the hand posed by IK alone (bench/physics_baselines.py).
Each chosen grasp is simulated once on the true object (for a cloud: the mesh it was
sampled from) with the default SimulationParams (seed 0). "On the handle": every contact on
a ground-truth handle face (cloud inputs: the nearest face of the labelled mesh). Objects
the simulator cannot take (an open surface has no volume) are left out of every share.
Nothing here was tuned on these objects.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

TITLE = "Physics: does the best grasp hold? (MuJoCo)"
SEEDS = (0, 1)
HAND_BUDGET = 1.0  # s per object, hand and method for every search
VALIDATE_BUDGET = 2.0  # s of trials per object and hand for gbc_physics.validate_grasps
CLOUD_POINTS = 3000
CLOUD_SEED = 0
QUICK_HANDS = ("franka_hand", "barrett_bh282")
TARGETS = {True: 90, False: 80}  # parallel jaw -> target share (%) of objects whose best grasp holds
METHODS = {
    "ours": "ours: hand search on the handle",
    "ours_validate": "ours + validate (the simulator chooses, 2 s)",
    "whole": "(a) hand search on the whole object",
    "dexnet": "(b) Dex-Net-style antipodal pairs, whole object",
    "ik_only": "(c) point contacts on the handle, hand posed by IK only",
}
BASELINES = ("whole", "dexnet", "ik_only")


@dataclass
class Input:
    name: str  # e.g. library/mug@0
    group: str  # library, objects, psb
    kind: str  # mesh or cloud
    true_mesh: object  # ObjectMesh, outward-oriented: what is simulated and labelled
    handle_mask: np.ndarray  # (faces of true_mesh,) bool: ground-truth handle faces
    rows: dict = field(default_factory=dict)


def _objects(quick: bool) -> list[tuple[str, str, object, np.ndarray, bool]]:
    """(name, group, mesh, handle mask, also as a cloud) per object."""
    from gbc_common.geometry import outward_oriented
    from gbc_objects import make_object
    from gbc_objects.catalog import default_shared_directory, shared_objects

    names = ["mug", "hammer", "pan"] if quick else None
    found = []
    for seed in SEEDS[: 1 if quick else 2]:
        from gbc_objects.catalog import catalog

        for name in names or catalog():
            labelled = make_object(name, seed=seed)
            found.append((f"library/{name}@{seed}", "library", labelled.mesh,
                          labelled.handle_face_mask(), seed == 0 and (not quick or name == "mug")))
    shared = default_shared_directory()
    if shared.is_dir():
        for labelled in shared_objects()[: 1 if quick else None]:
            found.append((f"objects/{labelled.mesh.object_id}", "objects", labelled.mesh,
                          labelled.handle_face_mask(), True))
        from bench.psb_meshes import psb_meshes

        found += [(f"psb/{p.name}", "psb", p.mesh, p.handle_mask, False)
                  for p in psb_meshes(1 if quick else None)]
    return [(n, g, outward_oriented(m)[0], mask, cloud) for n, g, m, mask, cloud in found]


def _on_handle(grasp, item: Input, nearest) -> bool:
    if item.kind == "mesh":
        faces = np.array([c.face for c in grasp.contacts])
    else:
        faces = nearest(np.array([c.position for c in grasp.contacts]))
    return bool(faces.size and np.all(faces >= 0) and item.handle_mask[faces].all())


def _failed(error: Exception) -> dict:
    from gbc_common.errors import GbcError

    status = error.code.name if isinstance(error, GbcError) else f"{type(error).__name__}: {error}"
    return {"status": status, "held": False, "on_handle": False}


class _Runner:
    def __init__(self, report) -> None:
        from gbc_physics import SimulationParams, Simulator

        self.report = report
        self.simulator = Simulator(cache_size=8)
        self.params = SimulationParams()
        self.trial_times: list[float] = []
        self.validate_times: list[float] = []
        self.validated_counts: list[int] = []
        self.decomposition: dict[str, float] = {}
        self.scene_times: list[float] = []
        self.compiled: set[tuple[str, str]] = set()
        self.pipeline_times: dict[str, float] = {}
        self.cloud_times: list[float] = []

    def compile(self, item: Input, hand_name: str) -> None:
        """Build the (hand, object) scene once, timed (the decomposition is cached by then)."""
        from gbc_hands import load_hand

        if (hand_name, item.name) in self.compiled:
            return
        started = time.perf_counter()
        self.simulator.scene(item.true_mesh, load_hand(hand_name), self.params)
        self.scene_times.append(time.perf_counter() - started)
        self.compiled.add((hand_name, item.name))

    def simulate(self, mesh, grasp) -> dict:
        trial = self.simulator.simulate(mesh, grasp, self.params)
        self.trial_times.append(trial.wall_time)
        return {"held": trial.held, "held_share": trial.held_share, "trial_s": trial.wall_time,
                "displacement_mm": 1e3 * trial.displacement, "rotation_deg": trial.rotation}

    def method(self, row: dict, key: str, plan, item: Input, nearest) -> None:
        """Plan with `plan()` (timed) and simulate its first grasp on the true object."""
        started = time.perf_counter()
        try:
            grasp = plan()
        except Exception as error:  # a baseline's failure is a row, never the end of the run
            row[key] = {**_failed(error), "plan_s": time.perf_counter() - started}
            return
        entry = {"status": "OK", "plan_s": time.perf_counter() - started,
                 "on_handle": _on_handle(grasp, item, nearest)}
        try:
            entry.update(self.simulate(item.true_mesh, grasp))
        except Exception as error:
            entry.update(_failed(error))
            entry["status"] = f"simulation: {entry['status']}"
        row[key] = entry

    def ours(self, row: dict, item: Input, segmented, hand_name: str, nearest) -> None:
        from gbc_grasp.hand_planner import plan_hand_grasps
        from gbc_grasp.params import GraspParams

        started = time.perf_counter()
        try:
            plan = plan_hand_grasps(segmented, GraspParams(hand=hand_name, time_budget=HAND_BUDGET, seed=0))
        except Exception as error:
            row["ours"] = {**_failed(error), "plan_s": time.perf_counter() - started}
            row["ours_validate"] = dict(row["ours"]) if item.kind == "mesh" else None
            return
        plan_s = time.perf_counter() - started
        grasps = plan.grasps
        base = {"status": "OK", "plan_s": plan_s, "grasps": len(grasps)}
        if item.kind == "cloud":  # no validation: the rebuilt surface is not closed
            row["ours"] = {**base, "on_handle": _on_handle(grasps[0], item, nearest),
                           **self.simulate(item.true_mesh, grasps[0])}
            row["ours_validate"] = None
            return
        started = time.perf_counter()
        validation = self.simulator.validate(item.true_mesh, grasps, self.params, VALIDATE_BUDGET)
        self.validate_times.append(time.perf_counter() - started)
        self.validated_counts.append(validation.simulated)
        self.trial_times.extend(t.wall_time for t in validation.trials)
        # grasps[0] is always simulated (first, with the same params): the planner's best.
        trial = validation.trials[validation.planner_ranks.index(0)]
        row["ours"] = {**base, "on_handle": _on_handle(grasps[0], item, nearest), "held": trial.held,
                       "held_share": trial.held_share, "trial_s": trial.wall_time}
        best, best_trial = validation.grasps[0], validation.trials[0]
        row["ours_validate"] = {**base, "on_handle": _on_handle(best, item, nearest),
                                "held": best_trial.held, "held_share": best_trial.held_share,
                                "simulated": validation.simulated,
                                "validate_s": self.validate_times[-1]}


def _inputs(report, quick: bool) -> list[Input]:
    inputs = []
    for name, group, mesh, mask, cloud in _objects(quick):
        inputs.append(Input(name, group, "mesh", mesh, mask))
        if cloud:
            inputs.append(Input(name, group, "cloud", mesh, mask))
    return inputs


def _planning_mesh(runner: _Runner, item: Input):
    from gbc_common.geometry import sample_surface
    from gbc_tools.pipeline import PipelineConfig, mesh_from_cloud

    if item.kind == "mesh":
        return item.true_mesh
    samples = sample_surface(item.true_mesh, CLOUD_POINTS, seed=CLOUD_SEED)
    timings: dict[str, float] = {}
    mesh = mesh_from_cloud(samples.points, samples.normals, PipelineConfig(), timings)
    runner.cloud_times.append(timings["cloud_to_mesh"])
    return mesh


def _run_input(runner: _Runner, item: Input, hands: list[str]) -> None:
    import trimesh

    from gbc_hands import load_hand
    from gbc_physics.convex import convex_pieces
    from gbc_tools.pipeline import run_pipeline

    if item.name not in runner.decomposition:
        started = time.perf_counter()
        try:
            convex_pieces(item.true_mesh.vertices, item.true_mesh.faces, runner.simulator.decomposition)
            runner.decomposition[item.name] = time.perf_counter() - started
        except Exception as error:
            runner.decomposition[item.name] = float("nan")
            item.rows = {"status": f"not simulable: {_failed(error)['status']}"}
            return
    elif not np.isfinite(runner.decomposition[item.name]):
        item.rows = {"status": "not simulable"}
        return
    try:
        planning = _planning_mesh(runner, item)
    except Exception:  # counted as a failure of every method below
        planning = None
    segmented = None
    if planning is not None:
        started = time.perf_counter()
        result = run_pipeline(planning, until="handle")
        runner.pipeline_times[f"{item.kind}:{item.name}"] = time.perf_counter() - started
        planning = result.mesh if result.mesh is not None else planning  # outward-oriented
        if result.status.success:
            segmented = result.segmented
    true = trimesh.Trimesh(item.true_mesh.vertices, item.true_mesh.faces, process=False)

    def nearest(points: np.ndarray) -> np.ndarray:
        return np.asarray(true.nearest.on_surface(points)[2], dtype=np.int64)

    rows = {}
    for hand_name in hands:
        hand = load_hand(hand_name)
        row: dict = {"pipeline": "OK" if segmented is not None else "failed before the handle"}
        expected = ["ours", "ik_only", "whole"]
        if item.kind == "mesh":
            expected += ["ours_validate", "dexnet"] if hand.spec.parallel_jaw else ["ours_validate"]
        reason = "cloud_to_mesh failed" if planning is None else "pipeline failed"
        try:
            runner.compile(item, hand_name)
            _run_methods(runner, row, item, hand, segmented, planning, nearest)
        except Exception as error:  # one broken object must not end a 40-minute run
            reason = f"error: {_failed(error)['status']}"
        for key in expected:
            row.setdefault(key, {"status": reason, "held": False, "on_handle": False})
        row.setdefault("ours_validate", None)
        rows[hand_name] = row
    item.rows = rows


def _run_methods(runner: _Runner, row: dict, item: Input, hand, segmented, planning, nearest) -> None:
    from bench.physics_baselines import dexnet_jaw_grasp, ik_only_grasp, whole_object
    from gbc_grasp.hand_planner import plan_hand_grasps
    from gbc_grasp.params import GraspParams

    params = GraspParams(hand=hand.name, time_budget=HAND_BUDGET, seed=0)
    if segmented is not None:
        runner.ours(row, item, segmented, hand.name, nearest)
        runner.method(row, "ik_only", lambda: ik_only_grasp(hand, segmented, params), item, nearest)
    if planning is not None:
        whole = whole_object(planning)
        runner.method(row, "whole", lambda: plan_hand_grasps(whole, params).grasps[0], item, nearest)
        if hand.spec.parallel_jaw and item.kind == "mesh":  # clouds: left out for time
            runner.method(row, "dexnet", lambda: dexnet_jaw_grasp(hand, planning, params, HAND_BUDGET),
                          item, nearest)


def _share(values: list[bool]) -> float:
    return 100.0 * sum(values) / len(values) if values else float("nan")


def _cells(items: list[Input], hand: str, key: str) -> tuple[int, float, float]:
    entries = [i.rows[hand][key] for i in items if hand in i.rows and i.rows[hand].get(key) is not None]
    return (len(entries), _share([bool(e.get("held")) for e in entries]),
            _share([bool(e.get("held")) and bool(e.get("on_handle")) for e in entries]))


def _plot(report, hands: list[str], items: list[Input], parallel: dict[str, bool]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meshes = [i for i in items if i.kind == "mesh"]
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    width = 0.8 / len(METHODS)
    colours = ["#1f77b4", "#17becf", "#ff7f0e", "#2ca02c", "#d62728"]
    for panel, (axis, title) in enumerate(zip(axes, ("holds", "holds and on the handle"), strict=True)):
        for index, key in enumerate(METHODS):
            values = []
            for hand in hands:
                if key == "dexnet" and not parallel[hand]:
                    values.append(np.nan)
                    continue
                values.append(_cells(meshes, hand, key)[1 + panel])
            axis.bar(np.arange(len(hands)) + (index - (len(METHODS) - 1) / 2) * width, values, width,
                     label=METHODS[key], color=colours[index])
        if panel == 0:
            for position, hand in enumerate(hands):
                axis.hlines(TARGETS[parallel[hand]], position - 0.4, position + 0.4, colors="k",
                            linestyles="dashed", label="target" if position == 0 else None)
        axis.set_xticks(np.arange(len(hands)), hands)
        axis.set_title(f"best grasp {title} (mesh inputs)")
        axis.set_ylim(0, 100)
        axis.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("share of objects (%)")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    figure.tight_layout(rect=(0, 0.12, 1, 1))
    figure.savefig(report.plot_path("holds"), dpi=110)
    plt.close(figure)


def _median(values) -> float:
    values = [v for v in values if np.isfinite(v)]
    return statistics.median(values) if values else float("nan")


def run(report) -> None:
    from bench.physics_baselines import PAIRS
    from gbc_hands import hand_names, load_hand

    hands = [h for h in hand_names() if not report.quick or h in QUICK_HANDS]
    parallel = {h: load_hand(h).spec.parallel_jaw for h in hands}
    cache = tempfile.TemporaryDirectory(prefix="gbc-bench-physics-")
    previous = os.environ.get("GBC_CACHE")
    os.environ["GBC_CACHE"] = cache.name  # every decomposition is timed from scratch
    started = time.perf_counter()
    try:
        runner = _Runner(report)
        items = _inputs(report, report.quick)
        for index, item in enumerate(items):
            _run_input(runner, item, hands)
            elapsed = time.perf_counter() - started
            left = elapsed / (index + 1) * (len(items) - index - 1)
            report.progress(f"{index + 1}/{len(items)} {item.kind} {item.name}: "
                            f"{elapsed:.0f} s, about {left:.0f} s left")
    finally:
        if previous is None:
            os.environ.pop("GBC_CACHE", None)
        else:
            os.environ["GBC_CACHE"] = previous
        cache.cleanup()
    simulated = [i for i in items if "status" not in i.rows]
    left_out = sorted({i.name for i in items if "status" in i.rows})
    meshes = [i for i in simulated if i.kind == "mesh"]
    clouds = [i for i in simulated if i.kind == "cloud"]
    groups = {g: len({i.name for i in meshes if i.group == g}) for g in ("library", "objects", "psb")}
    table = []
    for hand in hands:
        ours_handle = _cells(meshes, hand, "ours")[2]
        for key, label in METHODS.items():
            if key == "dexnet" and not parallel[hand]:
                continue
            count, held, handle = _cells(meshes, hand, key)
            cloud_count, cloud_held, cloud_handle = _cells(clouds, hand, key)
            target, ahead = "", ""
            if key == "ours":
                goal = TARGETS[parallel[hand]]
                target = f">= {goal} %: {'met' if held >= goal else 'not met'}"
                beaten = [ours_handle > _cells(meshes, hand, b)[2]
                          for b in BASELINES if b != "dexnet" or parallel[hand]]
                ahead = "yes" if all(beaten) else "no"
            cloud = f"{cloud_held:.0f} % / {cloud_handle:.0f} % ({cloud_count})" if cloud_count else "-"
            table.append([hand if key == "ours" else "", label, count, f"{held:.0f} %", target,
                          f"{handle:.0f} %", ahead, cloud])
    seeds = ", ".join(map(str, SEEDS[: 1 if report.quick else 2]))
    report.text(
        f"Inputs: {len(meshes)} meshes ({groups['library']} procedural at seeds {seeds}, "
        f"{groups['objects']} real labelled, {groups['psb']} Princeton) and {len(clouds)} point clouds "
        f"({CLOUD_POINTS} surface points with true normals, seed {CLOUD_SEED}, no noise, of the library "
        f"at seed 0 and the real meshes, rebuilt by cloud_to_mesh; clouds of seed 1 and of the "
        f"Princeton meshes are left out for time). "
        + (f"Left out, the simulator cannot take them (open surfaces): {', '.join(left_out)}. "
           if left_out else "")
        + "The pipeline segments each input once (to the handle choice); every hand and method starts "
        "from that result. Each method's best grasp is simulated once on the true object (a cloud's: "
        "the mesh it was sampled from) with the default SimulationParams, seed 0, the protocol of the "
        "[physics check](docs/physics.md) (approach, close and squeeze within the hand's force cap, lift "
        "and shake, six gravity directions; held when the object moved less than 2 cm and 15 degrees "
        "in the hand in every test). \"On the handle\": every contact on a ground-truth handle face "
        f"(clouds: the labelled mesh's face nearest the contact). Searches (ours, (a), the "
        f"point-contact planner of (c), the placements of (b) after ranking {PAIRS} random pairs) get "
        f"{HAND_BUDGET} s per object and hand, seed 0; a failed search counts as not held. (b): "
        "parallel jaws, mesh inputs only (for time). (c): for the multi-finger hands the point-contact "
        "grasp with one contact per finger, the palm facing the contact centroid along the mean inward "
        "normal, each finger's IK from the open posture; for the parallel jaws (the point-contact "
        "planner needs three contacts or more) the handle's antipodal pair of best epsilon, the jaw "
        "approaching toward the object's centroid; no collision check either way. Ours + validate "
        f"uses the simulator to choose: the list re-ranked by validate_grasps within {VALIDATE_BUDGET} s "
        "of trials (mesh inputs only: a rebuilt surface is in general not closed, so it has no mass). "
        "Nothing was tuned on these objects."
    )
    report.table(
        ["hand", "method", "objects (meshes)", "best grasp holds", "target", "holds and on the handle",
         "ours ahead of every baseline", "clouds: holds / and on the handle (objects)"],
        table,
    )
    validated = _median(runner.validate_times)
    slowest = max((v for v in runner.decomposition.values() if np.isfinite(v)), default=float("nan"))
    report.text(
        f"Time per simulated trial: median {_median(runner.trial_times):.2f} s over "
        f"{len(runner.trial_times)} trials; per validated object and hand: median {validated:.2f} s "
        f"({_median(runner.validated_counts):.0f} grasps simulated); convex decomposition (CoACD, "
        f"first time per object, empty cache): median {_median(runner.decomposition.values()):.2f} s, "
        f"max {slowest:.2f} s; "
        f"scene compile per hand and object (after the decomposition): median "
        f"{_median(runner.scene_times):.3f} s; cloud_to_mesh: median {_median(runner.cloud_times):.2f} s."
    )
    _plot(report, hands, simulated, parallel)
    summary = {}
    for hand in hands:
        summary[hand] = {}
        for key in METHODS:
            count, held, handle = _cells(meshes, hand, key)
            cloud_count, cloud_held, cloud_handle = _cells(clouds, hand, key)
            summary[hand][key] = {"objects": count, "holds_pct": held, "holds_on_handle_pct": handle,
                                  "cloud_objects": cloud_count, "cloud_holds_pct": cloud_held,
                                  "cloud_holds_on_handle_pct": cloud_handle}
    report.result("summary", summary)
    report.result("timings", {
        "trial_median_s": _median(runner.trial_times), "trials": len(runner.trial_times),
        "validate_median_s": validated, "decomposition_median_s": _median(runner.decomposition.values()),
        "decomposition_s": runner.decomposition, "scene_median_s": _median(runner.scene_times),
        "cloud_to_mesh_median_s": _median(runner.cloud_times),
        "pipeline_s": runner.pipeline_times,
    })
    report.result("settings", {"hand_budget_s": HAND_BUDGET, "validate_budget_s": VALIDATE_BUDGET,
                               "cloud_points": CLOUD_POINTS, "cloud_seed": CLOUD_SEED,
                               "seeds": list(SEEDS), "hands": hands, "left_out": left_out})
    report.result("rows", [{"object": i.name, "group": i.group, "input": i.kind, **(
        {"status": i.rows["status"]} if "status" in i.rows else {"hands": i.rows})} for i in items])

