"""Hostile inputs for reliability tests and the reliability benchmark: shapes and files
that a loader or a stage must survive or refuse by name (hundreds of parts, triangle soup,
inverted winding, broken or lying files, absurd scales), built deterministically from a seed.

- `fragmented_mug(fragments, seed)`: a library mug plus that many small floating
  tetrahedra around it (each one a part: hundreds of parts).
- `triangle_soup(faces, seed)`: unconnected random triangles in a 10 cm box.
- `inside_out(mesh)`: every face's winding reversed (normals point in).
- `small_sphere(index)`: a 42-vertex sphere, quick through every stage (bursts).
- `broken_npz_files(directory, mesh)`, `corrupt_mesh_files(directory, mesh)`,
  `absurd_scale_files(directory, mesh)`: files each of which a loader or the pipeline
  must refuse with a message naming the problem.

The hostile PointCloud2 messages, which need ROS, are `gbc_tools.hostile_clouds`.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from gbc_common.model import ObjectMesh

_TETRAHEDRON_FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def fragmented_mug(fragments: int = 500, seed: int = 0, target_vertices: int = 900) -> ObjectMesh:
    """A mug with `fragments` tiny tetrahedra (1-3 mm) floating within 5 cm of it."""
    from gbc_objects import make_object

    mug = make_object("mug", seed=seed, target_vertices=target_vertices).mesh
    rng = np.random.default_rng(seed)
    low, high = mug.vertices.min(axis=0) - 0.05, mug.vertices.max(axis=0) + 0.05
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    vertices, faces = [mug.vertices], [mug.faces]
    offset = mug.vertex_count
    for _ in range(fragments):
        size = rng.uniform(0.001, 0.003)
        vertices.append(rng.uniform(low, high) + size * corners)
        faces.append(_TETRAHEDRON_FACES + offset)
        offset += 4
    return ObjectMesh(np.vstack(vertices), np.vstack(faces), object_id=f"fragmented_mug_{fragments}")


def triangle_soup(faces: int = 3922, seed: int = 0) -> ObjectMesh:
    """`faces` unconnected random triangles, each about 5 mm, in a 10 cm box."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0.0, 0.1, size=(faces, 1, 3))
    corners = centres + rng.normal(scale=0.003, size=(faces, 3, 3))
    return ObjectMesh(
        corners.reshape(-1, 3), np.arange(3 * faces).reshape(-1, 3), object_id=f"triangle_soup_{faces}"
    )


def inside_out(mesh: ObjectMesh) -> ObjectMesh:
    """The same mesh with every face's winding reversed; face order kept."""
    return ObjectMesh(mesh.vertices, mesh.faces[:, ::-1], f"{mesh.object_id}_inside_out", mesh.frame_id)


def _labelled_arrays(mesh: ObjectMesh) -> dict[str, np.ndarray]:
    return {
        "vertices": mesh.vertices,
        "faces": mesh.faces.astype(np.int32),
        "face_part": np.zeros(mesh.face_count, dtype=np.int32),
        "part_names": np.array(["body"]),
        "handle_parts": np.array(["body"]),
    }


def broken_npz_files(directory: Path, mesh: ObjectMesh) -> dict[str, Path]:
    """Labelled NPZ files, each broken in one way; name -> path."""
    directory.mkdir(parents=True, exist_ok=True)
    good = _labelled_arrays(mesh)
    variants = {
        "pickled object array": {**good, "vertices": np.array([object()] * 3, dtype=object)},
        "vertices of shape (10, 2)": {**good, "vertices": np.zeros((10, 2))},
        "string vertices": {**good, "vertices": np.array([["a", "b", "c"]] * 10)},
        "faces of shape (10, 4)": {**good, "faces": np.zeros((10, 4), dtype=np.int32)},
        "float faces": {**good, "faces": good["faces"] + 0.5},
        "missing faces": {k: v for k, v in good.items() if k != "faces"},
        "face_part too short": {**good, "face_part": np.zeros(3, dtype=np.int32)},
        "unknown handle part": {**good, "handle_parts": np.array(["spout"])},
    }
    paths = {}
    for index, (name, arrays) in enumerate(variants.items()):
        path = directory / f"broken_{index}.npz"
        _save(path, arrays)
        paths[name] = path
    corrupt = directory / "corrupt_zip.npz"
    good_path = directory / "good.npz"
    np.savez(good_path, **good)
    data = good_path.read_bytes()
    corrupt.write_bytes(data[: len(data) // 2])
    paths["corrupt zip (truncated)"] = corrupt
    not_zip = directory / "not_a_zip.npz"
    not_zip.write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    paths["garbage with a zip signature"] = not_zip
    return paths


def _save(path: Path, arrays: dict[str, np.ndarray]) -> None:
    # np.savez pickles object arrays; write through zipfile so every variant is kept as is.
    with zipfile.ZipFile(path, "w") as archive:
        for key, value in arrays.items():
            with archive.open(f"{key}.npy", "w") as handle:
                np.lib.format.write_array(handle, np.asanyarray(value), allow_pickle=True)


def corrupt_mesh_files(directory: Path, mesh: ObjectMesh) -> dict[str, Path]:
    """Mesh files that are truncated, garbage or lie in their header; name -> path."""
    import trimesh

    directory.mkdir(parents=True, exist_ok=True)
    surface = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    paths = {}
    obj_text = surface.export(file_type="obj")
    lines = obj_text.splitlines()
    vertex_lines = [i for i, line in enumerate(lines) if line.startswith("v ")]
    cut = vertex_lines[len(vertex_lines) * 3 // 4]
    paths["OBJ truncated among its vertex lines"] = _write(
        directory / "truncated.obj", "\n".join(lines[:cut])
    )
    paths["OBJ of garbage text"] = _write(directory / "garbage.obj", "hello\nthis is not\x00 a mesh\n" * 20)
    stl = surface.export(file_type="stl")
    paths["binary STL truncated"] = _write(directory / "truncated.stl", stl[: len(stl) // 3])
    paths["STL of random bytes"] = _write(directory / "random.stl", np.random.default_rng(0).bytes(5000))
    header = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
    header += "property float x\nproperty float y\nproperty float z\n"
    header += "element face 10\nproperty list uchar int vertex_indices\nend_header\n"
    paths["PLY claiming 10^12 vertices"] = _write(directory / "huge.ply", header.encode() + bytes(1000))
    paths["empty file"] = _write(directory / "empty.stl", b"")
    return paths


def _write(path: Path, content: str | bytes) -> Path:
    if isinstance(content, str):
        path.write_text(content)
    else:
        path.write_bytes(content)
    return path


def absurd_scale_files(directory: Path, mesh: ObjectMesh) -> dict[str, Path]:
    """The mesh scaled to finite but absurd sizes (1e37 m, 3e38 m), as PLY; name -> path."""
    from gbc_common.meshio import save_mesh

    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for label, factor in (("1e37", 1e37), ("3e38", 3e38)):
        scaled = ObjectMesh(mesh.vertices / np.abs(mesh.vertices).max() * factor, mesh.faces)
        paths[f"coordinates of {label} m"] = save_mesh(scaled, directory / f"scale_{label}.ply")
    return paths


def small_sphere(index: int) -> ObjectMesh:
    """A 42-vertex icosphere of radius 3 cm (+0.1 mm per index), id `sphere_<index>`."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.03 + 0.0001 * index)
    return ObjectMesh(sphere.vertices, sphere.faces, object_id=f"sphere_{index}")
