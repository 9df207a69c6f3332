"""Size limits and absurd counts are refused on what a mesh file's header declares, before
its body is parsed: PLY, OFF and binary STL headers, GLB accessors, NPZ array headers."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from hostile_inputs import (
    HUGE_COUNT_FILES,
    HUGE_GLB_KINDS,
    TETRA_FACES,
    TETRA_VERTICES,
    glb_bytes,
    glb_parts,
    huge_glb,
    npy_header,
    valid_file,
)

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.mesh_headers import SizeLimits
from gbc_common.meshio import load_mesh
from gbc_segmentation import SegmentationParams

LIMIT = SegmentationParams().max_vertices
LIMITS = SizeLimits(SegmentationParams().max_vertices, SegmentationParams().max_faces)


@pytest.fixture
def no_parsing(monkeypatch):
    """Fails the test if a mesh parser runs (trimesh.load, or numpy reading an NPZ array)."""
    import trimesh

    def parse(*args, **kwargs):
        raise AssertionError("the body was parsed")

    monkeypatch.setattr(trimesh, "load", parse)
    monkeypatch.setattr(np.lib.format, "read_array", parse)


def _refusal(path, limits=LIMITS) -> str:
    with pytest.raises(GbcError) as error:
        load_mesh(path, limits=limits)
    assert error.value.code is ErrorCode.INVALID_INPUT
    assert "\n" not in str(error.value) and str(path) in str(error.value)
    return str(error.value)


def _ply_header(vertices: int, faces: int) -> bytes:
    return (f"ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {faces}\nproperty list uchar int vertex_indices\nend_header\n").encode()


def _with_body(path, header: bytes, body_bytes: int):
    """`header` then `body_bytes` zero bytes (a sparse file: nothing is written for them),
    so the declared counts fit the file and only the limits can refuse it."""
    with open(path, "wb") as file:
        file.write(header)
        file.truncate(len(header) + body_bytes)
    return path


def test_a_ply_header_over_max_vertices_is_refused_naming_the_limit_unread(tmp_path, no_parsing):
    path = _with_body(tmp_path / "over.ply", _ply_header(LIMIT + 1, 1), 12 * (LIMIT + 1) + 13)
    message = _refusal(path)
    assert f"declares {LIMIT + 1} vertices" in message
    assert f"segmentation.max_vertices = {LIMIT}" in message


def test_a_ply_header_over_max_faces_is_refused_naming_it(tmp_path, no_parsing):
    path = _with_body(tmp_path / "faces.ply", _ply_header(3, LIMITS.max_faces + 1),
                      36 + 13 * (LIMITS.max_faces + 1))
    assert f"segmentation.max_faces = {LIMITS.max_faces}" in _refusal(path)


def test_an_off_count_line_over_the_limit_is_refused_unread(tmp_path, no_parsing):
    path = _with_body(tmp_path / "over.off", f"# a comment\nOFF\n{LIMIT + 1} 4 0\n".encode(),
                      8 * (LIMIT + 1) + 64)
    assert "segmentation.max_vertices" in _refusal(path)


def test_a_binary_stl_count_over_the_limit_is_refused_unread(tmp_path, no_parsing):
    triangles = LIMIT // 3 + 1  # each triangle keeps its own 3 vertices
    path = _with_body(tmp_path / "over.stl", bytes(80) + triangles.to_bytes(4, "little"), 50 * triangles)
    assert f"declares {3 * triangles} vertices" in _refusal(path)


def test_glb_mesh_nodes_over_the_limit_are_refused_unread(tmp_path, no_parsing):
    document, binary = glb_parts(valid_file(".glb"))
    copies = LIMIT // 42 + 1  # each node placing the 42-vertex sphere is one more copy
    document["nodes"] = [{"mesh": 0} for _ in range(copies)]
    document["scenes"] = [{"nodes": list(range(copies))}]
    path = tmp_path / "copies.glb"
    path.write_bytes(glb_bytes(document, binary))
    assert f"declares {42 * copies} vertices" in _refusal(path)


def test_npz_vertices_declared_over_the_limit_are_refused_unread(tmp_path, no_parsing):
    path = tmp_path / "over.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("vertices.npy", npy_header("<f8", (LIMIT + 1, 3)))
        for key in ("faces", "face_part", "part_names", "handle_parts"):
            archive.writestr(f"{key}.npy", npy_header("<i4", (4,)))
    assert "segmentation.max_vertices" in _refusal(path)


def test_an_obj_over_the_limit_is_refused_after_parsing(tmp_path):
    path = tmp_path / "small.obj"
    path.write_bytes(valid_file(".obj"))
    assert "segmentation.max_vertices = 10" in _refusal(path, SizeLimits(max_vertices=10))


@pytest.mark.parametrize("kind", [".ply", ".ply-ascii", ".obj", ".stl", ".off", ".glb", ".npz"])
def test_a_sound_file_under_the_limits_loads(tmp_path, kind):
    path = tmp_path / f"sphere{kind.split('-')[0]}"
    path.write_bytes(valid_file(kind))
    mesh = load_mesh(path, limits=SizeLimits(max_vertices=42 if kind != ".stl" else 240, max_faces=80))
    assert mesh.face_count == 80


def test_glb_copies_of_a_mesh_are_counted(tmp_path):
    document, binary = glb_parts(valid_file(".glb"))
    document["nodes"] = [{"mesh": 0}, {"mesh": 0}]
    document["scenes"] = [{"nodes": [0, 1]}]
    path = tmp_path / "two.glb"
    path.write_bytes(glb_bytes(document, binary))
    assert load_mesh(path).vertex_count == 84
    assert "declares 84 vertices" in _refusal(path, SizeLimits(max_vertices=83))


@pytest.mark.parametrize("file", HUGE_COUNT_FILES, ids=[suffix for suffix, _ in HUGE_COUNT_FILES])
def test_headers_claiming_2_31_elements_are_refused_unread(tmp_path, no_parsing, file):
    suffix, data = file
    path = tmp_path / f"huge{suffix}"
    path.write_bytes(data)
    assert "truncated or malformed" in _refusal(path, None)


@pytest.mark.parametrize("kind", HUGE_GLB_KINDS)
def test_glb_counts_and_lengths_of_2_31_are_refused_unread(tmp_path, kind):
    suffix, data = huge_glb(kind)  # built before parsing is forbidden
    path = tmp_path / f"huge{suffix}"
    path.write_bytes(data)
    import trimesh

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(trimesh, "load", lambda *a, **k: pytest.fail("the body was parsed"))
        assert "truncated or malformed" in _refusal(path, None)


def test_a_glb_buffer_in_another_file_is_not_read(tmp_path, no_parsing):
    document, binary = glb_parts(valid_file(".glb"))
    document["buffers"][0]["uri"] = "../../etc/passwd"
    path = tmp_path / "external.glb"
    path.write_bytes(glb_bytes(document, binary))
    assert "URI" in _refusal(path, None)


def test_a_tetrahedron_glb_written_by_hand_loads(tmp_path):
    document = {
        "asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 1}, "indices": 0}]}],
        "accessors": [{"bufferView": 0, "componentType": 5125, "count": 12, "type": "SCALAR"},
                      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 48}],
        "buffers": [{"byteLength": 96}],
    }  # fmt: skip
    binary = TETRA_FACES.astype("<u4").tobytes() + TETRA_VERTICES.astype("<f4").tobytes()
    path = tmp_path / "tetra.glb"
    path.write_bytes(glb_bytes(document, binary))
    mesh = load_mesh(path, limits=SizeLimits(4, 4))
    np.testing.assert_array_equal(mesh.faces, TETRA_FACES)


def test_a_header_that_lies_about_its_file_is_malformed_whatever_the_limits(tmp_path, no_parsing):
    path = tmp_path / "lying.ply"
    path.write_bytes(_ply_header(LIMIT + 1, 1))  # no body at all
    message = _refusal(path)
    assert "bytes follow the header" in message and "max_vertices" not in message
