"""Loading and saving meshes, with or without part labels (trimesh underneath).

The labelled on-disk format is the one of `shared/data/objects/*.npz` (documented in the
docs/design.md): `vertices` float64 (N, 3), `faces` int32 (M, 3), `face_part` int32 (M,) an index
into `part_names` (str array), `handle_parts` (str array) the part(s) a person grasps.
Plain meshes (PLY, OBJ, STL, OFF, GLB) load through trimesh without re-ordering faces, so
`face_labels` of every command line up with the input file's faces.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.mesh_headers import SizeLimits, check_declared_sizes, refuse
from gbc_common.model import ObjectMesh

UNIT_SCALE = {"m": 1.0, "mm": 1e-3}
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb")  # and .npz, the labelled format
LABELLED_KEYS = ("vertices", "faces", "face_part", "part_names", "handle_parts")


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


def load_mesh(
    path: str | Path, object_id: str | None = None, limits: SizeLimits | None = None
) -> ObjectMesh:
    """Load a PLY/OBJ/STL/OFF/GLB or labelled NPZ file as an ObjectMesh, faces in file order.

    GbcError(INVALID_INPUT) names the file and the problem when it cannot be read: missing,
    empty, truncated or malformed, a header that declares more than the file holds, no
    triangles, NaN coordinates or out-of-range indices. Units are the file's own (the
    sane-range check of ObjectMesh.validate comes after converting them to metres).

    `limits` (a caller's segmentation.max_vertices / max_faces) refuses a larger mesh with
    INVALID_INPUT naming the limit: on the counts the header declares before the body is
    parsed (PLY, OFF, binary STL, GLB accessors, NPZ array headers), after parsing for OBJ.
    """
    path = Path(path)
    limits = limits or SizeLimits()
    if path.suffix.lower() == ".npz":
        return load_labelled(path, object_id, limits).mesh
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"mesh file not found: {path}")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"unsupported mesh format {path.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}, .npz",
        )
    check_declared_sizes(path, limits)
    import trimesh

    try:
        # process=False keeps vertices and faces exactly as stored (no merge, no re-order).
        loaded = trimesh.load(path, process=False, force="mesh")
        vertices = np.asarray(loaded.vertices, dtype=np.float64)
        faces = np.asarray(loaded.faces, dtype=np.int64)
    except Exception as error:  # trimesh raises many types for malformed files
        raise refuse(path, _one_line(error)) from error
    if faces.size == 0 or vertices.size == 0:
        raise refuse(path, "no triangles could be read")
    limits.check(path, len(vertices), len(faces))
    mesh = ObjectMesh(vertices, faces, object_id=path.stem if object_id is None else object_id)
    try:
        return mesh.validate_structure()
    except GbcError as error:
        raise refuse(path, str(error)) from None


def _one_line(error: BaseException) -> str:
    """An exception's message on one line (the command line prints one line per error)."""
    return " ".join(str(error).split()) or type(error).__name__


# What a damaged or hostile archive can make zipfile, zlib or numpy raise.
_ARCHIVE_ERRORS = (
    OSError,
    EOFError,
    ValueError,
    zipfile.BadZipFile,
    zlib.error,
    RuntimeError,  # an entry flagged encrypted
    NotImplementedError,  # an unknown compression method or zip version
    MemoryError,
    UnicodeDecodeError,
)


def _read_npz(path: Path, limits: SizeLimits) -> dict[str, np.ndarray]:
    """The arrays of the labelled keys, read without unpickling anything.

    Each member's .npy header is read first and its declared size checked against the
    member's real size, so no header can make numpy allocate what the file does not hold;
    the declared vertex and face rows are checked against `limits` before either is read.
    """
    with path.open("rb") as handle:
        single_array = handle.read(len(np.lib.format.MAGIC_PREFIX)) == np.lib.format.MAGIC_PREFIX
    if single_array:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"cannot read labelled mesh {path}: it holds a single array, not an NPZ archive "
            f"with keys {', '.join(LABELLED_KEYS)}",
        )
    try:
        archive = zipfile.ZipFile(path)
    except _ARCHIVE_ERRORS as error:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"cannot read labelled mesh {path}: not an NPZ archive or corrupt ({_one_line(error)})",
        ) from None
    with archive:
        members = {info.filename.removesuffix(".npy"): info for info in archive.infolist()}
        missing = [key for key in LABELLED_KEYS if key not in members]
        if missing:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: missing key(s) {missing}")
        rows = {"vertices": None, "faces": None}
        for key in rows if limits.max_vertices or limits.max_faces else ():
            try:
                shape = _member_header(path, key, archive, members[key])[0]
            except _ARCHIVE_ERRORS as error:
                raise GbcError(
                    ErrorCode.INVALID_INPUT, f"{path}: {key} is corrupt ({_one_line(error)})"
                ) from None
            rows[key] = shape[0] if shape else None
        limits.check(path, rows["vertices"], rows["faces"], "declares")
        arrays = {}
        for key in LABELLED_KEYS:
            try:
                arrays[key] = _read_member(path, key, archive, members[key])
            except _ARCHIVE_ERRORS as error:
                raise GbcError(
                    ErrorCode.INVALID_INPUT, f"{path}: {key} is corrupt ({_one_line(error)})"
                ) from None
    return arrays


_HEADER_READERS = {
    (1, 0): np.lib.format.read_array_header_1_0,
    (2, 0): np.lib.format.read_array_header_2_0,
}


def _member_header(
    path: Path, key: str, archive: zipfile.ZipFile, info: zipfile.ZipInfo
) -> tuple[tuple[int, ...], np.dtype, int]:
    """A member's declared shape and dtype, and the bytes of its .npy header."""
    with archive.open(info) as handle:
        version = np.lib.format.read_magic(handle)
        if version not in _HEADER_READERS:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: {key} has unsupported .npy version {version}")
        shape, _, dtype = _HEADER_READERS[version](handle)
        return shape, dtype, handle.tell()


def _read_member(path: Path, key: str, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    shape, dtype, header_bytes = _member_header(path, key, archive, info)
    if dtype.hasobject:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{path}: {key} holds pickled Python objects, which are never loaded; "
            "store numbers or strings",
        )
    declared = int(np.prod(shape, dtype=object)) * dtype.itemsize
    stored = info.file_size - header_bytes
    if declared != stored:
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{path}: {key} is corrupt: its header declares shape {shape} of {dtype} "
            f"({declared} bytes) but it holds {stored} bytes",
        )
    with archive.open(info) as handle:
        return np.lib.format.read_array(handle, allow_pickle=False)


def _checked(path: Path, key: str, array: np.ndarray, kinds: str, shape: tuple) -> np.ndarray:
    """`array` if its dtype kind is one of `kinds` and its shape matches `shape` (None:
    any length); else GbcError naming the key and the problem."""
    names = {"f": "float", "i": "integer", "u": "integer", "U": "strings", "S": "strings"}
    if array.dtype.kind not in kinds:
        wanted = " or ".join(sorted({names[kind] for kind in kinds}))
        raise GbcError(
            ErrorCode.INVALID_INPUT, f"{path}: {key} must be {wanted}, got dtype {array.dtype}"
        )
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        expected = str(tuple("N" if want is None else want for want in shape)).replace("'", "")
        raise GbcError(
            ErrorCode.INVALID_INPUT, f"{path}: {key} must have shape {expected}, got {array.shape}"
        )
    return array


def _names(path: Path, key: str, array: np.ndarray) -> list[str]:
    """A 0-d or 1-d string array as a list of str."""
    if array.ndim == 0:
        array = array.reshape(1)
    array = _checked(path, key, array, "US", (None,))
    try:
        return [name.decode() if isinstance(name, bytes) else str(name) for name in array.tolist()]
    except UnicodeDecodeError:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: {key} holds bytes that are not UTF-8") from None


def load_labelled(
    path: str | Path, object_id: str | None = None, limits: SizeLimits | None = None
) -> LabelledMesh:
    """Load a labelled NPZ (the format above); every key's dtype and shape is checked, and
    GbcError(INVALID_INPUT) names the key and the problem; `limits` as for load_mesh."""
    path = Path(path)
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"labelled mesh file not found: {path}")
    arrays = _read_npz(path, limits or SizeLimits())
    vertices = _checked(path, "vertices", arrays["vertices"], "fiu", (None, 3))
    faces = _checked(path, "faces", arrays["faces"], "iu", (None, 3))
    face_part = _checked(path, "face_part", arrays["face_part"], "iu", (faces.shape[0],))
    part_names = _names(path, "part_names", arrays["part_names"])
    handle_parts = _names(path, "handle_parts", arrays["handle_parts"])
    if not part_names:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: part_names is empty")
    if len(set(part_names)) != len(part_names):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: part_names has duplicates {part_names}")
    if face_part.size and (face_part.min() < 0 or face_part.max() >= len(part_names)):
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"{path}: face_part must index part_names (0..{len(part_names) - 1}), found "
            f"[{face_part.min()}, {face_part.max()}]",
        )
    unknown = sorted(set(handle_parts) - set(part_names))
    if unknown:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: handle parts {unknown} not in part_names")
    mesh = ObjectMesh(vertices, faces, object_id=path.stem if object_id is None else object_id)
    try:
        mesh.validate_structure()
    except GbcError as error:
        raise GbcError(error.code, f"{path}: {error}") from None
    return LabelledMesh(mesh, face_part.astype(np.int64), part_names, handle_parts)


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
