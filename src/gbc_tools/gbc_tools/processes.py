"""Starting and stopping node processes (no rclpy here, so the CLI can import it cheaply)."""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence

_PR_SET_PDEATHSIG = 1


@functools.cache
def _prctl() -> Callable[..., int] | None:
    """libc's prctl (Linux only), looked up in the parent: between fork and exec the child
    should do no more than the call."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


def _die_with(parent_pid: int) -> Callable[[], None]:
    """preexec_fn: SIGTERM this child when its parent dies (SIGKILL, closed terminal, crash).

    Children run in their own session (terminal signals reach only the supervisor, which
    stops them in order), so without this they would outlive a killed supervisor.
    The kernel signal fires when the thread that forked exits: start processes from a
    thread that lives as long as they should (the main thread).
    """
    prctl = _prctl()

    def preexec() -> None:
        if prctl is not None:
            prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before prctl took effect
            os._exit(1)

    return preexec


def start_process(
    module: str, args: Sequence[str] = (), env: dict[str, str] | None = None
) -> subprocess.Popen:
    """`python -m module args...` in its own session, inheriting the ROS domain; it gets
    SIGTERM when this process dies."""
    return subprocess.Popen(
        [sys.executable, "-m", module, *args],
        env={**os.environ, **(env or {})},
        start_new_session=True,
        preexec_fn=_die_with(os.getpid()),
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
