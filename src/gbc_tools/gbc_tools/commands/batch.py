"""`gbc batch INPUT --out DIR`: plan (and with --simulate validate) grasps for every object
of a folder or manifest on Ray, into a resumable Parquet table; `gbc batch summary DIR`
prints per-hand rates and writes DIR/summary.png."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from gbc_common.errors import ErrorCode, GbcError


def register(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "batch", help="plan grasps for a folder or manifest of meshes on Ray (or: batch summary DIR)"
    )
    parser.add_argument("input", metavar="INPUT", help="folder of meshes, .csv or .jsonl manifest; "
                        "or the word `summary`")
    parser.add_argument("directory", nargs="?", metavar="DIR", help="(summary) the batch's --out")
    parser.add_argument("--out", type=Path, help="results folder (created; a re-run resumes it)")
    parser.add_argument("--hands", nargs="+", default=["none"], metavar="NAME",
                        help="hands of `gbc hands` to plan for (default: none, point contacts)")
    parser.add_argument("--simulate", action="store_true", help="validate each hand's grasps in MuJoCo")
    parser.add_argument("--validation-budget", type=float, default=2.0, metavar="S",
                        help="seconds of simulated trials per object and hand (default 2)")
    parser.add_argument("--time-budget", type=float, default=2.0, metavar="S",
                        help="seconds of grasp search per object and hand (default 2)")
    parser.add_argument("--fingers", type=int, default=4, help="point contacts for hand none (default 4)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.add_argument("--address", help="join this Ray cluster (HOST:PORT of its head, ray://HOST:PORT "
                        "or auto); default: start a local Ray")
    parser.add_argument("--workers", type=int, help="local Ray's worker processes (default: the cores)")
    parser.add_argument("--retries", type=int, default=3, help="retries of a task lost with its worker")
    parser.add_argument("--task-time-limit", type=float, default=600.0, metavar="S",
                        help="an object's task past this is cancelled and recorded TIMEOUT")
    parser.add_argument("--task-memory", type=float, metavar="MIB",
                        help="memory an object's task may allocate (Ray also reserves it when scheduling); "
                        "an object needing more is recorded INVALID_INPUT")
    parser.add_argument("--json", action="store_true",
                        help="also write DIR/objects/<object_id>/<hand>.json for every row")
    parser.add_argument("--sequential", action="store_true",
                        help="a plain loop in this process instead of Ray (for comparison)")
    parser.set_defaults(func=run, keyboard_interrupt=True)
    return parser


def run(args: argparse.Namespace) -> int:
    if args.input == "summary":
        return summary(args)
    from gbc_grasp.params import check_hand
    from gbc_tools.batch.manifest import read_items
    from gbc_tools.batch.runner import run_batch, run_sequential
    from gbc_tools.batch.task import BatchSettings

    if args.out is None:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "--out DIR is needed: where the results table goes")
    for hand in args.hands:
        check_hand(hand)
    items = read_items(args.input)
    settings = BatchSettings(tuple(args.hands), args.simulate, args.validation_budget, args.seed,
                             args.time_budget, args.fingers)
    if args.task_memory is not None and args.task_memory <= 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER,
                       f"--task-memory must be a positive number of MiB, got {args.task_memory:g}")
    if args.sequential:
        done = run_sequential(items, settings, args.out, progress=_progress, task_memory_mib=args.task_memory)
    else:
        done = run_batch(items, settings, args.out, args.address, args.workers, args.retries,
                         args.task_time_limit, args.task_memory, progress=_progress)
    if args.json:
        from gbc_tools.batch.results import ResultsTable

        written = ResultsTable(args.out).write_object_json()
        print(f"[gbc batch] wrote {written} JSON files under {args.out / 'objects'}", file=sys.stderr)
    print(f"[gbc batch] {done.planned} objects planned in {done.seconds:.1f} s "
          f"({done.objects_per_second:.2f} objects/s), {done.skipped} already in {args.out}, "
          f"{done.failed_rows} rows without a grasp", file=sys.stderr)
    return 0


def summary(args: argparse.Namespace) -> int:
    from gbc_tools.batch.summary import hand_rates, write_plot

    if not args.directory:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "usage: gbc batch summary DIR")
    rates = hand_rates(args.directory)
    png = write_plot(rates, Path(args.directory) / "summary.png")
    for rate in rates:
        held = "" if rate["held_rate"] is None else f", held {100 * rate['held_rate']:.1f} %"
        failures = ", ".join(f"{k} {v}" for k, v in sorted(rate["failures"].items()))
        failed = f" (failed: {failures})" if failures else ""
        print(f"{rate['hand']}: {rate['objects']} objects, grasp {100 * rate['success_rate']:.1f} %{held}, "
              f"median {rate['median_seconds']:.2f} s per object{failed}")
    print(f"[gbc batch] wrote {png}", file=sys.stderr)
    return 0


_last = [0.0]


def _progress(done: int, total: int, seconds: float) -> None:
    now = time.monotonic()
    if done < total and now - _last[0] < 0.5:
        return
    _last[0] = now
    rate = done / seconds if seconds > 0 else 0.0
    eta = (total - done) / rate if rate > 0 else float("nan")
    width = 30
    bar = "#" * int(width * done / max(total, 1))
    print(f"\r[gbc batch] [{bar:<{width}}] {done}/{total} objects, {rate:.2f} objects/s, ETA {eta:.0f} s",
          end="\n" if done == total else "", file=sys.stderr, flush=True)
