"""Element counts a mesh file declares, checked against its size before it is parsed.

A PLY header or a binary STL's triangle count says how much data follows; a parser that
believes it allocates for the count (a PLY claiming 10^12 vertices) or reads past the end.
Each declared element needs a least number of bytes, so a count the file cannot hold
means the file is truncated or malformed, and it is refused here, before any parser runs.
"""

from __future__ import annotations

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


def refuse(path: Path, problem: str) -> GbcError:
    """The INVALID_INPUT error for a file that cannot be read as a mesh."""
    problem = problem.rstrip(".!")
    return GbcError(ErrorCode.INVALID_INPUT, f"cannot read mesh {path}: {problem}; {MALFORMED}")


def check_declared_sizes(path: Path) -> None:
    """Raise GbcError(INVALID_INPUT) when the file is empty, or its PLY header or binary STL
    triangle count declares more elements than its size can hold."""
    size = path.stat().st_size
    if size == 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"cannot read mesh {path}: the file is empty")
    suffix = path.suffix.lower()
    if suffix == ".ply":
        _check_ply(path, size)
    elif suffix == ".stl":
        _check_stl(path, size)


def _check_stl(path: Path, size: int) -> None:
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


def _check_ply(path: Path, size: int) -> None:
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
        declared = ", ".join(f"{name} {count}" for name, count in zip(names, counts, strict=True))
        raise refuse(
            path,
            f"its PLY header declares elements {declared} (at least {needed} bytes) but "
            f"{body} bytes follow the header",
        )


def _property_bytes(path: Path, words: list[str], binary: bool) -> int:
    """The least bytes one value of a PLY property takes (a list: just its count, as a
    list may be empty)."""
    is_list = len(words) >= 5 and words[1] == "list"
    kind = words[2] if is_list else (words[1] if len(words) == 3 else "")
    if kind not in _PLY_SIZES:
        raise refuse(path, f"bad PLY header line {' '.join(words)!r}")
    return _PLY_SIZES[kind] if binary else _ASCII_VALUE_BYTES
