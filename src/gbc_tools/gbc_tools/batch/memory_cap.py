"""A cap on the memory one object's task may allocate, enforced by the kernel.

Ray's `memory` option only reserves memory when it schedules; it stops nothing. Inside
the task the address space (RLIMIT_AS) is capped at what the worker maps when the task
starts plus the limit, so an allocation past it fails with MemoryError, which the task
records as the object's failure, and the limit is lifted again when the task ends.
"""

from __future__ import annotations

import contextlib
import errno
import os
import resource
from collections.abc import Iterator

MIB = 2**20


def mapped_bytes() -> int:
    """This process's virtual size: the first field of /proc/self/statm, in pages."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")


@contextlib.contextmanager
def memory_cap(limit_mib: float | None) -> Iterator[None]:
    """Within the block, allocations beyond `limit_mib` more than the process maps now
    raise MemoryError; None or 0: no cap."""
    if not limit_mib:
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = mapped_bytes() + int(limit_mib * MIB)
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def out_of_memory(error: BaseException) -> bool:
    """Whether `error` is an allocation the cap refused: numpy's MemoryError, an OSError
    ENOMEM (a file or thread), or an ImportError whose library could not be mapped."""
    if isinstance(error, MemoryError):
        return True
    if isinstance(error, OSError) and error.errno == errno.ENOMEM:
        return True
    text = str(error)
    return isinstance(error, ImportError) and ("Cannot allocate memory" in text or "failed to map" in text)
