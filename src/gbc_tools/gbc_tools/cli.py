"""The `gbc` command line: offline subcommands on mesh files, plus the ROS suite.

Each subcommand lives in `gbc_tools.commands.<name>` and exposes
`register(subparsers) -> argparse.ArgumentParser` whose parser sets `func(args) -> int`.
Shared options (`--json`, `--units`) come from `gbc_tools.commands.common`.

Ctrl-C exits 130 without a traceback at any moment. While the (seconds of) imports and
argument parsing run, SIGINT ends the process at once: a KeyboardInterrupt raised there
can unwind through an extension module's initialisation, which pybind11 turns into an
abort. The offline commands keep that (they hold nothing to clean up, and libraries such
as trimesh swallow a KeyboardInterrupt raised in their lazy imports); a command that
declares `keyboard_interrupt` (`gbc bag`, whose record closes its bag) gets the usual
KeyboardInterrupt. So nothing is imported at module level beyond what the handlers need.
"""

from __future__ import annotations

import os
import signal
import sys
from typing import TYPE_CHECKING, NoReturn

if TYPE_CHECKING:
    import argparse
    from collections.abc import Callable

# Order is the order of `gbc --help`; a module missing here is a stage not built yet.
COMMAND_MODULES = (
    "objects", "segment", "fit", "handle", "grasp", "hands", "simulate", "train_handle", "suite", "call",
    "bag", "batch", "view",
)
INTERRUPTED = 130  # what a shell reports for a command ended by SIGINT


def build_parser() -> argparse.ArgumentParser:
    import argparse
    import importlib

    parser = argparse.ArgumentParser(
        prog="gbc",
        description="Grasping By Components: segment a mesh, fit superquadrics, pick the "
        "handle, plan a force-closure grasp.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"gbc_tools.commands.{name}")
        except ModuleNotFoundError as error:
            if error.name != f"gbc_tools.commands.{name}":
                raise
            continue
        module.register(subparsers)
    return parser


def _run(argv: list[str] | None, parsed: Callable[[], object] = lambda: None) -> int:
    from gbc_common.errors import GbcError

    args = build_parser().parse_args(argv)
    if getattr(args, "keyboard_interrupt", False):
        parsed()
    try:
        return int(args.func(args) or 0)
    except GbcError as error:
        from gbc_tools.commands.common import exit_code_of

        print(f"gbc {args.command}: error [{error.code.name}]: {error}", file=sys.stderr)
        return exit_code_of(error.code)


def main(argv: list[str] | None = None) -> int:
    """Run one `gbc` command in this process; 130 when interrupted by Ctrl-C."""
    try:
        return _run(argv)
    except KeyboardInterrupt:
        return INTERRUPTED


def _finish(code: int) -> NoReturn:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not disturb the exit
    if code != INTERRUPTED:
        sys.exit(code)
    # An interrupt inside an extension's nested evaluation leaves CPython set to end the
    # process with SIGINT instead of 130 at exit; half-imported libraries need no clean-up.
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def _exit_at_once(signum: int, frame: object) -> None:
    _finish(INTERRUPTED)


def _interruptible() -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def exit_with(run: Callable[[], int]) -> NoReturn:
    """Exit with what `run()` returns, or quietly with 130 on Ctrl-C. Until `run` calls
    `_interruptible()` (once parsed), SIGINT exits at once."""
    signal.signal(signal.SIGINT, _exit_at_once)
    try:
        code = run()
    except KeyboardInterrupt:
        code = INTERRUPTED
    _finish(code)


def console_main() -> NoReturn:
    """Entry point of the `gbc` script and `python -m gbc_tools.cli`."""
    exit_with(lambda: _run(None, parsed=_interruptible))


def _suite() -> int:
    from gbc_tools import suite

    return suite.main()  # run_suite installs its own stop handlers


def suite_console_main() -> NoReturn:
    """Entry point of the `suite` script and `python -m gbc_tools.suite`: the suite alone,
    without building the whole `gbc` parser (whose subcommands import the stage libraries)."""
    exit_with(_suite)


if __name__ == "__main__":
    console_main()
