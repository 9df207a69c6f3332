"""Mesh files that are truncated, garbage or lie in their header are refused with
INVALID_INPUT saying so, before any parser allocates for a count the file cannot hold;
sound files of every format still load with their faces in file order."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import load_mesh, save_mesh
from gbc_common.model import ObjectMesh
from gbc_objects import make_object

MALFORMED = "truncated or malformed"


@pytest.fixture(scope="module")
def mug() -> ObjectMesh:
    return make_object("mug", target_vertices=700).mesh


def _refused(path, *phrases: str) -> str:
    with pytest.raises(GbcError) as error:
        load_mesh(path)
    message = str(error.value)
    assert error.value.code is ErrorCode.INVALID_INPUT
    assert str(path) in message and "\n" not in message
    for phrase in phrases:
        assert phrase in message, message
    return message


def _no_parsing(monkeypatch) -> None:
    """Fail the test if trimesh is asked to parse: the size check must come first."""

    def parse(*args, **kwargs):
        raise AssertionError("the parser ran on a file whose header was already impossible")

    monkeypatch.setattr(trimesh, "load", parse)


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".stl", ".off", ".glb"])
def test_sound_files_of_every_format_load_in_file_order(tmp_path, mug, suffix):
    loaded = load_mesh(save_mesh(mug, tmp_path / f"mug{suffix}"))
    assert loaded.face_count == mug.face_count
    # STL stores a vertex triple per face: compare the faces' corners, in order.
    np.testing.assert_allclose(loaded.vertices[loaded.faces], mug.vertices[mug.faces], atol=1e-6)


@pytest.mark.parametrize("encoding", ["ascii", "binary"])
def test_sound_ply_of_either_encoding_passes_the_header_check(tmp_path, mug, encoding):
    path = tmp_path / f"mug_{encoding}.ply"
    path.write_bytes(trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(
        file_type="ply", encoding=encoding))
    assert load_mesh(path).face_count == mug.face_count


def test_ascii_stl_and_binary_stl_whose_comment_says_solid_load(tmp_path, mug):
    surface = trimesh.Trimesh(mug.vertices, mug.faces, process=False)
    ascii_path = tmp_path / "ascii.stl"
    ascii_path.write_text(surface.export(file_type="stl_ascii"))
    assert load_mesh(ascii_path).face_count == mug.face_count
    binary = bytearray(surface.export(file_type="stl"))
    binary[:20] = b"solid made by a tool"
    solid_path = tmp_path / "solid_comment.stl"
    solid_path.write_bytes(bytes(binary))
    assert load_mesh(solid_path).face_count == mug.face_count


def test_obj_truncated_among_its_vertex_lines_is_reported_truncated(tmp_path, mug):
    lines = trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(
        file_type="obj").splitlines()
    vertex_lines = [i for i, line in enumerate(lines) if line.startswith("v ")]
    path = tmp_path / "truncated.obj"
    path.write_text("\n".join(lines[: vertex_lines[len(vertex_lines) * 3 // 4]]))
    message = _refused(path, "no triangles could be read", MALFORMED)
    assert "no vertices" not in message


def test_garbage_obj_is_malformed(tmp_path):
    path = tmp_path / "garbage.obj"
    path.write_text("hello\nthis is not\x00 a mesh\n" * 20)
    _refused(path, "no triangles could be read", MALFORMED)


def test_ply_claiming_a_trillion_vertices_is_refused_before_parsing(tmp_path, monkeypatch):
    header = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
        "property float x\nproperty float y\nproperty float z\n"
        "element face 10\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path = tmp_path / "huge.ply"
    path.write_bytes(header.encode() + bytes(1000))
    _no_parsing(monkeypatch)
    _refused(path, "vertex 1000000000000", "1000 bytes follow the header", MALFORMED)


def test_ascii_ply_claiming_more_faces_than_it_holds_is_refused_before_parsing(
    tmp_path, mug, monkeypatch
):
    text = trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(
        file_type="ply", encoding="ascii").decode()
    path = tmp_path / "huge_faces.ply"
    path.write_text(text.replace(f"element face {mug.face_count}", "element face 1000000000000"))
    _no_parsing(monkeypatch)
    _refused(path, "face 1000000000000", MALFORMED)


def test_truncated_ply_is_malformed(tmp_path, mug):
    data = trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(file_type="ply")
    path = tmp_path / "truncated.ply"
    path.write_bytes(data[: len(data) // 2])
    _refused(path, MALFORMED)


@pytest.mark.parametrize("line", ["element vertex many", "property float", "property quad x"])
def test_ply_with_a_bad_header_line_is_malformed(tmp_path, line):
    path = tmp_path / "bad_header.ply"
    path.write_text(f"ply\nformat ascii 1.0\nelement vertex 3\n{line}\nend_header\n0 0 0\n")
    _refused(path, "bad PLY header line", MALFORMED)


def test_binary_stl_with_fewer_triangles_than_its_count_is_refused_before_parsing(
    tmp_path, mug, monkeypatch
):
    data = trimesh.Trimesh(mug.vertices, mug.faces, process=False).export(file_type="stl")
    path = tmp_path / "truncated.stl"
    path.write_bytes(data[: len(data) // 3])
    _no_parsing(monkeypatch)
    _refused(path, f"declares {mug.face_count} triangles", MALFORMED)


def test_stl_of_random_bytes_is_refused_before_parsing(tmp_path, monkeypatch):
    path = tmp_path / "random.stl"
    path.write_bytes(np.random.default_rng(0).bytes(5000))
    _no_parsing(monkeypatch)
    _refused(path, "triangles", MALFORMED)


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".obj", ".off"])
def test_empty_files_are_named_empty(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    _refused(path, "the file is empty")


@pytest.mark.parametrize("suffix", [".off", ".glb"])
def test_truncated_off_and_glb_are_malformed(tmp_path, mug, suffix):
    data = save_mesh(mug, tmp_path / f"mug{suffix}").read_bytes()
    path = tmp_path / f"truncated{suffix}"
    path.write_bytes(data[: len(data) // 2])
    _refused(path, MALFORMED)


def test_bad_indices_and_nan_coordinates_in_a_file_are_input_errors(tmp_path):
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n")
    _refused(path, MALFORMED)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 4\n")
    _refused(path, "NaN or inf", MALFORMED)
