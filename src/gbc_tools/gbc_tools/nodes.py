"""Run a GBC node by name, each in its own process: `python -m gbc_tools.nodes NAME
[--ros-args ...]`, or its console script `<name>_node` (`ros2 run gbc_tools NAME_node`).

The stop handlers go in before the node's heavy imports, so a stop during start-up
stays clean.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from gbc_common.shutdown import install_stop_handlers
from gbc_tools.node_table import EXECUTABLE_SUFFIX, NODES


def entry_point(name: str):
    try:
        module, function = NODES[name].entry.split(":")
    except KeyError:
        raise SystemExit(f"unknown node {name!r}; known: {', '.join(NODES)}") from None
    return getattr(importlib.import_module(module), function)


def main(argv: list[str] | None = None) -> None:
    install_stop_handlers()
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        raise SystemExit(
            f"usage: python -m gbc_tools.nodes NAME [--ros-args ...]; NAME in {', '.join(NODES)}"
        )
    entry_point(argv[0])(argv)  # rclpy.init skips argv[0], as for a program name


def console_main() -> None:
    """Every node's console script: the node is the script's name less `_node`."""
    script = Path(sys.argv[0]).name
    name = script[: -len(EXECUTABLE_SUFFIX)] if script.endswith(EXECUTABLE_SUFFIX) else script
    main([name, *sys.argv[1:]])


if __name__ == "__main__":
    main()
