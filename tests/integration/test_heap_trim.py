"""The service's heap trimmer: one trim after each stretch of work, none while idle, and
the heap it trims is the process's own (resident memory handed back)."""

import ctypes
import time

import pytest


def _spin_for(node, seconds: float) -> None:
    import rclpy

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)


def test_a_trim_follows_work_and_none_follows_idleness(test_node):
    from gbc_ros.heap_trim import HeapTrimmer

    trimmer = HeapTrimmer(test_node, period=0.05)
    try:
        _spin_for(test_node, 0.3)
        assert trimmer.trims == 0  # idle: nothing to trim
        trimmer.note_work()
        trimmer.note_work()  # one stretch of work, however often noted
        _spin_for(test_node, 0.3)
        assert trimmer.trims == 1
        trimmer.note_work()
        _spin_for(test_node, 0.3)
        assert trimmer.trims == 2
    finally:
        test_node.destroy_timer(trimmer.timer)


def test_freed_small_blocks_are_handed_back(test_node):
    """Many small blocks freed below a live one stay resident until trimmed."""
    from gbc_common.memory import release_freed_memory, resident_mib

    libc = ctypes.CDLL(None)
    if not hasattr(libc, "malloc_trim"):
        pytest.skip("not glibc")
    libc.malloc.restype = ctypes.c_void_p
    libc.free.argtypes = [ctypes.c_void_p]
    blocks = [libc.malloc(512) for _ in range(400_000)]  # about 200 MiB
    for block in blocks:
        ctypes.memset(block, 1, 512)
    keeper = libc.malloc(512)  # above them: the heap's top cannot simply shrink
    for block in blocks:
        libc.free(block)
    before = resident_mib()
    release_freed_memory()
    after = resident_mib()
    libc.free(keeper)
    assert before - after > 100.0, (before, after)
