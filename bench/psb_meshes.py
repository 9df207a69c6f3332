"""The Princeton meshes of ../shared/data/psb-dev with their per-face human labels, read
one way for every benchmark that uses them (hands, physics, real meshes)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gbc_common.meshio import load_mesh
from gbc_common.model import ObjectMesh
from gbc_objects.catalog import default_shared_directory


@dataclass
class PsbMesh:
    name: str  # <Category>_<id>, the file stem
    mesh: ObjectMesh
    labels: np.ndarray  # (faces,) index into the entry's label_names
    handle_label: int

    @property
    def handle_mask(self) -> np.ndarray:
        return self.labels == self.handle_label


def psb_directory() -> Path:
    return default_shared_directory().parent / "psb-dev"


def psb_meshes(limit: int | None = None) -> list[PsbMesh]:
    """The first `limit` meshes (all by default) in name order; empty when psb-dev is not
    here. ValueError for a labels file that does not match its mesh's faces."""
    directory = psb_directory()
    found = []
    for ply in sorted(directory.glob("*.ply"))[:limit]:
        mesh = load_mesh(ply)
        labels = np.load(ply.with_suffix(".labels.npy"), allow_pickle=False)
        if labels.shape != (mesh.face_count,):
            raise ValueError(f"{ply}: {labels.shape} labels for {mesh.face_count} faces")
        handle = json.loads(ply.with_suffix(".json").read_text())["handle_label"]
        found.append(PsbMesh(ply.stem, mesh, labels, int(handle)))
    return found
