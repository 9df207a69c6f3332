"""Force-closure grasp synthesis: the paper's sufficient condition against random sampling.

On the ground-truth handle part of every object (procedural library + real shared
meshes), for 3/4/5 fingers and mu 0.3/0.5/1.0 with 8 cone edges, all three methods draw
from the same contact candidates:
(a) the paper's algorithm (gbc_grasp.search_grasps: quality-gated n-1 finger bases,
    vectorised nth-finger test with the robust certificate, a floating-point proof of
    force closure; the reported grasps are re-checked with the exact LP and qhull);
(b) random n-contact grasps + the qhull test; (c) the same + the LP test.
Time to first: the median of FIRST_REPEATS runs per case for every method (the machine is
shared; a preempted run would otherwise dominate the sub-millisecond times of (a)).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
for package in ("gbc_common", "gbc_grasp"):
    sys.path.insert(0, str(ROOT / "src" / package))

from gbc_common.errors import GbcError  # noqa: E402
from gbc_common.meshio import LabelledMesh  # noqa: E402
from gbc_grasp.baseline import random_search  # noqa: E402
from gbc_grasp.closure import ferrari_canny_epsilon, lp_force_closure  # noqa: E402
from gbc_grasp.params import GraspParams  # noqa: E402
from gbc_grasp.planner import (  # noqa: E402
    COLLECT_SHARE,
    SCREEN_SHARE,
    check_graspable,
    search_grasps,
)
from gbc_grasp.sampler import sample_candidates  # noqa: E402

TITLE = "Grasp synthesis (gbc_grasp): sufficient condition vs random sampling"
FINGERS = (3, 4, 5)
FRICTION = (0.3, 0.5, 1.0)
EDGES = 8
CANDIDATES = 2000
FIRST_REPEATS = 3


def _objects(quick: bool) -> list[LabelledMesh]:
    objects: list[LabelledMesh] = []
    try:
        from gbc_objects import library, shared_objects

        objects = list(library(0))
        try:
            objects += list(shared_objects())
        except GbcError:
            pass
    except ImportError:
        import glob

        from gbc_common.meshio import load_labelled

        objects = [
            load_labelled(p) for p in sorted(glob.glob(str(ROOT.parent / "shared/data/objects/*.npz")))
        ]
    return objects[::4] if quick else objects


def _handle_faces(labelled: LabelledMesh) -> np.ndarray:
    """Faces of the (first) ground-truth handle part: what plan_grasp gets from handle_part."""
    return np.flatnonzero(labelled.face_part == labelled.handle_labels[0])


def _median(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return statistics.median(finite) if finite else float("nan")


def run(report) -> None:
    quick = report.quick
    first_cap = 0.5 if quick else 1.0
    budget = 0.1 if quick else 0.15
    first_seeds = (0,) if quick else (0, 1)
    budget_seeds = (0,) if quick else (0, 1)
    objects = _objects(quick)
    base = GraspParams(cone_edges=EDGES, candidate_count=CANDIDATES)
    # Warm up numpy/scipy/qhull so the first measurement is not an import.
    warm = sample_candidates(objects[0].mesh, _handle_faces(objects[0]), 200, 0.5, EDGES, 0)
    lp_force_closure(warm.wrenches[:4].reshape(-1, 6))
    ferrari_canny_epsilon(warm.wrenches[:4].reshape(-1, 6))
    search_grasps(warm, base.replace(time_budget=0.05))

    rows: list[dict] = []
    skipped: list[str] = []
    started = time.perf_counter()
    for number, labelled in enumerate(objects, 1):
        name = labelled.mesh.object_id
        faces = _handle_faces(labelled)
        report.progress(
            f"{number}/{len(objects)} {name} ({faces.size} handle faces), "
            f"{time.perf_counter() - started:.0f} s"
        )
        for mu in FRICTION:
            for fingers in FINGERS:
                params = base.replace(fingers=fingers, friction_coefficient=mu)
                for seed in first_seeds:
                    candidates = sample_candidates(labelled.mesh, faces, CANDIDATES, mu, EDGES, seed)
                    try:
                        check_graspable(candidates, params)
                    except GbcError as error:
                        skipped.append(f"{name} n={fingers} mu={mu}: {error}")
                        break
                    row = {"object": name, "fingers": fingers, "mu": mu, "seed": seed}
                    firsts, verified, failures = [], [], 0
                    for _ in range(FIRST_REPEATS):
                        fast = search_grasps(
                            candidates, params.replace(seed=seed, time_budget=first_cap), rank=False
                        )
                        firsts.append(fast.time_to_first if fast.first else first_cap)
                        verified.append(
                            fast.time_to_first_verified if fast.best else first_cap
                        )
                        failures += fast.verification_failures
                    row["a_first"] = statistics.median(firsts)
                    row["a_first_verified"] = statistics.median(verified)
                    row["a_found"] = fast.first is not None
                    row["a_failures"] = failures
                    for method in ("hull", "lp"):
                        key = "b" if method == "hull" else "c"
                        firsts = []
                        for _ in range(FIRST_REPEATS):
                            slow = random_search(
                                candidates,
                                fingers,
                                method,
                                first_cap,
                                seed,
                                params.min_contact_distance,
                                rank=False,
                            )
                            firsts.append(slow.time_to_first if slow.first else first_cap)
                        row[f"{key}_first"] = statistics.median(firsts)
                        row[f"{key}_found"] = slow.first is not None
                        row[f"{key}_rate"] = slow.nth_finger_tests / max(slow.elapsed, 1e-9)
                    if seed in budget_seeds:
                        ranked = search_grasps(
                            candidates, params.replace(seed=seed, time_budget=budget, grasps_to_rank=10**6)
                        )
                        row["a_epsilon"] = ranked.best.epsilon if ranked.best else 0.0
                        row["a_grasps"] = len(ranked.grasps)
                        row["a_screened"] = ranked.screened
                        row["a_failures"] += ranked.verification_failures
                        row["a_tests"] = ranked.nth_finger_tests
                        row["a_test_seconds"] = ranked.test_seconds
                        for method in ("hull", "lp"):
                            slow = random_search(
                                candidates, fingers, method, budget, seed, params.min_contact_distance
                            )
                            key = "b" if method == "hull" else "c"
                            row[f"{key}_epsilon"] = slow.best.epsilon if slow.best else 0.0
                            row[f"{key}_grasps"] = len(slow.grasps)
                    rows.append(row)
    _write(report, rows, skipped, objects, first_cap, budget, first_seeds, budget_seeds)
    _threshold_ablation(report, objects[::3], budget_seeds, first_cap, budget)


def _threshold_ablation(report, objects, seeds, first_cap, budget) -> None:
    """Effect of the eq. 7 threshold on (a): 4 fingers, mu 0.5."""
    rows, results = [], {}
    for threshold in (0.0, 1e-4, 1e-3, 4e-3):
        firsts, epsilons, accepted = [], [], []
        for labelled in objects:
            faces = _handle_faces(labelled)
            for seed in seeds:
                candidates = sample_candidates(labelled.mesh, faces, CANDIDATES, 0.5, EDGES, seed)
                params = GraspParams(fingers=4, friction_coefficient=0.5, threshold=threshold, seed=seed)
                fast = search_grasps(candidates, params.replace(time_budget=first_cap), rank=False)
                firsts.append(fast.time_to_first_certified if fast.first else first_cap)
                ranked = search_grasps(candidates, params.replace(time_budget=budget, grasps_to_rank=10**6))
                epsilons.append(ranked.best.epsilon if ranked.best else 0.0)
                accepted.append(ranked.placements_accepted / max(ranked.placements_tried, 1))
        rows.append([threshold, 1e3 * _median(firsts), _median(epsilons), _median(accepted)])
        results[str(threshold)] = {"first_certified_s": _median(firsts), "epsilon": _median(epsilons)}
    report.table(
        ["threshold", "a cert. first ms", "best eps", "placements accepted"],
        rows,
        caption=f"Threshold ablation for (a): n 4, mu 0.5, {len(objects)} objects, seeds {list(seeds)}",
    )
    report.result("threshold_ablation", results)


def _write(report, rows, skipped, objects, first_cap, budget, first_seeds, budget_seeds):
    report.text(
        f"{len({r['object'] for r in rows})} objects' ground-truth handle parts "
        f"({len(objects)} objects: the procedural library at seed 0 and the real shared "
        f"meshes), {CANDIDATES} area-weighted candidates per (object, mu, seed) shared by "
        f"all methods, {EDGES} cone edges, default GraspParams (threshold "
        f"{GraspParams().threshold}, nmax {GraspParams().nmax}, "
        f"{GraspParams().bases_per_placement} bases per placement, contacts >= "
        f"{GraspParams().min_contact_distance} m apart). **Time to first**: seconds to the "
        f"first force-closure grasp, capped at {first_cap} s (a miss counts as the cap), "
        f"seeds {list(first_seeds)}, median of {FIRST_REPEATS} runs per case for every "
        f"method; for (a) it is the time to the first grasp whose robust certificate holds "
        f"(a floating-point proof of force closure, see gbc_grasp.sufficient), 'a + LP' adds "
        f"the exact LP check of that grasp, which plan_grasp runs on what it reports. "
        f"**Epsilon**: Ferrari-Canny L1 of the best grasp found within {budget} s (0 if none), "
        f"seeds {list(budget_seeds)}; (a) collects certified grasps for "
        f"{COLLECT_SHARE:.0%} of the budget, screens them by the epsilon of the inscribed "
        f"4-edge cone until {SCREEN_SHARE:.0%}, refines the "
        f"{GraspParams().grasps_to_refine} best with the exact epsilon; (b) and (c) rank "
        f"every grasp they find by its exact epsilon; every method pays for its own qhull "
        f"calls within the budget. Speed-up b/a = median(b) / median(a). Machine: 2 shared "
        f"cores, noisy."
    )
    table, summary = [], {}
    for fingers in FINGERS:
        for mu in FRICTION:
            group = [r for r in rows if r["fingers"] == fingers and r["mu"] == mu]
            if not group:
                continue
            med = {
                k: _median([r[k] for r in group if k in r])
                for k in (
                    "a_first",
                    "a_first_verified",
                    "b_first",
                    "c_first",
                    "a_epsilon",
                    "b_epsilon",
                    "c_epsilon",
                )
            }
            misses = {k: sum(not r[f"{k}_found"] for r in group) for k in "abc"}
            key = f"n{fingers}_mu{mu}"
            summary[key] = {
                **med,
                "speedup_b_over_a": med["b_first"] / med["a_first"],
                "speedup_c_over_a": med["c_first"] / med["a_first"],
                "epsilon_a_over_b": med["a_epsilon"] / med["b_epsilon"]
                if med["b_epsilon"] > 0
                else float("nan"),
                "misses": misses,
                "cases": len(group),
            }
            table.append(
                [
                    fingers,
                    mu,
                    len(group),
                    1e3 * med["a_first"],
                    1e3 * med["a_first_verified"],
                    1e3 * med["b_first"],
                    1e3 * med["c_first"],
                    summary[key]["speedup_b_over_a"],
                    summary[key]["speedup_c_over_a"],
                    f"{misses['a']}/{misses['b']}/{misses['c']}",
                    med["a_epsilon"],
                    med["b_epsilon"],
                    med["c_epsilon"],
                    summary[key]["epsilon_a_over_b"],
                ]
            )
    report.table(
        [
            "n",
            "mu",
            "cases",
            "a first ms",
            "a + LP ms",
            "b first ms",
            "c first ms",
            "b/a",
            "c/a",
            "misses a/b/c",
            "eps a",
            "eps b",
            "eps c",
            "eps a/b",
        ],
        table,
        caption="Medians per configuration (over objects and seeds)",
    )
    overall = {
        k: _median([r[k] for r in rows if k in r])
        for k in (
            "a_first", "a_first_verified", "b_first", "c_first", "a_epsilon", "b_epsilon",
            "c_epsilon",
        )
    }
    ratio_b = [r["b_first"] / r["a_first"] for r in rows]
    ratio_c = [r["c_first"] / r["a_first"] for r in rows]
    ratio_eps = [r["a_epsilon"] / r["b_epsilon"] for r in rows if "a_epsilon" in r and r["b_epsilon"] > 0]
    failures = sum(r["a_failures"] for r in rows)
    report.table(
        ["quantity", "value"],
        [
            ["cases (object x n x mu x seed)", len(rows)],
            [
                "median time to first, a / b / c (ms)",
                f"{1e3 * overall['a_first']:.3g} / {1e3 * overall['b_first']:.3g} / "
                f"{1e3 * overall['c_first']:.3g}",
            ],
            [
                "speed-up median(b)/median(a), median(c)/median(a)",
                f"{overall['b_first'] / overall['a_first']:.3g}, "
                f"{overall['c_first'] / overall['a_first']:.3g}",
            ],
            ["median of per-case speed-ups b/a, c/a", f"{_median(ratio_b):.3g}, {_median(ratio_c):.3g}"],
            [
                "(a) plus the exact LP check of its first grasp: median (ms), b/(a+LP), "
                "c/(a+LP)",
                f"{1e3 * overall['a_first_verified']:.3g}, "
                f"{overall['b_first'] / overall['a_first_verified']:.3g}, "
                f"{overall['c_first'] / overall['a_first_verified']:.3g}",
            ],
            [
                "median best epsilon a / b / c",
                f"{overall['a_epsilon']:.4g} / {overall['b_epsilon']:.4g} / {overall['c_epsilon']:.4g}",
            ],
            ["median of per-case epsilon ratios a/b", f"{_median(ratio_eps):.3g}"],
            ["certified grasps rejected by an exact test (must be 0)", failures],
        ],
        caption="Overall",
    )
    throughput = []
    for fingers in FINGERS:
        group = [r for r in rows if r["fingers"] == fingers and "a_tests" in r]
        tests = sum(r["a_tests"] for r in group)
        seconds = sum(r["a_test_seconds"] for r in group)
        throughput.append(
            [
                fingers,
                tests / seconds if seconds else float("nan"),
                _median([r["b_rate"] for r in group]),
                _median([r["c_rate"] for r in group]),
            ]
        )
        summary[f"n{fingers}_nth_finger_tests_per_s"] = throughput[-1][1]
    report.table(
        ["n", "a: nth-finger tests / s (each vs all kept bases)", "b: hull tests / s", "c: LP tests / s"],
        throughput,
        caption="Raw throughput",
    )
    objects_table = []
    for name in dict.fromkeys(r["object"] for r in rows):
        group = [r for r in rows if r["object"] == name]
        objects_table.append(
            [
                name,
                len(group),
                1e3 * _median([r["a_first"] for r in group]),
                1e3 * _median([r["b_first"] for r in group]),
                1e3 * _median([r["c_first"] for r in group]),
                _median([r["a_epsilon"] for r in group if "a_epsilon" in r]),
                _median([r["b_epsilon"] for r in group if "b_epsilon" in r]),
            ]
        )
    report.table(
        ["object", "cases", "a first ms", "b first ms", "c first ms", "eps a", "eps b"],
        objects_table,
        caption="Per object (medians over n, mu, seeds)",
    )
    if skipped:
        report.text("Skipped (DEGENERATE_GEOMETRY):\n\n" + "\n".join(f"- {s}" for s in skipped))
    report.result("configurations", summary)
    report.result(
        "overall",
        {
            **overall,
            "cases": len(rows),
            "verification_failures": failures,
            "median_case_speedup_b_over_a": _median(ratio_b),
            "median_case_speedup_c_over_a": _median(ratio_c),
            "median_case_epsilon_a_over_b": _median(ratio_eps),
        },
    )
    _plot(report, rows)


def _plot(report, rows) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    labels = [f"n{f} mu{m}" for f in FINGERS for m in FRICTION]
    x = np.arange(len(labels))
    for offset, (key, name) in zip(
        (-0.25, 0, 0.25),
        (("a", "(a) sufficient condition"), ("b", "(b) random + qhull"), ("c", "(c) random + LP")),
        strict=True,
    ):
        first = [
            _median([1e3 * r[f"{key}_first"] for r in rows if r["fingers"] == f and r["mu"] == m])
            for f in FINGERS
            for m in FRICTION
        ]
        eps = [
            _median(
                [
                    r[f"{key}_epsilon"]
                    for r in rows
                    if r["fingers"] == f and r["mu"] == m and f"{key}_epsilon" in r
                ]
            )
            for f in FINGERS
            for m in FRICTION
        ]
        left.bar(x + offset, first, width=0.25, label=name)
        right.bar(x + offset, eps, width=0.25, label=name)
    left.set_yscale("log")
    left.set_ylabel("median time to first FC grasp (ms)")
    right.set_ylabel("median best epsilon within budget")
    for axis in (left, right):
        axis.set_xticks(x, labels, rotation=60, fontsize=8)
    left.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(report.plot_path("methods"), dpi=110)
    plt.close(figure)
