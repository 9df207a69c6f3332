"""Giving freed heap back to the operating system after a large transient allocation, and
reading a process's peak memory."""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


@functools.cache
def _libc():
    name = ctypes.util.find_library("c")
    return ctypes.CDLL(name) if name else None


def release_freed_memory() -> None:
    """glibc's malloc_trim(0): millions of small freed objects (marker points) otherwise
    stay in the process's arenas. A no-op where libc has no malloc_trim."""
    libc = _libc()
    trim = getattr(libc, "malloc_trim", None) if libc is not None else None
    if trim is not None:
        trim(0)


def resident_mib(pid: int | str = "self") -> float:
    """A process's resident memory now (MiB, Linux's VmRSS); NaN where its status has none.
    Raises OSError once the process is gone."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def peak_rss_mib() -> float:
    """This process's peak resident memory (MiB) since it started its program: Linux's
    VmHWM, which execve resets (getrusage's ru_maxrss keeps the parent's peak at fork)."""
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
