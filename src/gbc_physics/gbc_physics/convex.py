"""The object's collision geometry for MuJoCo: a convex decomposition (CoACD), cached.

MuJoCo collides every mesh geom as its convex hull, so a mug's handle would close over
its hole; CoACD splits the object into convex pieces that keep the hole. It costs seconds
per object, so the pieces are cached by the mesh's content and the decomposition's
settings: in memory for the process (the MEMORY_ENTRIES most recently used), and on disk
in `$GBC_CACHE/convex`, else `~/.cache/gbc/convex`, as NPZ files read without pickle (the
DISK_ENTRIES most recently used; older ones are deleted when an entry is written). An
empty GBC_CACHE turns the disk cache off.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import open3d as o3d  # loaded before coacd: the other order makes open3d's import fail
import trimesh

from gbc_common.errors import ErrorCode, GbcError

DECIMATED_FACES = 1500  # CoACD's time grows with the faces; the hulls do not need more
CACHE_VERSION = 1
# A decomposition is about 20 KB (24 pieces of ~40 vertices): 128 in memory and 1,000 on
# disk (~20 MB) hold every object of a long batch without growing with the run.
MEMORY_ENTRIES = 128
DISK_ENTRIES = 1000


@dataclass(frozen=True)
class DecompositionSettings:
    concavity: float = 0.08  # CoACD threshold: the concavity a piece may keep
    max_pieces: int = 24
    seed: int = 0


def cache_directory() -> Path | None:
    """Where decompositions are kept on disk; None when GBC_CACHE is set empty (no disk cache)."""
    root = os.environ.get("GBC_CACHE")
    if root is None:
        return Path.home() / ".cache" / "gbc" / "convex"
    return Path(root) / "convex" if root else None


def content_key(vertices: np.ndarray, faces: np.ndarray, settings: DecompositionSettings) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    digest.update(repr((CACHE_VERSION, DECIMATED_FACES, settings)).encode())
    return digest.hexdigest()[:32]


def _decimated(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    if len(mesh.faces) <= DECIMATED_FACES:
        return mesh
    legacy = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(mesh.vertices), o3d.utility.Vector3iVector(mesh.faces)
    )
    simple = legacy.simplify_quadric_decimation(DECIMATED_FACES)
    return trimesh.Trimesh(np.asarray(simple.vertices), np.asarray(simple.triangles))


def _decompose(mesh: trimesh.Trimesh, settings: DecompositionSettings) -> list[np.ndarray]:
    import coacd  # after open3d (see the import above)

    coacd.set_log_level("error")
    simple = _decimated(mesh)
    pieces = coacd.run_coacd(
        coacd.Mesh(simple.vertices, simple.faces),
        threshold=settings.concavity,
        max_convex_hull=settings.max_pieces,
        preprocess_mode="off" if simple.is_watertight else "on",
        resolution=30,
        mcts_iterations=30,
        mcts_max_depth=2,
        seed=settings.seed,
    )
    return [np.asarray(vertices, dtype=np.float64) for vertices, _ in pieces]


# Insertion-ordered, least recently used first: a hit moves its key to the end.
_memory: dict[str, list[np.ndarray]] = {}


def _remembered(key: str) -> list[np.ndarray] | None:
    pieces = _memory.pop(key, None)
    if pieces is not None:
        _memory[key] = pieces
    return pieces


def _remember(key: str, pieces: list[np.ndarray]) -> None:
    _memory.pop(key, None)
    _memory[key] = pieces
    while len(_memory) > MEMORY_ENTRIES:
        del _memory[next(iter(_memory))]


def _read_entry(path: Path) -> list[np.ndarray] | None:
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as stored:
            pieces = [stored[f"piece_{i}"] for i in range(int(stored["count"]))]
    except (OSError, ValueError, KeyError):
        return None  # a damaged cache entry is recomputed
    with contextlib.suppress(OSError):  # a read-only cache is still read
        os.utime(path)  # its modification time is its last use: pruning keeps it
    return pieces


def _write_entry(path: Path, pieces: list[np.ndarray]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(temporary, count=len(pieces), **{f"piece_{i}": p for i, p in enumerate(pieces)})
        temporary.replace(path)
    except OSError:
        return  # a read-only cache only costs the decomposition next time
    prune_disk_cache(path.parent, DISK_ENTRIES)


def prune_disk_cache(directory: Path, keep: int) -> int:
    """Delete all but the `keep` most recently used entries (by modification time) of the
    cache in `directory`; the number deleted."""
    entries = []
    for entry in directory.glob("*.npz"):
        with contextlib.suppress(OSError):  # another process may delete it first
            entries.append((entry.stat().st_mtime, entry.name, entry))
    entries.sort(reverse=True)
    deleted = 0
    for _, _, entry in entries[keep:]:
        with contextlib.suppress(OSError):
            entry.unlink()
            deleted += 1
    return deleted


def is_closed_solid(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether the mesh is a closed surface with a volume: what the simulation can take."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return len(mesh.faces) > 0 and mesh.is_watertight and mesh.volume > 0


def convex_pieces(
    vertices: np.ndarray, faces: np.ndarray, settings: DecompositionSettings | None = None
) -> list[np.ndarray]:
    """The vertices of each convex piece (MuJoCo takes their hulls), object frame.

    GbcError(INVALID_INPUT) for a mesh that is not a closed surface with a volume: a body
    needs one for its mass, and its inside must be defined for the decomposition.
    """
    settings = settings or DecompositionSettings()
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    if not is_closed_solid(mesh.vertices, mesh.faces):
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"the object is not a closed surface with a volume (watertight: {mesh.is_watertight}, "
            f"volume {float(mesh.volume) if len(mesh.faces) else 0.0:.3g} m^3): it cannot be "
            "given a mass or decomposed into convex pieces for the simulation",
        )
    key = content_key(mesh.vertices, mesh.faces, settings)
    pieces = _remembered(key)
    if pieces is not None:
        return pieces
    directory = cache_directory()
    path = None if directory is None else directory / f"{key}.npz"
    pieces = None if path is None else _read_entry(path)
    if pieces is None:
        pieces = _decompose(mesh, settings)
        if not pieces:
            pieces = [mesh.convex_hull.vertices]
        if path is not None:
            _write_entry(path, pieces)
    _remember(key, pieces)
    return pieces
