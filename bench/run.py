"""Run every benchmark and write BENCHMARKS.md, bench/results.json and bench/plots/*.png.

Each `bench/bench_<name>.py` defines `TITLE` and `run(report: Report) -> None`; the runner
imports them in name order. `python bench/run.py --only grasp segmentation` runs a subset
and merges its results into the existing files; `--quick` asks each benchmark for a
smaller run (fewer repeats / objects) for a smoke check.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
ROOT = BENCH_DIR.parent
RESULTS_PATH = BENCH_DIR / "results.json"
MARKDOWN_PATH = ROOT / "BENCHMARKS.md"
PLOTS_DIR = BENCH_DIR / "plots"
if str(ROOT) not in sys.path:  # benchmarks import bench.timing
    sys.path.insert(0, str(ROOT))

from bench.timing import reference_workload_ms  # noqa: E402 (needs ROOT on sys.path)


class Report:
    """What one benchmark writes: markdown blocks, machine-readable results, plots."""

    def __init__(self, name: str, quick: bool) -> None:
        self.name = name
        self.quick = quick
        self.blocks: list[str] = []
        self.results: dict[str, Any] = {}

    def text(self, markdown: str) -> None:
        self.blocks.append(markdown.strip())

    def table(self, headers: list[str], rows: list[list[Any]], caption: str = "") -> None:
        lines = [f"**{caption}**", ""] if caption else []
        lines.append("| " + " | ".join(headers) + " |")
        lines.append("|" + "---|" * len(headers))
        for row in rows:
            lines.append("| " + " | ".join(_cell(value) for value in row) + " |")
        self.blocks.append("\n".join(lines))

    def result(self, key: str, value: Any) -> None:
        self.results[key] = value

    def plot_path(self, stem: str) -> Path:
        """Where to save a figure; it is linked into the markdown."""
        PLOTS_DIR.mkdir(parents=True, exist_ok=True)
        path = PLOTS_DIR / f"{self.name}_{stem}.png"
        self.blocks.append(f"![{stem}](bench/plots/{path.name})")
        return path

    def progress(self, message: str) -> None:
        print(f"[bench {self.name}] {message}", file=sys.stderr, flush=True)


def _cell(value: Any) -> str:
    if isinstance(value, float):
        if value != value:
            return "-"
        magnitude = abs(value)
        if magnitude != 0 and (magnitude < 1e-3 or magnitude >= 1e5):
            return f"{value:.3g}"
        return f"{value:.4g}"
    return str(value)


def discover() -> dict[str, Path]:
    return {p.stem.removeprefix("bench_"): p for p in sorted(BENCH_DIR.glob("bench_*.py"))}


def load(path: Path) -> Any:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def machine(reference_before_ms: float) -> dict[str, Any]:
    return {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "reference_ms": [reference_before_ms, reference_workload_ms()],
    }


def _reference(machine_entry: dict[str, Any]) -> str:
    """The reference workload's time before and after the run (timing.py), where recorded."""
    if "reference_ms" not in machine_entry:
        return ""
    before, after = machine_entry["reference_ms"]
    return f"; machine speed: reference workload {before:.0f} ms before, {after:.0f} ms after"


def write(results: dict[str, Any]) -> None:
    RESULTS_PATH.write_text(json.dumps(results, indent=1, sort_keys=True, default=str) + "\n")
    lines = [
        "# Benchmarks",
        "",
        "Written by `make bench` (`python bench/run.py`); machine-readable figures in "
        "`bench/results.json`. Times are medians of several runs on the machine below; "
        "the machine is shared and noisy.",
        "",
    ]
    for entry in results["benchmarks"].values():
        lines += [
            f"## {entry['title']}",
            "",
            f"_run {entry['machine']['date']}, "
            f"{entry['machine']['cpu_count']} cores, {entry['wall_s']:.0f} s"
            f"{', quick mode' if entry['quick'] else ''}{_reference(entry['machine'])}_",
            "",
        ]
        for block in entry["markdown"]:
            lines += [block, ""]
    MARKDOWN_PATH.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", nargs="*", help="benchmark names to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="smaller runs, for a smoke check")
    args = parser.parse_args(argv)
    available = discover()
    names = args.only or list(available)
    unknown = set(names) - set(available)
    if unknown:
        parser.error(f"unknown benchmarks {sorted(unknown)}; have {sorted(available)}")
    for index, name in enumerate(names, 1):
        print(f"[bench] {index}/{len(names)}: {name}", file=sys.stderr, flush=True)
        module = load(available[name])
        report = Report(name, args.quick)
        reference_before = reference_workload_ms()
        start = time.perf_counter()
        module.run(report)
        entry = {
            "title": module.TITLE,
            "quick": args.quick,
            "wall_s": time.perf_counter() - start,
            "machine": machine(reference_before),
            "results": report.results,
            "markdown": report.blocks,
        }
        # Merge into what is on disk now (another run may have written meanwhile), after
        # each benchmark so a long run leaves partial results.
        results = json.loads(RESULTS_PATH.read_text()) if RESULTS_PATH.exists() else {}
        benchmarks = {k: v for k, v in results.get("benchmarks", {}).items() if k in available}
        benchmarks[name] = entry
        results["benchmarks"] = dict(sorted(benchmarks.items()))
        write(results)
    print(f"[bench] wrote {MARKDOWN_PATH.name} and {RESULTS_PATH.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
