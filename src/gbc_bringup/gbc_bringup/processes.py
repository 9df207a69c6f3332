"""Starting and stopping node processes (no rclpy here, so the CLI can import it cheaply)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Sequence


def start_process(
    module: str, args: Sequence[str] = (), env: dict[str, str] | None = None
) -> subprocess.Popen:
    """`python -m module args...` in its own process group, inheriting the ROS domain."""
    return subprocess.Popen(
        [sys.executable, "-m", module, *args],
        env={**os.environ, **(env or {})},
        start_new_session=True,
    )


def _signal_group(process: subprocess.Popen, signum: int) -> None:
    try:
        os.killpg(process.pid, signum)
    except ProcessLookupError:  # exited meanwhile
        pass


def _wait_or_kill(process: subprocess.Popen, timeout: float) -> int:
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        _signal_group(process, signal.SIGKILL)
        process.wait()
    return process.returncode


def stop_process(process: subprocess.Popen, timeout: float = 10.0) -> int:
    """One SIGTERM, then SIGKILL after `timeout`; returns the exit code.

    Only one SIGTERM: a second one can land while the interpreter finalises, when the
    default action is back, and turn a clean exit into -15.
    """
    if process.poll() is None:
        _signal_group(process, signal.SIGTERM)
    return _wait_or_kill(process, timeout)


def stop_processes(processes: dict[str, subprocess.Popen], timeout: float = 20.0) -> dict[str, int]:
    """One SIGTERM to all at once, then wait (SIGKILL whatever is left after `timeout`)."""
    import time

    for process in processes.values():
        if process.poll() is None:
            _signal_group(process, signal.SIGTERM)
    deadline = time.monotonic() + timeout
    codes = {}
    for name, process in processes.items():
        codes[name] = _wait_or_kill(process, max(0.1, deadline - time.monotonic()))
        if codes[name] == -signal.SIGKILL:
            print(f"[gbc suite] {name} ignored SIGTERM for {timeout:g} s; killed", file=sys.stderr)
    return codes
