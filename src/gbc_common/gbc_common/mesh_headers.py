"""Element counts a mesh file declares, checked before it is parsed.

A PLY header, an OFF count line, a binary STL's triangle count and a GLB's accessors say
how much data follows; a parser that believes them allocates for the count (a PLY claiming
10^12 vertices, a GLB accessor of 2^31 elements with no data behind it) or reads past the
end. Each declared element needs a least number of bytes, so a count the file cannot hold
means the file is truncated or malformed, and it is refused here, before any parser runs.
A caller's size limits (SizeLimits: segmentation.max_vertices / max_faces) are checked on
the same declared counts, so a file over them is refused without reading its body.
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path

from gbc_common.errors import ErrorCode, GbcError

MALFORMED = "the file is truncated or malformed"
STL_HEADER_BYTES = 84  # 80-byte comment + uint32 triangle count
STL_TRIANGLE_BYTES = 50  # normal, 3 vertices (12 float32) + uint16 attribute
PLY_HEADER_LIMIT = 1 << 16  # bytes searched for end_header
_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip
# An ASCII value is at least one character and one separator.
_ASCII_VALUE_BYTES = 2
OFF_HEADER_LIMIT = 1 << 16  # bytes searched for the OFF count line
GLB_HEADER_BYTES = 12  # magic, version, total length
GLB_CHUNK_HEADER_BYTES = 8  # chunk length, chunk type
GLB_JSON_LIMIT = 1 << 24  # a longer JSON chunk is left to the parser
_GLB_JSON, _GLB_BIN = 0x4E4F534A, 0x004E4942
_GLB_COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_GLB_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


@dataclass(frozen=True)
class SizeLimits:
    """The largest mesh a caller accepts (None: no limit); a refusal names the parameters
    `{prefix}.max_vertices` / `{prefix}.max_faces`."""

    max_vertices: int | None = None
    max_faces: int | None = None
    prefix: str = "segmentation"

    def check(self, path: Path, vertices: int | None, faces: int | None, how: str = "has") -> None:
        """GbcError(INVALID_INPUT) naming the limit when a count is above it (None: unknown)."""
        for count, limit, what in ((vertices, self.max_vertices, "vertices"),
                                   (faces, self.max_faces, "faces")):
            if count is not None and limit is not None and count > limit:
                raise GbcError(
                    ErrorCode.INVALID_INPUT,
                    f"mesh {path} {how} {count} {what}, more than {self.prefix}.max_{what} = "
                    f"{limit}: decimate it, or raise the limit",
                )


def refuse(path: Path, problem: str) -> GbcError:
    """The INVALID_INPUT error for a file that cannot be read as a mesh."""
    problem = problem.rstrip(".!")
    return GbcError(ErrorCode.INVALID_INPUT, f"cannot read mesh {path}: {problem}; {MALFORMED}")


def check_declared_sizes(path: Path, limits: SizeLimits | None = None) -> None:
    """Raise GbcError(INVALID_INPUT) when the file is empty, when its PLY header, OFF count
    line, binary STL triangle count or GLB accessors declare more elements than its size can
    hold, or more vertices or faces than `limits` allow (naming the limit), in that order: a
    header that lies about its file is malformed whatever the limits."""
    size = path.stat().st_size
    if size == 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"cannot read mesh {path}: the file is empty")
    checks = {".ply": _check_ply, ".stl": _check_stl, ".off": _check_off, ".glb": _check_glb}
    check = checks.get(path.suffix.lower())
    if check is not None:
        check(path, size, limits or SizeLimits())


def _check_stl(path: Path, size: int, limits: SizeLimits) -> None:
    with path.open("rb") as handle:
        head = handle.read(STL_HEADER_BYTES)
    if head.lstrip()[:5].lower() == b"solid":
        # ASCII STL (or a binary one whose comment starts with "solid"): the count is
        # checked only when the size fits it, as parsers do to tell the two apart.
        return
    if size < STL_HEADER_BYTES:
        raise refuse(path, f"{size} bytes is shorter than a binary STL header ({STL_HEADER_BYTES})")
    count = int.from_bytes(head[80:84], "little")
    needed = STL_HEADER_BYTES + STL_TRIANGLE_BYTES * count
    if needed > size:
        raise refuse(
            path,
            f"the binary STL header declares {count} triangles ({needed} bytes) but the file "
            f"has {size} bytes",
        )
    # Read with process=False, an STL's triangles keep their own 3 vertices each.
    limits.check(path, 3 * count, count, "declares")


def _check_ply(path: Path, size: int, limits: SizeLimits) -> None:
    with path.open("rb") as handle:
        head = handle.read(PLY_HEADER_LIMIT)
    if not head.startswith(b"ply"):
        raise refuse(path, "it does not start with 'ply'")
    end = head.find(b"end_header")
    if end < 0:
        if size > PLY_HEADER_LIMIT:
            return  # a header this long is left to the parser
        raise refuse(path, "its PLY header has no end_header")
    body_start = head.find(b"\n", end)
    body = size - (len(head) if body_start < 0 else body_start + 1)
    lines = [line.split() for line in head[:end].decode("ascii", errors="replace").splitlines()]
    formats = [words[1] for words in lines if len(words) > 1 and words[0] == "format"]
    binary = bool(formats) and formats[0].startswith("binary")
    names, counts, least_bytes = [], [], []
    for words in lines:
        if words and words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise refuse(path, f"bad PLY header line {' '.join(words)!r}")
            names.append(words[1])
            counts.append(int(words[2]))
            least_bytes.append(0)
        elif words and words[0] == "property" and names:
            least_bytes[-1] += _property_bytes(path, words, binary)
    needed = sum(count * least for count, least in zip(counts, least_bytes, strict=True))
    slack = 0 if binary else 1  # the last ASCII line may lack its newline
    if needed > body + slack:
        listed = ", ".join(f"{name} {count}" for name, count in zip(names, counts, strict=True))
        raise refuse(
            path,
            f"its PLY header declares elements {listed} (at least {needed} bytes) but "
            f"{body} bytes follow the header",
        )
    declared = dict(zip(names, counts, strict=True))
    limits.check(path, declared.get("vertex"), declared.get("face"), "declares")


def _property_bytes(path: Path, words: list[str], binary: bool) -> int:
    """The least bytes one value of a PLY property takes (a list: just its count, as a
    list may be empty)."""
    is_list = len(words) >= 5 and words[1] == "list"
    kind = words[2] if is_list else (words[1] if len(words) == 3 else "")
    if kind not in _PLY_SIZES:
        raise refuse(path, f"bad PLY header line {' '.join(words)!r}")
    return _PLY_SIZES[kind] if binary else _ASCII_VALUE_BYTES


def _check_off(path: Path, size: int, limits: SizeLimits) -> None:
    """The count line `V F [E]` after the OFF keyword (comments skipped), as the parser
    finds it; a header it cannot make out is left to the parser."""
    with path.open("rb") as handle:
        head = handle.read(OFF_HEADER_LIMIT)
    stripped = re.sub(r"#[^\n]*", "", head.decode("ascii", errors="replace"))
    keyword = re.search(r"(COFF|OFF)", stripped)
    if keyword is None:
        return
    lines = stripped[keyword.end():].splitlines(keepends=True)
    consumed = len(stripped[: keyword.end()].encode("ascii", errors="replace"))
    for line in lines:
        consumed += len(line)
        words = line.split()
        if not words:
            continue
        if len(words) < 2 or not (words[0].isdigit() and words[1].isdigit()):
            return
        vertices, faces = int(words[0]), int(words[1])
        # A vertex line holds at least 3 values, a face line at least its vertex count.
        # `body` still counts the comments taken out before it: never less than what follows.
        needed = 3 * _ASCII_VALUE_BYTES * vertices + _ASCII_VALUE_BYTES * faces
        body = size - consumed
        if needed > body + 1:  # the last line may lack its newline
            raise refuse(
                path,
                f"its OFF header declares {vertices} vertices and {faces} faces (at least "
                f"{needed} bytes) but {body} bytes follow it",
            )
        limits.check(path, vertices, faces, "declares")
        return


def _check_glb(path: Path, size: int, limits: SizeLimits) -> None:
    """The GLB container (header, JSON and BIN chunk lengths) and every accessor a mesh
    primitive reads: its elements must lie inside its buffer view, the view inside its
    buffer, the buffer inside the BIN chunk."""
    with path.open("rb") as handle:
        head = handle.read(GLB_HEADER_BYTES + GLB_CHUNK_HEADER_BYTES)
    if len(head) < GLB_HEADER_BYTES + GLB_CHUNK_HEADER_BYTES or head[:4] != b"glTF":
        raise refuse(path, "it does not start with a GLB header ('glTF', version, length)")
    version, total, json_length, json_type = struct.unpack_from("<IIII", head, 4)
    if version != 2:
        raise refuse(path, f"its GLB header says version {version}; glTF 2 is read")
    if total > size:
        raise refuse(path, f"its GLB header declares {total} bytes but the file has {size}")
    json_end = GLB_HEADER_BYTES + GLB_CHUNK_HEADER_BYTES + json_length
    if json_type != _GLB_JSON:
        raise refuse(path, "its first GLB chunk is not the JSON chunk")
    if json_end > size:
        raise refuse(path, f"its GLB JSON chunk of {json_length} bytes does not fit the file's {size}")
    if json_length > GLB_JSON_LIMIT:
        return  # a document this long is left to the parser
    with path.open("rb") as handle:
        handle.seek(GLB_HEADER_BYTES + GLB_CHUNK_HEADER_BYTES)
        document = handle.read(json_length)
        bin_head = handle.read(GLB_CHUNK_HEADER_BYTES)
    bin_length = 0
    if len(bin_head) == GLB_CHUNK_HEADER_BYTES:
        bin_length, bin_type = struct.unpack("<II", bin_head)
        if bin_type == _GLB_BIN and json_end + GLB_CHUNK_HEADER_BYTES + bin_length > size:
            raise refuse(path, f"its GLB BIN chunk declares {bin_length} bytes, more than the file holds")
    try:
        gltf = json.loads(document)
        vertices, faces = _glb_counts(path, gltf, bin_length)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, RecursionError) as error:
        raise refuse(path, f"its glTF JSON is malformed ({type(error).__name__}: {error})") from None
    limits.check(path, vertices, faces, "declares")


def _number(value: object, what: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise ValueError(f"{what} is {value!r}, not a count")
    return value


def _glb_counts(path: Path, gltf: dict, bin_length: int) -> tuple[int, int]:
    """(vertices, faces) the scene's mesh nodes declare; refuses an accessor whose data
    the file cannot hold."""
    accessors, views, buffers = (gltf.get(key, []) for key in ("accessors", "bufferViews", "buffers"))
    checked: dict[int, int] = {}

    def count(index: object) -> int:
        """The element count of accessor `index`, once its bytes are checked."""
        index = _number(index, "an accessor index")
        if index in checked:
            return checked[index]
        accessor = accessors[index]
        elements = _number(accessor.get("count", 0), f"accessor {index}'s count")
        if "bufferView" not in accessor:
            if elements:
                raise refuse(path, f"GLB accessor {index} declares {elements} elements with no "
                             "buffer view (zeros or sparse data), which is not read")
            return 0
        view = views[_number(accessor["bufferView"], f"accessor {index}'s bufferView")]
        element = _GLB_COMPONENTS[accessor["type"]] * _GLB_COMPONENT_BYTES[accessor["componentType"]]
        stride = _number(view.get("byteStride", element), "a byteStride") or element
        needed = _number(accessor.get("byteOffset", 0), "a byteOffset")
        needed += (elements - 1) * stride + element if elements else 0
        view_length = _number(view["byteLength"], "a bufferView's byteLength")
        view_end = _number(view.get("byteOffset", 0), "a bufferView's byteOffset") + view_length
        buffer = buffers[_number(view["buffer"], "a bufferView's buffer")]
        if "uri" in buffer:
            raise refuse(path, "its GLB buffer refers to a URI (another file or an embedded "
                         "string), which is not read; keep the data in the BIN chunk")
        held = min(_number(buffer.get("byteLength", 0), "a buffer's byteLength"), bin_length)
        if needed > view_length or view_end > held:
            raise refuse(
                path,
                f"GLB accessor {index} declares {elements} {accessor['type']} elements "
                f"({needed} bytes) but its buffer view holds {view_length} bytes and the BIN "
                f"chunk {bin_length}",
            )
        checked[index] = elements
        return elements

    per_mesh = []
    for mesh in gltf.get("meshes", []):
        mesh_vertices = mesh_faces = 0
        for primitive in mesh.get("primitives", []):
            attributes = primitive.get("attributes", {})
            for accessor in attributes.values():
                count(accessor)
            positions = count(attributes["POSITION"]) if "POSITION" in attributes else 0
            indices = count(primitive["indices"]) if "indices" in primitive else positions
            mode = primitive.get("mode", 4)
            mesh_vertices += positions
            mesh_faces += indices // 3 if mode == 4 else (indices if mode in (5, 6) else 0)
        per_mesh.append((mesh_vertices, mesh_faces))
    # Each node that places a mesh is one more copy of it in the loaded mesh.
    placed = [per_mesh[_number(node["mesh"], "a node's mesh")] for node in gltf.get("nodes", [])
              if "mesh" in node]
    placed = placed or per_mesh
    return sum(v for v, _ in placed), sum(f for _, f in placed)
