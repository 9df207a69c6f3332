"""Loading and saving meshes, with or without part labels (trimesh underneath).

The labelled on-disk format is the one of `shared/data/objects/*.npz` (documented in the
README): `vertices` float64 (N, 3), `faces` int32 (M, 3), `face_part` int32 (M,) an index
into `part_names` (str array), `handle_parts` (str array) the part(s) a person grasps.
Plain meshes (PLY, OBJ, STL, OFF, GLB) load through trimesh without re-ordering faces, so
`face_labels` of every command line up with the input file's faces.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh

UNIT_SCALE = {"m": 1.0, "mm": 1e-3}
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb")


@dataclass
class LabelledMesh:
    """A mesh with ground-truth parts: `face_part[i]` indexes `part_names`."""

    mesh: ObjectMesh
    face_part: np.ndarray
    part_names: list[str]
    handle_parts: list[str]

    @property
    def handle_labels(self) -> list[int]:
        """Indices into `part_names` of the part(s) a person grasps."""
        return [self.part_names.index(name) for name in self.handle_parts]

    def handle_face_mask(self) -> np.ndarray:
        """True for every face of a ground-truth handle part."""
        return np.isin(self.face_part, self.handle_labels)


def unit_scale(units: str) -> float:
    """Metres per input unit; raises for an unknown unit name."""
    try:
        return UNIT_SCALE[units]
    except KeyError:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER, f"unknown units {units!r}; use one of {sorted(UNIT_SCALE)}"
        ) from None


def load_mesh(path: str | Path, object_id: str | None = None) -> ObjectMesh:
    """Load a PLY/OBJ/STL/OFF/GLB or labelled NPZ file as an ObjectMesh, faces in file order."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
        return load_labelled(path).mesh
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"mesh file not found: {path}")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"unsupported mesh format {path.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}, .npz",
        )
    import trimesh

    try:
        # process=False keeps vertices and faces exactly as stored (no merge, no re-order).
        loaded = trimesh.load(path, process=False, force="mesh")
    except Exception as error:  # trimesh raises many types for malformed files
        raise GbcError(ErrorCode.INVALID_INPUT, f"cannot read mesh {path}: {error}") from error
    return ObjectMesh(
        vertices=np.asarray(loaded.vertices, dtype=np.float64),
        faces=np.asarray(loaded.faces, dtype=np.int64),
        object_id=path.stem if object_id is None else object_id,
    )


def load_labelled(path: str | Path, object_id: str | None = None) -> LabelledMesh:
    """Load a labelled NPZ (the format above)."""
    path = Path(path)
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"labelled mesh file not found: {path}")
    with np.load(path, allow_pickle=False) as data:
        missing = {"vertices", "faces", "face_part", "part_names", "handle_parts"} - set(data.files)
        if missing:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{path} lacks {sorted(missing)}")
        mesh = ObjectMesh(
            vertices=data["vertices"],
            faces=data["faces"],
            object_id=path.stem if object_id is None else object_id,
        )
        face_part = np.asarray(data["face_part"], dtype=np.int64)
        part_names = [str(name) for name in np.atleast_1d(data["part_names"])]
        handle_parts = [str(name) for name in np.atleast_1d(data["handle_parts"])]
    if face_part.shape != (mesh.face_count,):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: face_part does not match faces")
    unknown = set(handle_parts) - set(part_names)
    if unknown:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: handle parts {unknown} not in part_names")
    return LabelledMesh(mesh, face_part, part_names, handle_parts)


def save_labelled(labelled: LabelledMesh, path: str | Path, **metadata: str) -> Path:
    """Write a labelled NPZ; extra string metadata (source, method, ...) is stored 0-d."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path,
        vertices=labelled.mesh.vertices.astype(np.float64),
        faces=labelled.mesh.faces.astype(np.int32),
        face_part=labelled.face_part.astype(np.int32),
        part_names=np.array(labelled.part_names, dtype=str),
        handle_parts=np.array(labelled.handle_parts, dtype=str),
        **{key: np.array(value) for key, value in metadata.items()},
    )
    return path


def save_mesh(mesh: ObjectMesh, path: str | Path) -> Path:
    """Write a plain mesh in the format its suffix names (PLY, OBJ, STL, OFF, GLB)."""
    import trimesh

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(path)
    return path


def scaled(mesh: ObjectMesh, factor: float) -> ObjectMesh:
    """The same mesh with coordinates multiplied by `factor` (unit conversion)."""
    return ObjectMesh(mesh.vertices * factor, mesh.faces.copy(), mesh.object_id, mesh.frame_id)
