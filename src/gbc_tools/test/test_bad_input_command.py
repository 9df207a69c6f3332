"""Broken input files through the command line: a labelled NPZ broken in any way, a
truncated, garbage or lying mesh file, or coordinates outside the sane range each exit 2
with one line naming the file and the problem, never a traceback."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gbc_common.meshio import save_labelled, save_mesh, scaled
from gbc_objects import make_object
from gbc_tools.cli import main


@pytest.fixture(scope="module")
def mug():
    return make_object("mug", target_vertices=700)


def _arrays(mug) -> dict[str, np.ndarray]:
    return {
        "vertices": mug.mesh.vertices,
        "faces": mug.mesh.faces.astype(np.int32),
        "face_part": mug.face_part.astype(np.int32),
        "part_names": np.array(mug.part_names),
        "handle_parts": np.array(mug.handle_parts),
    }


def _write_npz(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    # Through zipfile, because np.savez would pickle object arrays where we want them raw.
    with zipfile.ZipFile(path, "w") as archive:
        for key, value in arrays.items():
            with archive.open(f"{key}.npy", "w") as handle:
                np.lib.format.write_array(handle, np.asanyarray(value), allow_pickle=True)
    return path


# name -> (change to the good arrays: a value, a function of them, or None to drop the
# key; words the message must contain)
NPZ_VARIANTS = {
    "pickled object array": ({"vertices": np.array([object()] * 3, dtype=object)},
                             ["vertices", "pickled"]),
    "vertices of shape (10, 2)": ({"vertices": np.zeros((10, 2))}, ["vertices", "(N, 3)", "(10, 2)"]),
    "string vertices": ({"vertices": np.array([["a", "b", "c"]] * 10)}, ["vertices", "<U1"]),
    "complex vertices": ({"vertices": np.zeros((10, 3), dtype=complex)}, ["vertices", "complex"]),
    "faces of shape (10, 4)": ({"faces": np.zeros((10, 4), dtype=np.int32)}, ["faces", "(10, 4)"]),
    "float faces": ({"faces": np.zeros((10, 3))}, ["faces", "integer", "float64"]),
    "faces out of range": ({"faces": lambda a: np.where(a["faces"] == 0, 10**6, a["faces"])},
                           ["indices", "[0, "]),
    "face_part too short": ({"face_part": np.zeros(3, dtype=np.int32)}, ["face_part", "(3,)"]),
    "face_part beyond part_names": ({"face_part": lambda a: a["face_part"] + len(a["part_names"])},
                                    ["face_part", "part_names"]),
    "numeric part_names": ({"part_names": np.arange(2)}, ["part_names", "strings"]),
    "2-d handle_parts": ({"handle_parts": np.array([["a"], ["b"]])}, ["handle_parts", "shape"]),
    "unknown handle part": ({"handle_parts": np.array(["spout"])}, ["spout", "part_names"]),
    "no vertices": ({"vertices": np.zeros((0, 3))}, ["no vertices"]),
    "missing faces": ({"faces": None}, ["faces", "missing"]),
}


def _npz_variant(directory: Path, mug, name: str) -> Path:
    change, _ = NPZ_VARIANTS[name]
    arrays = _arrays(mug)
    for key, value in change.items():
        if value is None:
            del arrays[key]
        else:
            arrays[key] = value(arrays) if callable(value) else value
    return _write_npz(directory / "broken.npz", arrays)


def _refused(capsys, path: Path, *words: str, command: str = "segment") -> str:
    code = main([command, str(path)])
    captured = capsys.readouterr()
    assert code == 2, captured
    assert "Traceback" not in captured.err and captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "[INVALID_INPUT]" in lines[0], captured.err
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("name", list(NPZ_VARIANTS))
def test_broken_npz_exits_2_naming_the_key_and_the_problem(capsys, tmp_path, mug, name):
    path = _npz_variant(tmp_path, mug, name)
    _refused(capsys, path, str(path), *NPZ_VARIANTS[name][1])


def test_corrupt_and_foreign_npz_files_exit_2(capsys, tmp_path, mug):
    good = save_labelled(mug, tmp_path / "good.npz")
    assert main(["segment", str(good), "--json"]) == 0
    capsys.readouterr()
    data = good.read_bytes()
    (tmp_path / "truncated.npz").write_bytes(data[: len(data) // 2])
    _refused(capsys, tmp_path / "truncated.npz", "not an NPZ archive or corrupt")
    (tmp_path / "signature.npz").write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    _refused(capsys, tmp_path / "signature.npz", "not an NPZ archive or corrupt")
    np.save(tmp_path / "single.npy", np.zeros(3))
    (tmp_path / "single.npy").rename(tmp_path / "single.npz")
    _refused(capsys, tmp_path / "single.npz", "single array")
    # A member whose compressed bytes are damaged.
    damaged = bytearray(save_labelled(mug, tmp_path / "damaged.npz").read_bytes())
    with zipfile.ZipFile(tmp_path / "damaged.npz") as archive:
        member = archive.getinfo("vertices.npy")
    start = member.header_offset + 30 + len(member.filename) + len(member.extra) + 40
    damaged[start : start + 200] = bytes(200)
    (tmp_path / "damaged.npz").write_bytes(bytes(damaged))
    _refused(capsys, tmp_path / "damaged.npz", "vertices is corrupt")


def _corrupt_mesh_files(directory: Path, mug) -> dict[str, Path]:
    surface = trimesh.Trimesh(mug.mesh.vertices, mug.mesh.faces, process=False)
    lines = surface.export(file_type="obj").splitlines()
    vertex_lines = [i for i, line in enumerate(lines) if line.startswith("v ")]
    stl = surface.export(file_type="stl")
    header = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
        "property float x\nproperty float y\nproperty float z\n"
        "element face 10\nproperty list uchar int vertex_indices\nend_header\n"
    )
    contents = {
        "truncated.obj": "\n".join(lines[: vertex_lines[len(vertex_lines) * 3 // 4]]).encode(),
        "garbage.obj": b"hello\nthis is not\x00 a mesh\n" * 20,
        "truncated.stl": stl[: len(stl) // 3],
        "random.stl": np.random.default_rng(0).bytes(5000),
        "huge.ply": header.encode() + bytes(1000),
        "empty.stl": b"",
    }
    for name, content in contents.items():
        (directory / name).write_bytes(content)
    return {name: directory / name for name in contents}


@pytest.mark.parametrize("command", ["segment", "grasp"])
def test_corrupt_mesh_files_exit_2_saying_truncated_or_malformed(capsys, tmp_path, mug, command):
    for name, path in _corrupt_mesh_files(tmp_path, mug).items():
        line = _refused(capsys, path, str(path), command=command)
        if name != "empty.stl":
            assert "truncated or malformed" in line and "no vertices" not in line, line


@pytest.mark.parametrize("factor", [1e37, 3e38])
def test_absurdly_large_meshes_exit_2(capsys, tmp_path, mug, factor):
    vertices = mug.mesh.vertices / np.abs(mug.mesh.vertices).max() * factor
    path = save_mesh(type(mug.mesh)(vertices, mug.mesh.faces), tmp_path / "absurd.ply")
    _refused(capsys, path, "outside the sane range", command="grasp")


def test_a_millimetre_file_read_as_metres_suggests_units_mm_and_loads_with_it(capsys, tmp_path, mug):
    path = save_mesh(scaled(mug.mesh, 1000.0), tmp_path / "mug_mm.ply")
    _refused(capsys, path, "--units mm")
    assert main(["segment", str(path), "--units", "mm", "--json"]) == 0
