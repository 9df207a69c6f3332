"""`gbc batch summary DIR`: per-hand success rates of a results table, and a plot."""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

from gbc_common.errors import ErrorCode, GbcError
from gbc_tools.batch.results import ResultsTable


def hand_rates(directory: str | Path) -> list[dict[str, Any]]:
    """Per hand: objects, share with a grasp, share held in simulation (None: not
    simulated), median seconds per object, and the failure codes counted."""
    table = ResultsTable(directory).read()
    if table.num_rows == 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{directory}: no batch results there")
    columns = ["object_id", "content_hash", "params_key", "hand", "success", "held", "object_seconds", "code"]
    newest = {}  # rows are in the order they were written: the newest per key wins
    for row in table.select(columns).to_pylist():
        newest[(row["object_id"], row["content_hash"], row["params_key"], row["hand"])] = row
    rows = list(newest.values())
    out = []
    for hand in sorted({r["hand"] for r in rows}):
        mine = [r for r in rows if r["hand"] == hand]
        simulated = [r["held"] for r in mine if r["held"] is not None]
        codes: dict[str, int] = {}
        for r in mine:
            if not r["success"]:
                codes[r["code"]] = codes.get(r["code"], 0) + 1
        out.append({
            "hand": hand,
            "objects": len(mine),
            "success_rate": sum(r["success"] for r in mine) / len(mine),
            "held_rate": sum(simulated) / len(mine) if simulated else None,
            "median_seconds": statistics.median(r["object_seconds"] for r in mine),
            "failures": codes,
        })
    return out


def write_plot(rates: list[dict[str, Any]], path: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6, 3.5))
    names = [r["hand"] for r in rates]
    positions = range(len(names))
    axes.bar([p - 0.2 for p in positions], [100 * r["success_rate"] for r in rates], 0.4, label="grasp found")
    axes.bar([p + 0.2 for p in positions], [100 * (r["held_rate"] or 0.0) for r in rates], 0.4,
             label="held in simulation")
    axes.set_xticks(list(positions), names)
    axes.set_ylabel("% of objects")
    axes.set_ylim(0, 100)
    axes.legend()
    axes.set_title(f"batch: {rates[0]['objects'] if rates else 0} objects per hand")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return Path(path)
