"""Hostile inputs for GBC's boundaries, as Hypothesis strategies: PointCloud2 layouts,
ObjectMesh and SegmentedObject message arrays, NPZ archives (pickles among them), mesh files
of every accepted format cut, flipped and lying. Used by the property tests
(tests/common/test_hostile_properties.py), the node fuzzing (tests/integration/
test_fuzz_nodes.py) and, through them, the reliability benchmark.

The message builders take a namespace of message modules (`msgs`), so that this module
imports no ROS.
"""

from __future__ import annotations

import array
import functools
import io
import json
import math
import os
import tempfile
import time
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.database import DirectoryBasedExampleDatabase
from hypothesis.extra import numpy as npst

from gbc_common.meshio import LabelledMesh, save_labelled, save_mesh

# --- Runs: the test suite's fixed slice, or the benchmark's thousands ----------------------

FUZZ_EXAMPLES = "GBC_FUZZ_EXAMPLES"  # cases per property; unset: each test's own fixed slice
FUZZ_REPORT = "GBC_FUZZ_REPORT"  # a JSON-lines file: one line per case tried
# Failing examples are kept here between benchmark runs and replayed first (Hypothesis' own
# database, with its shrunk examples); the test suite's slice uses none and is derandomized.
FUZZ_DATABASE = Path(__file__).resolve().parents[1] / ".hypothesis" / "gbc-fuzz"
HEALTH = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
          HealthCheck.large_base_example]  # fmt: skip


def fuzz_settings(max_examples: int) -> settings:
    """`max_examples` derandomized cases (the test suite), or GBC_FUZZ_EXAMPLES random ones
    with the example database (the reliability benchmark)."""
    count = os.environ.get(FUZZ_EXAMPLES)
    if count:
        return settings(max_examples=int(count), database=DirectoryBasedExampleDatabase(FUZZ_DATABASE),
                        deadline=None, suppress_health_check=HEALTH, print_blob=True)
    return settings(max_examples=max_examples, derandomize=True, database=None, deadline=None,
                    suppress_health_check=HEALTH)


class Case:
    """One generated input's fate: `outcome` set by the test ("refused: CODE", "answered");
    `kind` what sort of input it was (a file's suffix, a goal's shape_mesh), counted apart."""

    def __init__(self, entry: str) -> None:
        self.entry, self.outcome, self.seconds, self.kind = entry, "", 0.0, ""


@contextmanager
def fuzz_case(entry: str, bound: float) -> Iterator[Case]:
    """Time one case of entry point `entry`, record it (GBC_FUZZ_REPORT), and fail it past
    `bound` seconds (a hang) or on any exception (a crash)."""
    case = Case(entry)
    start = time.perf_counter()
    try:
        yield case
    except BaseException as error:
        if not case.outcome or case.outcome == "answered" or case.outcome.startswith("refused"):
            case.outcome = f"crash: {type(error).__name__}"
        raise
    finally:
        case.seconds = time.perf_counter() - start
        report = os.environ.get(FUZZ_REPORT)
        if report:
            with open(report, "a") as out:
                out.write(json.dumps({"entry": entry, "outcome": case.outcome or "crash: no outcome",
                                      "seconds": case.seconds, "hang": case.seconds > bound,
                                      "kind": case.kind}) + "\n")
    assert case.seconds <= bound, f"{entry}: answered after {case.seconds:.1f} s (bound {bound:g} s)"

# --- Strategies: numbers ------------------------------------------------------------------

HOSTILE_FLOATS = (math.nan, math.inf, -math.inf, 1e30, -1e30, 3.4e38, -3.4e38, 1e200, -1e200,
                  1e-45, 1e-40, 0.0, -0.0, 1e4, 1e4 + 1.0, 5e-7)  # fmt: skip
FLOAT32_HOSTILE = sorted({float(np.float32(v)) for v in HOSTILE_FLOATS if abs(v) < 3.5e38}, key=repr)

# Coordinates: mostly metres of a graspable object, else anything a float can be.
coordinates = st.one_of(
    st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.sampled_from(HOSTILE_FLOATS), st.floats()
)
float32_coordinates = st.one_of(
    st.floats(-0.25, 0.25, width=32),
    st.floats(-0.25, 0.25, width=32),
    st.sampled_from(FLOAT32_HOSTILE),
    st.floats(width=32),
)
int32s = st.integers(-(2**31), 2**31 - 1)
uint32s = st.integers(0, 2**32 - 1)


# --- Strategies: PointCloud2 (as plain specs; cloud_msg builds the message) -----------------

DATATYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
XYZ = ("x", "y", "z")
NORMALS = ("normal_x", "normal_y", "normal_z")
FIELD_NAMES = st.one_of(st.sampled_from((*XYZ, *NORMALS, "rgb", "intensity")), st.text(max_size=6))
SIZES = st.one_of(st.integers(0, 8), st.sampled_from([2**31 - 1, 2**31, 2**32 - 1]))
STEPS = st.one_of(st.integers(0, 64), st.sampled_from([1, 12, 16, 24, 2**31, 2**32 - 1]))


def cloud_spec(fields, point_step, width, height=1, row_step=None, big_endian=False, data=b""):
    """A PointCloud2 as plain data: fields are (name, offset, datatype, count)."""
    return {
        "fields": [tuple(field) for field in fields],
        "point_step": point_step,
        "row_step": width * point_step if row_step is None else row_step,
        "width": width,
        "height": height,
        "is_bigendian": big_endian,
        "data": bytes(data),
    }


def packed(points: np.ndarray, code: str = "<f4", big_endian: bool = False) -> dict:
    """Points packed as x y z of one numpy type; `big_endian` is the flag, whatever the data."""
    datatype = {"f4": 7, "f8": 8}[code[1:]]
    size = np.dtype(code).itemsize
    fields = [(axis, size * index, datatype, 1) for index, axis in enumerate(XYZ)]
    data = np.ascontiguousarray(points, dtype=code).tobytes()
    return cloud_spec(fields, 3 * size, len(points), big_endian=big_endian, data=data)


SPHERE = np.random.default_rng(5).normal(size=(20, 3)) * 0.05
CLOUD_EXAMPLES = {
    "big-endian flag over little-endian float32": packed(SPHERE, "<f4", big_endian=True),
    "float32 1e30": packed(SPHERE * 2e31, "<f4"),
    "float64 1e200": packed(SPHERE * 1e200, "<f8"),
}


@st.composite
def random_clouds(draw) -> dict:
    """Anything: random fields, steps, sizes and bytes (x, y, z usually among the fields)."""
    names = list(draw(st.sampled_from([(), XYZ, XYZ, XYZ + NORMALS])))
    names += draw(st.lists(FIELD_NAMES, max_size=4))
    fields = [
        (
            name,
            draw(st.one_of(st.integers(0, 40), uint32s)),
            draw(st.one_of(st.integers(0, 9), st.integers(0, 255))),
            draw(st.one_of(st.integers(0, 3), uint32s)),
        )
        for name in draw(st.permutations(names))
    ]
    return cloud_spec(
        fields,
        draw(STEPS),
        draw(SIZES),
        height=draw(SIZES),
        row_step=draw(st.one_of(STEPS, st.integers(0, 600))),
        big_endian=draw(st.booleans()),
        data=draw(st.binary(max_size=600)),
    )


@st.composite
def packed_clouds(draw) -> dict:
    """Decodable layouts (any field order, padding, rows) holding hostile values, in either
    byte order and flagged with either (so often wrongly), sometimes cut short."""
    names = list(XYZ) + (list(NORMALS) if draw(st.booleans()) else [])
    names += draw(st.lists(st.sampled_from(["rgb", "intensity", "ring"]), unique=True, max_size=2))
    order = draw(st.sampled_from("<>"))
    fields, formats, offset = [], [], 0
    for name in draw(st.permutations(names)):
        datatype = draw(st.sampled_from([7, 7, 8, 8, 1, 2, 3, 4, 5, 6]))
        count = draw(st.sampled_from([1, 1, 1, 1, 0, 2, 3]))
        offset += draw(st.sampled_from([0, 0, 0, 1, 3]))  # padding, possibly misaligned
        fields.append((name, offset, datatype, count))
        code = order + DATATYPES[datatype]
        formats.append((code, (count,)) if count > 1 else code)
        offset += np.dtype(code).itemsize * max(count, 1)
    point_step = offset + draw(st.integers(0, 8))
    width, height = draw(st.integers(0, 10)), draw(st.integers(1, 3))
    row_step = width * point_step + draw(st.sampled_from([0, 0, 4, 7]))
    dtype = np.dtype({"names": [f[0] for f in fields], "formats": formats,
                      "offsets": [f[1] for f in fields], "itemsize": point_step})  # fmt: skip
    records = np.zeros(height * width, dtype=dtype)
    for name in dtype.names:
        column = records[name]
        if column.dtype.kind == "f":
            values = draw(npst.arrays(np.float64, column.shape, elements=coordinates))
            with np.errstate(all="ignore"):  # 1e200 as float32 is inf: fine, it is hostile
                column[...] = values.astype(column.dtype)
        else:
            column[...] = draw(npst.arrays(column.dtype, column.shape))
    data = bytearray()
    for row in range(height):
        data += records[row * width : (row + 1) * width].tobytes()
        data += bytes(row_step - width * point_step)
    cut = draw(st.sampled_from([0, 0, 0, 1, 4, point_step]))
    return cloud_spec(
        fields, point_step, width, height=height, row_step=row_step,
        big_endian=draw(st.booleans()), data=data[: len(data) - cut],
    )  # fmt: skip


# --- Strategies: ObjectMesh and SegmentedObject messages ---------------------------------

TETRA_VERTICES = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64) * 0.05
TETRA_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


HUGE_VERTEX_COUNT = 1_000_003  # one triple over segmentation.max_vertices' default


def _huge_arrays() -> tuple[np.ndarray, np.ndarray]:
    vertices = np.zeros(3 * HUGE_VERTEX_COUNT, dtype=np.float32)
    vertices[: 3 * 4] = TETRA_VERTICES.astype(np.float32).ravel()
    return vertices, TETRA_FACES.astype(np.uint32).ravel()


# A message over the size limit: HUGE_VERTEX_COUNT vertex triples (12 MB), a few triangles.
huge_mesh_arrays = st.builds(_huge_arrays)


@st.composite
def mesh_arrays(draw) -> tuple[np.ndarray, np.ndarray]:
    """(vertices float32, triangles uint32) as flat message arrays: mostly whole triples
    and indices in range, with hostile values; sometimes lengths not a multiple of 3."""
    vertex_count = draw(st.integers(0, 12))
    length = 3 * vertex_count + draw(st.sampled_from([0, 0, 0, 0, 1, 2]))
    vertices = draw(npst.arrays(np.float32, length, elements=float32_coordinates))
    index = st.one_of(st.integers(0, max(vertex_count - 1, 0)), st.integers(0, vertex_count + 1), uint32s)
    length = 3 * draw(st.integers(0, 8)) + draw(st.sampled_from([0, 0, 0, 0, 1, 2]))
    triangles = draw(npst.arrays(np.uint32, length, elements=index))
    return vertices, triangles


TETRA_MESSAGE_ARRAYS = (TETRA_VERTICES.astype(np.float32).ravel(), TETRA_FACES.astype(np.uint32).ravel())
sound_tetrahedron = st.just(TETRA_MESSAGE_ARRAYS)
labels = st.one_of(st.integers(0, 4), st.integers(0, 4), st.just(-1), int32s)
parts = st.fixed_dictionaries(
    {
        "label": labels,
        "has_superquadric": st.booleans(),
        "model_class": st.one_of(st.integers(0, 6), st.integers(0, 255)),
        "a1": coordinates,
        "handle_score": coordinates,
    }
)


def part_spec(label: int, model_class: int = 0) -> dict:
    return {"label": label, "has_superquadric": True, "model_class": model_class, "a1": math.nan,
            "handle_score": 0.5}  # fmt: skip


def segmented_spec(face_labels, parts, handle_part, status_code=0) -> dict:
    """A spec of the tetrahedron with these labels, parts and handle."""
    vertices, triangles = TETRA_MESSAGE_ARRAYS
    return {"vertices": vertices, "triangles": triangles, "parts": parts,
            "face_labels": np.array(face_labels, dtype=np.int32), "handle_part": handle_part,
            "status_code": status_code}  # fmt: skip


@st.composite
def segmented_specs(draw) -> dict:
    vertices, triangles = draw(st.one_of(sound_tetrahedron, sound_tetrahedron, mesh_arrays()))
    face_count = len(triangles) // 3
    length = max(face_count + draw(st.sampled_from([0, 0, 0, 0, -1, 1])), 0)
    return {
        "vertices": vertices,
        "triangles": triangles,
        "face_labels": draw(npst.arrays(np.int32, length, elements=labels)),
        "parts": draw(st.lists(parts, max_size=5)),
        "handle_part": draw(labels),
        "status_code": 0 if draw(st.integers(0, 9)) < 8 else draw(st.integers(0, 255)),
    }


# --- Strategies: arrays for ObjectMesh ------------------------------------------------------

numeric_dtypes = st.one_of(
    npst.boolean_dtypes(),
    npst.integer_dtypes(endianness="?"),
    npst.unsigned_integer_dtypes(endianness="?"),
    npst.floating_dtypes(endianness="?"),
)
any_dtypes = st.one_of(
    npst.scalar_dtypes(),
    npst.byte_string_dtypes(max_len=4),
    npst.unicode_string_dtypes(max_len=4),
)
any_arrays = npst.arrays(any_dtypes, npst.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5))


@st.composite
def numeric_mesh_arrays(draw, small: int) -> np.ndarray:
    """An (n, 3) or flat (3n,) array of a real numeric dtype: often values in
    [0, small], else anything the dtype holds (NaN, inf, 1e300, 2^64 - 1, ...)."""
    dtype = draw(numeric_dtypes)
    rows = draw(st.integers(0, 10))
    shape = draw(st.sampled_from([(rows, 3), (3 * rows,)]))
    if dtype.kind == "b":
        elements = npst.from_dtype(dtype)
    else:
        elements = st.one_of(st.integers(0, small), npst.from_dtype(dtype))
    if dtype.kind == "f" and dtype.itemsize > 2:
        elements = st.one_of(elements, st.floats(-0.25, 0.25, width=8 * dtype.itemsize))
    return draw(npst.arrays(dtype, shape, elements=elements))


# --- Strategies: files -------------------------------------------------------------------------

LABELLED_KEYS = ("vertices", "faces", "face_part", "part_names", "handle_parts")
GOOD_LABELLED = {
    "vertices": TETRA_VERTICES,
    "faces": TETRA_FACES.astype(np.int32),
    "face_part": np.array([0, 0, 1, 1], dtype=np.int32),
    "part_names": np.array(["body", "handle"]),
    "handle_parts": np.array(["handle"]),
}
GOOD = "the sound array"  # member contents resolved when written: GOOD_LABELLED[key],
PICKLED = "pickled objects"  # or an object array of canaries, pickled


def npy_header(dtype: str, shape: tuple[int, ...]) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buffer.getvalue()


lying_npy = st.builds(
    lambda dtype, shape, tail: npy_header(dtype, shape) + tail,
    st.sampled_from(["<f8", "<i4", "|u1", "<U4", "|O"]),
    st.lists(st.one_of(st.integers(0, 10), st.integers(0, 10**12)), max_size=3).map(tuple),
    st.binary(max_size=64),
)
member_contents = st.one_of(
    st.sampled_from([GOOD, GOOD, GOOD, PICKLED]),
    any_arrays,
    st.binary(max_size=64),  # no .npy magic: the raw bytes
    lying_npy,  # a .npy header declaring more (or other) than follows
)


@st.composite
def npz_archives(draw) -> dict:
    """A zip of the labelled keys, each good, random, pickled, raw or lying (or missing),
    plus stray keys; members named KEY.npy or KEY; stored or deflated."""
    members = []
    for key in (*LABELLED_KEYS, *draw(st.lists(st.text(min_size=1, max_size=5), max_size=2))):
        if draw(st.integers(0, 9)) == 0:
            continue  # missing
        name = key + draw(st.sampled_from([".npy", ".npy", ".npy", ""]))
        members.append((name, draw(member_contents)))
    compression = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    return {"members": members, "compression": compression}


def archive_spec(**replaced) -> dict:
    """A spec of the sound tetrahedron archive with some members' contents replaced."""
    members = [(f"{key}.npy", replaced.get(key, GOOD)) for key in LABELLED_KEYS]
    return {"members": members, "compression": zipfile.ZIP_STORED}


class Canary:
    """Pickled into NPZ members; unpickling it creates `path` (the loaders must never)."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def write_npz(path: Path, archive: dict, canary: Path) -> None:
    with zipfile.ZipFile(path, "w", compression=archive["compression"]) as zipped:
        for name, content in archive["members"]:
            if isinstance(content, bytes):
                zipped.writestr(name, content)
                continue
            if isinstance(content, str) and content == GOOD:
                content = GOOD_LABELLED.get(name.removesuffix(".npy"), np.zeros(1))
            elif isinstance(content, str) and content == PICKLED:
                content = np.array([Canary(canary), 1.5, "x"], dtype=object)
            with zipped.open(name, "w") as member:
                np.lib.format.write_array(member, np.asanyarray(content), allow_pickle=True)


@functools.cache
def valid_file(kind: str) -> bytes:
    """The bytes of a small sound file: a 42-vertex sphere saved by GBC's own writers
    (".npz-stored": the tetrahedron of GOOD_LABELLED, uncompressed)."""
    from gbc_objects.hostile import small_sphere

    sphere = small_sphere(0)
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / f"sphere{kind.split('-')[0]}"
        if kind == ".npz":
            part = np.zeros(sphere.face_count, dtype=np.int64)
            save_labelled(LabelledMesh(sphere, part, ["body"], ["body"]), path)
        elif kind == ".npz-stored":  # uncompressed, so byte flips hit the .npy headers
            np.savez(path, **{key: GOOD_LABELLED[key] for key in LABELLED_KEYS})
        elif kind == ".ply-ascii":
            import trimesh

            surface = trimesh.Trimesh(sphere.vertices, sphere.faces, process=False)
            path.write_bytes(surface.export(file_type="ply", encoding="ascii"))
        else:
            save_mesh(sphere, path)
        return path.read_bytes()


OVERWRITES = (b"\xff\xff\xff\xff", b"9999", b"\0\0\0\0", b"-1e9")
MESH_KINDS = (".ply", ".ply-ascii", ".obj", ".stl", ".off", ".glb", ".npz", ".npz-stored")


@st.composite
def mutated_files(draw) -> tuple[str, bytes]:
    """(suffix, bytes): a sound file cut at a random offset and/or with bytes flipped,
    overwritten or inserted."""
    kind = draw(st.sampled_from(MESH_KINDS))
    data = bytearray(valid_file(kind))
    for _ in range(draw(st.integers(1, 4))):
        position = draw(st.integers(0, len(data)))
        operation = draw(st.sampled_from(["flip", "flip", "flip", "cut", "insert", "overwrite"]))
        if operation == "cut":
            del data[position:]
        elif operation == "insert":
            data[position:position] = draw(st.binary(min_size=1, max_size=8))
        elif position < len(data):
            if operation == "flip":
                data[position] ^= draw(st.integers(1, 255))
            else:
                data[position : position + 4] = draw(st.sampled_from(OVERWRITES))
    return kind.split("-")[0], bytes(data)


MAGIC = (b"", b"PK\x03\x04", b"PK\x05\x06", b"\x93NUMPY\x01\x00", b"ply\n", b"solid ", b"OFF\n",
         b"v ", b"glTF")  # fmt: skip
random_files = st.tuples(
    st.sampled_from([".npz", ".ply", ".obj", ".stl", ".off", ".glb"]),
    st.builds(lambda magic, body: magic + body, st.sampled_from(MAGIC), st.binary(max_size=300)),
)
PLY_10_12 = (
    ".ply",
    b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
    b"property float x\nproperty float y\nproperty float z\n"
    b"element face 10\nproperty list uchar int vertex_indices\nend_header\n" + bytes(1000),
)

# Headers claiming 2^31 elements (a signed 32-bit count's overflow) over a few bytes of data.
HUGE_COUNT_FILES = (
    (".ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
             b"property float x\nproperty float y\nproperty float z\n"
             b"element face 2147483648\nproperty list uchar int vertex_indices\nend_header\n" + bytes(256)),
    (".stl", bytes(80) + (2**31).to_bytes(4, "little") + bytes(100)),
    (".off", b"OFF\n2147483648 2147483648 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
)
GLB_JSON_CHUNK, GLB_BIN_CHUNK = 0x4E4F534A, 0x004E4942
HUGE_GLB_KINDS = ("positions accessor count", "indices accessor count", "accessor with no buffer view",
                  "buffer view length", "JSON chunk length", "BIN chunk length", "total length")


def glb_parts(data: bytes) -> tuple[dict, bytes]:
    """A GLB's JSON document and BIN chunk."""
    json_length = int.from_bytes(data[12:16], "little")
    document = json.loads(data[20 : 20 + json_length])
    bin_start = 20 + json_length
    bin_length = int.from_bytes(data[bin_start : bin_start + 4], "little")
    return document, data[bin_start + 8 : bin_start + 8 + bin_length]


def glb_bytes(document: dict, binary: bytes, json_length: int | None = None,
              bin_length: int | None = None, total: int | None = None) -> bytes:
    """A GLB of `document` and `binary`; the lengths, when given, written in place of the
    true ones."""
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary += bytes(-len(binary) % 4)
    body = (len(text) if json_length is None else json_length).to_bytes(4, "little")
    body += GLB_JSON_CHUNK.to_bytes(4, "little") + text
    body += (len(binary) if bin_length is None else bin_length).to_bytes(4, "little")
    body += GLB_BIN_CHUNK.to_bytes(4, "little") + binary
    length = 12 + len(body) if total is None else total
    return b"glTF" + (2).to_bytes(4, "little") + length.to_bytes(4, "little") + body


def huge_glb(kind: str) -> tuple[str, bytes]:
    """The sound sphere GLB with one count or length claiming 2^31 (see HUGE_GLB_KINDS)."""
    document, binary = glb_parts(valid_file(".glb"))
    primitive = document["meshes"][0]["primitives"][0]
    positions = document["accessors"][primitive["attributes"]["POSITION"]]
    lengths = {}
    if kind == "positions accessor count":
        positions["count"] = 2**31
    elif kind == "indices accessor count":
        document["accessors"][primitive["indices"]]["count"] = 2**31
    elif kind == "accessor with no buffer view":  # a parser fills 2^31 zero vertices
        del positions["bufferView"]
        positions["count"] = 2**31
    elif kind == "buffer view length":
        document["bufferViews"][positions["bufferView"]]["byteLength"] = 2**31
    else:
        lengths = {"JSON chunk length": {"json_length": 2**31}, "BIN chunk length": {"bin_length": 2**31},
                   "total length": {"total": 2**31}}[kind]
    return ".glb", glb_bytes(document, binary, **lengths)


huge_count_files = st.one_of(st.sampled_from(HUGE_COUNT_FILES), st.sampled_from(HUGE_GLB_KINDS).map(huge_glb))
FILE_FORMATS = ("ply", "obj", "stl", "off", "glb", "npz")


def labelled_npz_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """A labelled NPZ of one part, written by GBC's own writer (no validation on the way)."""
    from gbc_common.model import ObjectMesh

    mesh = ObjectMesh(vertices, faces, object_id="degenerate")
    labelled = LabelledMesh(mesh, np.zeros(len(faces), dtype=np.int64), ["body"], ["body"])
    with tempfile.TemporaryDirectory() as directory:
        return save_labelled(labelled, Path(directory) / "degenerate.npz").read_bytes()


@st.composite
def degenerate_mesh_files(draw) -> tuple[str, bytes]:
    """Sound files (every format GBC reads, the labelled NPZ too) of unsound meshes: NaN or inf
    coordinates, zero-area and duplicate faces, a non-manifold fin, a single triangle."""
    import trimesh

    kind = draw(st.sampled_from(["nan", "inf", "zero-area", "duplicate", "fin", "single"]))
    vertices = np.array(TETRA_VERTICES, dtype=np.float64)
    faces = np.array(TETRA_FACES)
    if kind in ("nan", "inf"):
        vertices[draw(st.integers(0, 3)), draw(st.integers(0, 2))] = np.nan if kind == "nan" else np.inf
    elif kind == "zero-area":
        vertices = np.vstack([vertices, vertices[0]])
        faces = np.vstack([faces, [0, 4, 1]])  # vertex 4 sits on vertex 0
    elif kind == "duplicate":
        faces = np.vstack([faces, faces[: draw(st.integers(1, 4))]])
    elif kind == "fin":  # a third face on edge 0-1: non-manifold
        vertices = np.vstack([vertices, [0.025, -0.03, 0.0]])
        faces = np.vstack([faces, [0, 1, 4]])
    else:
        faces = faces[:1]
    suffix = draw(st.sampled_from(FILE_FORMATS))
    if suffix == "npz":
        return ".npz", labelled_npz_bytes(vertices, faces)
    surface = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    with np.errstate(all="ignore"):
        data = surface.export(file_type=suffix)
    return f".{suffix}", data if isinstance(data, bytes) else data.encode()


# --- Messages from specs ---------------------------------------------------------------------

def cloud_msg(msgs, spec: dict):
    fields = [
        msgs.sensor.PointField(name=name, offset=offset, datatype=datatype, count=count)
        for name, offset, datatype, count in spec["fields"]
    ]
    return msgs.sensor.PointCloud2(
        fields=fields,
        **{key: spec[key] for key in ("point_step", "row_step", "width", "height", "is_bigendian")},
        data=spec["data"],
    )


def mesh_msg(msgs, vertices: np.ndarray, triangles: np.ndarray):
    msg = msgs.gbc.ObjectMesh(object_id="hostile")
    msg.vertices = array.array("f", np.ascontiguousarray(vertices, dtype=np.float32).tobytes())
    msg.triangles = array.array("I", np.ascontiguousarray(triangles, dtype=np.uint32).tobytes())
    return msg


def segmented_msg(msgs, spec: dict):
    gbc = msgs.gbc
    msg = gbc.SegmentedObject(mesh=mesh_msg(msgs, spec["vertices"], spec["triangles"]))
    msg.face_labels = array.array("i", spec["face_labels"].astype(np.int32).tobytes())
    msg.parts = [
        gbc.Part(
            label=part["label"],
            has_superquadric=part["has_superquadric"],
            handle_score=part["handle_score"],
            superquadric=gbc.Superquadric(model_class=part["model_class"], a1=part["a1"]),
        )
        for part in spec["parts"]
    ]
    msg.handle_part = spec["handle_part"]
    msg.status = gbc.Status(code=spec["status_code"], success=spec["status_code"] == 0)
    return msg


# --- PlanGrasp requests and goals: every field in and out of range --------------------------

HOSTILE_NUMBERS = st.one_of(st.sampled_from(HOSTILE_FLOATS), st.floats(), st.floats(0.0, 3.0))
hand_names = st.one_of(st.sampled_from(["", "none", "franka_hand", "robotiq_2f85", "barrett_bh282",
                                         "allegro_right", "no_such_hand", "../../etc/passwd"]),
                       st.text(max_size=40))  # fmt: skip
frame_ids = st.one_of(st.sampled_from(["world", "", "base_link", "/world", "a b"]), st.text(max_size=20))
quaternions = st.one_of(
    st.just((0.0, 0.0, 0.0, 1.0)), st.just((0.0, 0.0, 0.0, 0.0)),
    st.tuples(coordinates, coordinates, coordinates, coordinates),
)  # fmt: skip


def _mostly(draw, valid, hostile, share: int = 8):
    """`valid` in `share` of 10 draws, else `hostile`: each field alone out of range now and
    then, so that requests pass validation often enough to reach planning."""
    return draw(valid) if draw(st.integers(0, 9)) < share else draw(hostile)


@st.composite
def request_specs(draw) -> dict:
    """A PlanGrasp request as plain data: the object as a mesh (a small mug, the sound
    tetrahedron, hostile arrays, nothing) or a cloud, and each other field mostly in its
    valid range, else anywhere in its type's."""
    kind = draw(st.sampled_from(["mug", "mug", "tetra", "mesh", "cloud", "empty"]))
    if kind == "mug":
        vertices, triangles = small_mug_arrays()
    elif kind == "tetra":
        vertices, triangles = TETRA_MESSAGE_ARRAYS
    elif kind == "mesh":
        vertices, triangles = draw(mesh_arrays())
    else:
        vertices, triangles = np.zeros(0, np.float32), np.zeros(0, np.uint32)
    unit = st.floats(-1.0, 1.0)
    return {
        "kind": kind,
        "vertices": vertices,
        "triangles": triangles,
        "cloud": draw(st.one_of(packed_clouds(), random_clouds())) if kind == "cloud" else None,
        "frame_id": _mostly(draw, st.just("world"), frame_ids),
        "position": _mostly(draw, st.tuples(unit, unit, unit),
                            st.tuples(coordinates, coordinates, coordinates)),
        "orientation": _mostly(draw, st.just((0.0, 0.0, 0.0, 1.0)), quaternions),
        "fingers": _mostly(draw, st.sampled_from([0, 3, 4, 5]), st.integers(0, 255)),
        "friction_coefficient": _mostly(draw, st.sampled_from([0.0, 0.3, 0.5, 1.0]), HOSTILE_NUMBERS),
        "hand_name": _mostly(draw, st.sampled_from(["", "none", "franka_hand", "barrett_bh282"]), hand_names),
        "time_budget": _mostly(draw, st.sampled_from([0.0, 0.2, 0.5, 1.0]), HOSTILE_NUMBERS),
        "seed": draw(st.one_of(st.integers(0, 10), st.integers(0, 2**32 - 1))),
        "validate": draw(st.booleans()),
        "validation_budget": _mostly(draw, st.sampled_from([0.0, 0.2, 0.5]), HOSTILE_NUMBERS),
    }


@functools.cache
def small_mug_arrays() -> tuple[np.ndarray, np.ndarray]:
    """A 400-vertex mug (metres) as flat message arrays: a request that can be planned."""
    from gbc_objects import make_object

    mesh = make_object("mug", 0, 400).mesh
    return mesh.vertices.astype(np.float32).ravel(), mesh.faces.astype(np.uint32).ravel()


def request_msg(msgs, spec: dict, object_id: str):
    """The PlanGrasp request of a `request_specs` spec (msgs.srv: gbc_interfaces.srv)."""
    request = msgs.srv.PlanGrasp.Request()
    request.mesh = mesh_msg(msgs, spec["vertices"], spec["triangles"])
    request.mesh.object_id = object_id
    request.mesh.header.frame_id = spec["frame_id"]
    if spec["cloud"] is not None:
        request.cloud = cloud_msg(msgs, spec["cloud"])
        request.cloud.header.frame_id = spec["frame_id"]
    pose = request.object_pose
    pose.position.x, pose.position.y, pose.position.z = spec["position"]
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = spec["orientation"]
    for name in ("fingers", "friction_coefficient", "hand_name", "time_budget", "seed", "validate",
                 "validation_budget"):
        setattr(request, name, spec[name])
    return request


# --- PlanGrasp action goals as sent: the goal-only inputs ----------------------------------

SHAPE_KINDS = ("tetrahedron", "hostile arrays", "fewer vertices than indexed", "index out of range",
               "NaN or inf vertex", "small mug", "over the size limit")  # fmt: skip
GOAL_INPUTS = ("shape_mesh", "shape_mesh", "shape_mesh", "shape_mesh and mesh", "shape_mesh and cloud",
               "no input")  # fmt: skip
object_ids = st.one_of(st.just("fuzz_goal"), st.text(max_size=40),
                       st.sampled_from(["", "../../etc/passwd", "x" * 5000, "id\x00nul", "a/b c"]))


@st.composite
def shape_meshes(draw) -> tuple[str, np.ndarray, np.ndarray]:
    """(kind, vertices (n, 3) float64, triangles (m, 3) of uint32 range) for a shape_msgs/Mesh."""
    kind = draw(st.sampled_from(SHAPE_KINDS))
    vertices, triangles = TETRA_VERTICES.copy(), TETRA_FACES.copy()
    if kind == "hostile arrays":
        count = draw(st.integers(0, 12))
        vertices = draw(npst.arrays(np.float64, (count, 3), elements=coordinates))
        index = st.one_of(st.integers(0, max(count - 1, 0)), st.integers(0, count + 1), uint32s)
        triangles = draw(npst.arrays(np.int64, (draw(st.integers(0, 8)), 3), elements=index))
    elif kind == "fewer vertices than indexed":
        vertices = vertices[: draw(st.integers(0, 3))]
    elif kind == "index out of range":
        triangles[draw(st.integers(0, 3)), draw(st.integers(0, 2))] = draw(
            st.sampled_from([4, 5, 2**31 - 1, 2**31, 2**32 - 1]))
    elif kind == "NaN or inf vertex":
        vertices[draw(st.integers(0, 3)), draw(st.integers(0, 2))] = draw(
            st.sampled_from([math.nan, math.inf, -math.inf, 1e200]))
    elif kind == "small mug":
        flat_vertices, flat_triangles = small_mug_arrays()
        vertices, triangles = flat_vertices.reshape(-1, 3).astype(np.float64), flat_triangles.reshape(-1, 3)
    elif kind == "over the size limit":
        vertices = None  # huge_shape_points(), built once
    return kind, vertices, triangles


@st.composite
def goal_specs(draw) -> dict:
    """A PlanGrasp action goal as sent by any action client, not one converted from a service
    request: a hostile shape_msgs/Mesh framed by shape_header, a hostile object_id,
    sometimes a mesh or cloud as well (more than one input) or no input at all, and the
    planning fields of `request_specs`."""
    spec = draw(request_specs())
    shape_kind, shape_vertices, shape_triangles = draw(shape_meshes())
    inputs = draw(st.sampled_from(GOAL_INPUTS))
    if inputs != "shape_mesh and mesh":
        spec["vertices"], spec["triangles"] = np.zeros(0, np.float32), np.zeros(0, np.uint32)
    if inputs != "shape_mesh and cloud":
        spec["cloud"] = None
    elif spec["cloud"] is None:
        spec["cloud"] = packed(SPHERE)
    if inputs == "no input":
        shape_triangles = np.zeros((0, 3), np.int64)
    return {**spec, "shape_kind": shape_kind, "inputs": inputs, "shape_vertices": shape_vertices,
            "shape_triangles": shape_triangles, "shape_frame": _mostly(draw, st.just("world"), frame_ids),
            "object_id": draw(object_ids)}  # fmt: skip


@functools.cache
def huge_shape_points(Point) -> tuple:
    """HUGE_VERTEX_COUNT geometry_msgs/Points (the tetrahedron's first): one over the limit."""
    corners = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in TETRA_VERTICES]
    return tuple(corners + [Point() for _ in range(HUGE_VERTEX_COUNT - len(corners))])


def goal_msg(msgs, spec: dict):
    """The PlanGrasp action goal of a `goal_specs` spec (msgs.action: gbc_interfaces.action,
    msgs.shape: shape_msgs.msg, msgs.geometry: geometry_msgs.msg)."""
    request = request_msg(msgs, spec, spec["object_id"])
    goal = msgs.action.PlanGrasp.Goal(mesh=request.mesh, cloud=request.cloud, object_id=spec["object_id"])
    for name in ("object_pose", "fingers", "friction_coefficient", "hand_name", "time_budget", "seed",
                 "validate", "validation_budget"):
        setattr(goal, name, getattr(request, name))
    Point, MeshTriangle = msgs.geometry.Point, msgs.shape.MeshTriangle
    if spec["shape_vertices"] is None:
        goal.shape_mesh.vertices = list(huge_shape_points(Point))
    else:
        goal.shape_mesh.vertices = [Point(x=float(x), y=float(y), z=float(z))
                                    for x, y, z in spec["shape_vertices"]]
    goal.shape_mesh.triangles = [MeshTriangle(vertex_indices=np.asarray(t, dtype=np.uint32))
                                 for t in spec["shape_triangles"]]
    goal.shape_header.frame_id = spec["shape_frame"]
    return goal
