"""Print (or --write into docs/parameters.md) the parameter tables of every stage, from the
StageParams dataclasses: the same declaration the nodes turn into ROS parameters."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- parameters -->", "<!-- /parameters -->"


def render() -> str:
    from gbc_ros.node_params import NodeParams
    from gbc_tools.batch.lookup import BatchLookupParams
    from gbc_tools.loss_tracker import WatchdogParams
    from gbc_tools.pipeline import stage_params_types

    lines = []
    tables = {**stage_params_types(), "node": NodeParams, "batch": BatchLookupParams,
              "watchdog": WatchdogParams}
    for namespace, params in tables.items():
        module, name = params.__module__.split(".")[0], params.__name__
        lines += [
            f"**{namespace}.*** (`{module}.{name}`)",
            "",
            "| parameter | default | range | meaning |",
            "|---|---|---|---|",
        ]
        for row in params.describe():
            if row.get("choices"):
                valid = " / ".join(row["choices"])
            elif row["low"] is None and row["high"] is None:
                valid = ""
            else:
                valid = f"[{row['low']}, {row['high']}]"
            description = row["description"].replace("|", "\\|")
            lines.append(f"| `{namespace}.{row['name']}` | `{row['default']!r}` | {valid} | {description} |")
        lines.append("")
    return "\n".join(lines).strip() + "\n"


def main() -> int:
    sys.path.insert(0, str(ROOT / "scripts"))
    from msg_table import print_or_write

    return print_or_write(render(), BEGIN, END, ROOT / "docs" / "parameters.md")


if __name__ == "__main__":
    raise SystemExit(main())
