"""The convex-piece cache stays bounded: in memory the MEMORY_ENTRIES most recently used,
on disk the DISK_ENTRIES most recently used; an empty GBC_CACHE writes nothing."""

from __future__ import annotations

import os

import numpy as np
import pytest
import trimesh

from gbc_physics import convex
from gbc_physics.convex import DecompositionSettings, convex_pieces


@pytest.fixture
def counted(monkeypatch, tmp_path):
    """Decompositions counted (each one the mesh's own vertices, no CoACD), a fresh memory
    cache and a disk cache in tmp_path."""
    monkeypatch.setenv("GBC_CACHE", str(tmp_path))
    monkeypatch.setattr(convex, "_memory", {})
    calls = []

    def decompose(mesh, settings):
        calls.append(settings.seed)
        return [np.asarray(mesh.vertices, dtype=np.float64)]

    monkeypatch.setattr(convex, "_decompose", decompose)
    return calls


def _box(size: float) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.creation.box([size, size, 2 * size])
    return mesh.vertices, mesh.faces


def _pieces(seed: int) -> list[np.ndarray]:
    return convex_pieces(*_box(0.04), DecompositionSettings(seed=seed))


def test_memory_keeps_the_most_recently_used_entries(counted, monkeypatch):
    monkeypatch.setenv("GBC_CACHE", "")  # memory only: every miss decomposes
    monkeypatch.setattr(convex, "MEMORY_ENTRIES", 3)
    for seed in (0, 1, 2):
        _pieces(seed)
    _pieces(0)  # used again: 1 is now the least recently used
    _pieces(3)  # over the bound: 1 goes
    assert len(convex._memory) == 3
    counted.clear()
    for seed in (0, 2, 3):
        _pieces(seed)
    assert counted == []
    _pieces(1)
    assert counted == [1]
    assert len(convex._memory) == 3


def _entry(folder, seed: int):
    return folder / f"{convex.content_key(*_box(0.04), DecompositionSettings(seed=seed))}.npz"


def test_disk_keeps_the_most_recently_used_entries(counted, monkeypatch, tmp_path):
    monkeypatch.setattr(convex, "DISK_ENTRIES", 3)
    folder = tmp_path / "convex"
    for seed in range(3):
        _pieces(seed)
        os.utime(_entry(folder, seed), (1e9 + seed, 1e9 + seed))  # distinct ages, oldest first
    assert len(list(folder.glob("*.npz"))) == 3
    convex._memory.clear()
    _pieces(0)  # read from disk: entry 0 becomes the most recently used, 1 the least
    _pieces(7)  # a fourth entry: the least recently used is deleted when it is written
    assert set(folder.glob("*.npz")) == {_entry(folder, seed) for seed in (0, 2, 7)}
    assert counted == [0, 1, 2, 7]


def test_a_read_refreshes_an_entrys_age(counted, tmp_path):
    _pieces(0)
    (entry,) = (tmp_path / "convex").glob("*.npz")
    os.utime(entry, (1e9, 1e9))
    convex._memory.clear()
    _pieces(0)
    assert entry.stat().st_mtime > 1e9 + 1
    assert counted == [0]


def test_prune_deletes_all_but_the_newest(tmp_path):
    for index in range(5):
        entry = tmp_path / f"{index}.npz"
        entry.write_bytes(b"x")
        os.utime(entry, (1e9 + index, 1e9 + index))
    (tmp_path / "notes.txt").write_text("not a cache entry")
    assert convex.prune_disk_cache(tmp_path, 2) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["3.npz", "4.npz", "notes.txt"]


def test_an_empty_gbc_cache_writes_nothing(counted, monkeypatch, tmp_path):
    monkeypatch.setenv("GBC_CACHE", "")
    monkeypatch.chdir(tmp_path)
    assert convex.cache_directory() is None
    _pieces(0)
    assert list(tmp_path.rglob("*")) == []
