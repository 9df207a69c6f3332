"""Clean stops on SIGTERM and SIGINT, whenever they arrive.

rclpy's own handlers only stop contexts that exist when the signal comes, so a signal
during start-up (imports, rclpy.init) was either fatal (-15) or lost. Installing these
plain handlers first thing in a node process, and spinning in short slices that check
`STOP`, makes every stop clean. No dependencies, so it can be imported before anything
heavy.
"""

from __future__ import annotations

import signal
import threading

STOP = threading.Event()


def install_stop_handlers() -> None:
    """SIGTERM and SIGINT set STOP (the main loop then exits and cleans up)."""
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, lambda *_: STOP.set())


def ignore_further_signals() -> None:
    """Once stopping: a repeated signal must not kill the clean-up (or exit with -15)."""
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, signal.SIG_IGN)
