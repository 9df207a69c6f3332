"""The `gbc` command line: offline subcommands on mesh files, plus the ROS suite.

Each subcommand lives in `gbc_bringup.commands.<name>` and exposes
`register(subparsers) -> argparse.ArgumentParser` whose parser sets `func(args) -> int`.
Shared options (`--json`, `--units`) come from `gbc_bringup.commands.common`.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from gbc_common.errors import GbcError

# Order is the order of `gbc --help`; a module missing here is a stage not built yet.
COMMAND_MODULES = ("objects", "segment", "fit", "handle", "grasp", "train_handle", "suite", "call", "bag")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gbc",
        description="Grasping By Components: segment a mesh, fit superquadrics, pick the "
        "handle, plan a force-closure grasp.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"gbc_bringup.commands.{name}")
        except ModuleNotFoundError as error:
            if error.name != f"gbc_bringup.commands.{name}":
                raise
            continue
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except GbcError as error:
        print(f"gbc {args.command}: error [{error.code.name}]: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
