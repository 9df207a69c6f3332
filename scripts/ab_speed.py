"""Interleaved speed comparison of two checkouts of this project on the same meshes.

The shared machine's speed drifts by more than 2x within minutes, so two benchmark runs
at different times do not compare. This keeps one worker process per checkout alive and
asks them in turn (the order alternating every round) for one offline pipeline run of
each case, so both see the same drift; it prints the medians and their ratio.

    git worktree add /tmp/old <rev> && ln -s "$PWD/.venv" /tmp/old/.venv
    (cd /tmp/old && source scripts/env.sh --no-install && colcon build --symlink-install)
    GBC_SHARED_OBJECTS=$PWD/../shared/data/objects python scripts/ab_speed.py /tmp/old . --rounds 15

(each checkout looks for the shared meshes beside itself unless $GBC_SHARED_OBJECTS says
where they are; only the cases both checkouts have are timed.)

Cases: the procedural mug at 629, 1,725 and 7,613 vertices with the suite's parameters
(bench_pipeline's), and the shared real meshes with the library defaults (bench_real's);
with --psb also the 27 Princeton meshes of psb-dev beside the shared objects' folder
(../shared/data/psb-dev, or $GBC_SHARED_OBJECTS/../psb-dev; library defaults).
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import subprocess
import sys
from pathlib import Path

WORKER = r"""
import json, sys
from gbc_common.meshio import load_mesh
from gbc_objects import make_object
from gbc_objects.catalog import default_shared_directory
from gbc_tools.pipeline import PipelineConfig, load_config, run_pipeline
from gbc_tools.suite import default_params_file
suite, library = load_config(default_params_file()), PipelineConfig()
cases = {f"mug{s}": (make_object("mug", seed=0, target_vertices=s).mesh, suite) for s in (629, 1725, 7613)}
shared = default_shared_directory()
for name in ("golf_club", "hammer", "metaworld_mug", "pybullet_mug", "thermos"):
    if (shared / f"{name}.ply").is_file():
        cases[name] = (load_mesh(shared / f"{name}.ply"), library)
if "--psb" in sys.argv:
    from bench.psb_meshes import psb_meshes
    cases.update({p.name: (p.mesh, library) for p in psb_meshes()})
for mesh, config in cases.values():
    run_pipeline(mesh, config)  # warm-up: imports, caches
print(json.dumps(sorted(cases)), flush=True)
for line in sys.stdin:
    mesh, config = cases[line.strip()]
    result = run_pipeline(mesh, config)
    print(json.dumps(result.timings if result.status.success else {"failed": result.status.message}),
          flush=True)
"""
STAGES = ("segmentation", "superquadric", "grasp", "total")


def start(checkout: Path, psb: bool = False) -> tuple[subprocess.Popen, list[str]]:
    command = f"source scripts/env.sh >/dev/null 2>&1 && exec python -c {shlex.quote(WORKER)}"
    if psb:
        command += " --psb"
    process = subprocess.Popen(["bash", "-c", command], cwd=checkout, stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
    return process, json.loads(process.stdout.readline())


def ask(process: subprocess.Popen, case: str) -> dict[str, float]:
    process.stdin.write(case + "\n")
    process.stdin.flush()
    timings = json.loads(process.stdout.readline())
    if "failed" in timings:  # a failed run is no time to compare
        raise SystemExit(f"{case}: the pipeline failed in a worker: {timings['failed']}")
    return timings


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("baseline", type=Path, help="checkout to compare against (built)")
    parser.add_argument("candidate", type=Path, help="checkout being measured (built)")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--psb", action="store_true",
                        help="also the Princeton meshes of psb-dev beside the shared objects")
    args = parser.parse_args(argv)
    (baseline, baseline_cases) = start(args.baseline, args.psb)
    (candidate, candidate_cases) = start(args.candidate, args.psb)
    cases = [case for case in baseline_cases if case in candidate_cases]
    if args.psb and not any(case[:1].isupper() for case in cases):
        print("--psb: no Princeton meshes found (psb-dev beside the shared objects' folder, "
              "$GBC_SHARED_OBJECTS/../psb-dev)", file=sys.stderr)
    skipped = sorted(set(baseline_cases) ^ set(candidate_cases))
    if skipped:
        print(f"only one checkout has {skipped} (the shared meshes? set GBC_SHARED_OBJECTS): skipped",
              file=sys.stderr)
    times = {case: {"baseline": [], "candidate": []} for case in cases}
    for round_index in range(args.rounds):
        order = [("baseline", baseline), ("candidate", candidate)]
        for case in cases:
            for name, process in order if round_index % 2 == 0 else order[::-1]:
                times[case][name].append(ask(process, case))
        print(f"round {round_index + 1}/{args.rounds}", file=sys.stderr, flush=True)
    print("| case | " + " | ".join(f"{s} baseline / candidate (ms)" for s in STAGES) + " | total ratio |")
    print("|---|" + "---|" * (len(STAGES) + 1))
    for case in cases:
        medians = {name: {s: 1e3 * statistics.median(t[s] for t in runs) for s in STAGES}
                   for name, runs in times[case].items()}
        cells = [f"{medians['baseline'][s]:.1f} / {medians['candidate'][s]:.1f}" for s in STAGES]
        ratio = medians["baseline"]["total"] / medians["candidate"]["total"]
        print(f"| {case} | " + " | ".join(cells) + f" | {ratio:.2f}x |")
    for process in (baseline, candidate):
        process.stdin.close()
        process.wait()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
