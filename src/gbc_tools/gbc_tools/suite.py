"""Start the whole GBC suite as separate processes, supervise them, stop them cleanly.

`gbc suite` / `ros2 run gbc_tools suite`: one process per node (the GIL makes heavy
stages in one process serialise), each given the parameter YAML. Before starting anything
the suite checks the parameter file (exit 2 naming the parameter) and refuses to start a
second copy of its nodes on the same ROS domain and namespace (exit 2). A node that dies is
restarted after a back-off (RestartPolicy); a node that keeps dying makes the suite stop
everything and exit 1. SIGINT, SIGTERM or SIGHUP (the terminal closed) stop every node with
SIGTERM (then SIGKILL after a grace period) and exit 0; if the suite itself is killed, the
kernel sends each node SIGTERM (processes.start_process).
"""

from __future__ import annotations

import argparse
import atexit
import os
import signal
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from gbc_tools.node_table import NODES
from gbc_tools.processes import start_process, stop_processes

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# Fast DDS on one host shows an existing node to a new participant after ~0.4 s, or, when
# the first announcements miss, at the other's next periodic one (every 3 s): 0.3-3.3 s
# measured. A node not seen within this is taken as absent.
DISCOVERY_S = 4.0


def log(message: str) -> None:
    print(f"[gbc suite] {message}", file=sys.stderr, flush=True)


def default_params_file() -> Path:
    """config/gbc.yaml of the installed gbc_bringup share directory."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory("gbc_bringup")) / "config" / "gbc.yaml"
    except PackageNotFoundError:
        # A source checkout: src/gbc_tools/gbc_tools/suite.py -> src/gbc_bringup/config.
        return Path(__file__).resolve().parents[2] / "gbc_bringup" / "config" / "gbc.yaml"


def node_command(name: str, params_file: Path | None, ros_args: Sequence[str] = ()) -> list[str]:
    """The arguments of `python -m gbc_tools.nodes` for one node: its name, the parameter
    file, then the suite's own `--ros-args` (namespace, remappings), which come last so
    they win."""
    args = [name, "--ros-args"]
    if params_file is not None:
        args += ["--params-file", str(params_file)]
    return args + list(ros_args)


def ros_namespace(ros_args: Sequence[str]) -> str:
    """The namespace `-r __ns:=/x` (or `--remap`) in ROS arguments sets, "/" if none."""
    namespace = "/"
    for flag, value in zip(ros_args, list(ros_args)[1:], strict=False):
        if flag in ("-r", "--remap") and value.startswith("__ns:="):
            namespace = "/" + value.split(":=", 1)[1].strip("/")
    return namespace


@dataclass(frozen=True)
class RestartPolicy:
    """When to restart a node that exited, and when to stop trying.

    The n-th restart within `window` seconds waits first_delay * 2**(n-1), at most
    max_delay; a node that exits again after `max_restarts` restarts within `window`
    makes the suite give up. A node that runs for `window` seconds starts afresh.
    """

    first_delay: float = 0.5
    max_delay: float = 10.0
    max_restarts: int = 5
    window: float = 60.0

    def delay(self, recent_restarts: int) -> float:
        return min(self.first_delay * 2**recent_restarts, self.max_delay)


class CrashLoopError(RuntimeError):
    """A node kept dying: the suite gives up (the message names the node)."""


class Suite:
    """The set of node processes; `poll()` restarts any that exited (after a back-off) and
    raises CrashLoopError for one that keeps exiting."""

    def __init__(
        self,
        names: list[str],
        params_file: Path | None,
        respawn: bool = True,
        policy: RestartPolicy | None = None,
        clock: Callable[[], float] = time.monotonic,
        ros_args: Sequence[str] = (),
    ) -> None:
        self.names, self.params_file, self.respawn = names, params_file, respawn
        self.ros_args = list(ros_args)
        self.policy = policy or RestartPolicy()
        self.clock = clock
        self.processes: dict[str, subprocess.Popen] = {}
        self.restarts: dict[str, int] = dict.fromkeys(names, 0)
        self._recent: dict[str, deque[float]] = {name: deque() for name in names}
        self._due: dict[str, float] = {}  # node -> when its pending restart is due
        self._reported: set[str] = set()  # exited nodes already logged (no respawn)

    def _launch(self, name: str) -> None:
        self.processes[name] = start_process(
            "gbc_tools.nodes", node_command(name, self.params_file, self.ros_args)
        )

    def start(self) -> None:
        atexit.register(self.stop)  # even on an exit path that skips the caller's clean-up
        for name in self.names:
            self._launch(name)

    def poll(self) -> None:
        now = self.clock()
        for name, process in list(self.processes.items()):
            if name in self._due:
                if now >= self._due[name]:
                    del self._due[name]
                    self.restarts[name] += 1
                    self._recent[name].append(now)
                    self._launch(name)
                continue
            code = process.poll()
            if code is None:
                continue
            if not self.respawn:
                if name not in self._reported:
                    self._reported.add(name)
                    log(f"{name} exited with {code}; not restarted (--no-respawn)")
                continue
            recent = self._recent[name]
            while recent and recent[0] <= now - self.policy.window:
                recent.popleft()
            if len(recent) >= self.policy.max_restarts:
                raise CrashLoopError(
                    f"{name} exited with {code} after {len(recent)} restarts within "
                    f"{self.policy.window:g} s; giving up"
                )
            delay = self.policy.delay(len(recent))
            self._due[name] = now + delay
            log(
                f"{name} exited with {code}; restarting in {delay:g} s (restart {len(recent) + 1} "
                f"of {self.policy.max_restarts} allowed within {self.policy.window:g} s)"
            )

    def stop(self) -> dict[str, int]:
        atexit.unregister(self.stop)
        self._due.clear()
        return stop_processes(self.processes)


class GraphProbe:
    """A short-lived node of its own that watches the ROS graph of this domain.

    Discovery runs in the middleware's threads from creation on, so the suite creates the
    probe first and checks its parameter file meanwhile. Its context installs no signal
    handlers: SIGINT and SIGTERM stay the suite's.
    """

    def __init__(self, domain_id: int | None = None) -> None:
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        self.created = time.monotonic()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            f"gbc_suite_probe_{os.getpid()}",
            context=self.context,
            enable_rosout=False,
            start_parameter_services=False,
        )

    def find(
        self,
        names: Iterable[str],
        namespace: str = "/",
        discovery: float = DISCOVERY_S,
        cancelled: Callable[[], bool] = lambda: False,
    ) -> list[str]:
        """Which of `names` exist in `namespace`: as soon as one is seen, else after
        `discovery` seconds from the probe's creation."""
        wanted = set(names)
        while True:
            found = sorted(
                name
                for name, space in self.node.get_node_names_and_namespaces()
                if space == namespace and name in wanted
            )
            if found or cancelled() or time.monotonic() >= self.created + discovery:
                return found
            time.sleep(0.05)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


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
    default = RestartPolicy()
    parser.add_argument(
        "--max-restarts",
        type=int,
        default=default.max_restarts,
        metavar="N",
        help=f"give up when a node exits again after N restarts within {default.window:g} s "
        f"(default {default.max_restarts}; restarts wait {default.first_delay:g} s, doubling up "
        f"to {default.max_delay:g} s)",
    )
    parser.add_argument(
        "--allow-duplicate",
        action="store_true",
        help="start even if nodes of these names already run on this ROS domain (every input "
        "is then answered once per suite)",
    )
    parser.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=[],
        metavar="ARG",
        help="everything after it goes to every node as ROS arguments, after the parameter "
        "file: -r __ns:=/robot1 (namespace), -r gbc/cloud:=/camera/points (remapping), "
        "-p name:=value",
    )
    return parser


def run_suite(args: argparse.Namespace) -> int:
    from gbc_tools.params_file import ParamsFileError, check_params_file

    params_file = args.params_file or default_params_file()
    if not params_file.exists():
        log(f"no parameter file {params_file}")
        return 2
    stopping: list[int] = []

    def request_stop(signum, _frame) -> None:
        stopping.append(signum)

    for signum in STOP_SIGNALS:
        signal.signal(signum, request_stop)
    names = list(args.nodes)
    domain = os.environ.get("ROS_DOMAIN_ID", "0 (unset)")
    try:
        probe = None if args.allow_duplicate else GraphProbe()
    except Exception as error:  # rclpy's errors for a bad ROS environment have no common base
        log(f"cannot join the ROS graph on ROS_DOMAIN_ID={domain}: {error}")
        return 2
    try:
        try:
            check_params_file(params_file)
        except ParamsFileError as error:
            log(f"{error}\nno node started")
            return 2
        namespace = ros_namespace(args.ros_args)
        duplicates = (
            probe.find(names, namespace, cancelled=lambda: bool(stopping)) if probe else []
        )
    finally:
        if probe is not None:
            probe.close()
    if stopping:
        return 0
    if duplicates:
        log(
            f"{', '.join(duplicates)} already running in namespace {namespace} on "
            f"ROS_DOMAIN_ID={domain}: "
            "a second suite would answer every input twice. Stop the other suite, or start "
            "this one on another ROS_DOMAIN_ID (nodes killed with SIGKILL linger in discovery "
            "for some seconds; --allow-duplicate starts anyway)"
        )
        return 2
    policy = RestartPolicy(max_restarts=args.max_restarts)
    suite = Suite(names, params_file, respawn=not args.no_respawn, policy=policy,
                  ros_args=args.ros_args)
    code = 0
    try:
        suite.start()
        log(f"started {', '.join(names)}; Ctrl-C stops")
        while not stopping:
            time.sleep(0.1)
            suite.poll()
    except CrashLoopError as error:
        log(f"{error}: stopping every node")
        code = 1
    finally:
        codes = suite.stop()
    log(f"stopped ({', '.join(f'{k}={v}' for k, v in codes.items())})")
    return code


def main(argv: list[str] | None = None) -> int:
    return run_suite(build_parser().parse_args(argv))


if __name__ == "__main__":
    from gbc_tools.cli import suite_console_main

    suite_console_main()
