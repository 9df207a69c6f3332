"""Start the whole GBC suite as separate processes, supervise them, stop them cleanly.

`gbc suite` / `ros2 run gbc_bringup suite`: one process per node (the GIL makes heavy
stages in one process serialise), each given the parameter YAML. A node that dies is
restarted (like `respawn=True` in a launch file); Ctrl-C or SIGTERM stops every node
with SIGTERM (then SIGKILL after a grace period) and exits 0.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time
from pathlib import Path

from gbc_bringup.nodes import NODES
from gbc_bringup.processes import start_process, stop_processes


def default_params_file() -> Path:
    """config/gbc.yaml of the installed gbc_bringup share directory."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory("gbc_bringup")) / "config" / "gbc.yaml"
    except PackageNotFoundError:
        return Path(__file__).resolve().parent.parent / "config" / "gbc.yaml"


def node_command(name: str, params_file: Path | None) -> list[str]:
    args = [name, "--ros-args"]
    if params_file is not None:
        args += ["--params-file", str(params_file)]
    return args


class Suite:
    """The set of node processes; `poll()` restarts any that exited."""

    def __init__(self, names: list[str], params_file: Path | None, respawn: bool = True) -> None:
        self.names, self.params_file, self.respawn = names, params_file, respawn
        self.processes: dict[str, subprocess.Popen] = {}
        self.restarts: dict[str, int] = dict.fromkeys(names, 0)

    def start(self) -> None:
        for name in self.names:
            self.processes[name] = start_process("gbc_bringup.nodes", node_command(name, self.params_file))

    def poll(self) -> None:
        for name, process in self.processes.items():
            code = process.poll()
            if code is not None and self.respawn:
                self.restarts[name] += 1
                print(f"[gbc suite] {name} exited with {code}; restarting", file=sys.stderr, flush=True)
                self.processes[name] = start_process(
                    "gbc_bringup.nodes", node_command(name, self.params_file)
                )

    def stop(self) -> dict[str, int]:
        return stop_processes(self.processes)


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(prog="suite", description=__doc__)
    parser.add_argument(
        "--params-file", type=Path, default=None, help="parameter YAML (default: config/gbc.yaml)"
    )
    parser.add_argument(
        "--nodes",
        nargs="+",
        choices=list(NODES),
        default=list(NODES),
        metavar="NODE",
        help=f"nodes to start (default all: {' '.join(NODES)})",
    )
    parser.add_argument("--no-respawn", action="store_true", help="do not restart nodes that exit")
    return parser


def run_suite(args: argparse.Namespace) -> int:
    params_file = args.params_file or default_params_file()
    if not params_file.exists():
        print(f"[gbc suite] no parameter file {params_file}", file=sys.stderr)
        return 2
    suite = Suite(list(args.nodes), params_file, respawn=not args.no_respawn)
    stopping = []

    def request_stop(signum, _frame) -> None:
        stopping.append(signum)

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    suite.start()
    print(f"[gbc suite] started {', '.join(args.nodes)}; Ctrl-C stops", file=sys.stderr, flush=True)
    while not stopping:
        time.sleep(0.2)
        suite.poll()
    codes = suite.stop()
    print(f"[gbc suite] stopped ({', '.join(f'{k}={v}' for k, v in codes.items())})", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_suite(build_parser().parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
