"""`gbc objects` through the command-line entry point: listing, JSON, units, export."""

from __future__ import annotations

import json

import numpy as np

from gbc_common.meshio import load_labelled, load_mesh
from gbc_objects import catalog, default_shared_directory, make_object
from gbc_tools.cli import main


def test_cli_export_round_trip(tmp_path, capsys):
    args = ["objects", "--name", "mug", "spoon", "--vertices", "1725", "--seed", "4",
            "--export", str(tmp_path), "--format", "npz", "ply"]
    assert main(args) == 0
    for name in ("mug", "spoon"):
        original = make_object(name, 4, 1725)
        loaded = load_labelled(tmp_path / f"{name}_4.npz")
        np.testing.assert_allclose(loaded.mesh.vertices, original.mesh.vertices)
        np.testing.assert_array_equal(loaded.mesh.faces, original.mesh.faces)
        np.testing.assert_array_equal(loaded.face_part, original.face_part)
        assert loaded.part_names == original.part_names
        assert loaded.handle_parts == original.handle_parts
        ply = load_mesh(tmp_path / f"{name}_4.ply")
        np.testing.assert_allclose(ply.vertices, original.mesh.vertices, atol=1e-12)
        np.testing.assert_array_equal(ply.faces, original.mesh.faces)
    assert "mug" in capsys.readouterr().out


def test_cli_json_listing_and_millimetres(tmp_path, capsys):
    assert main(["objects", "--json", "--no-shared", "--vertices", "629"]) == 0
    rows = json.loads(capsys.readouterr().out)["objects"]
    assert [row["name"] for row in rows] == catalog()
    for row in rows:
        assert abs(row["vertices"] - 629) <= 63 and row["handle_parts"]
        assert set(row["handle_parts"]) <= set(row["parts"])
    assert main(["objects", "--name", "bottle", "--units", "mm", "--json",
                 "--export", str(tmp_path), "--format", "stl"]) == 0
    row = json.loads(capsys.readouterr().out)["objects"][0]
    metres = np.ptp(make_object("bottle").mesh.vertices, axis=0)
    np.testing.assert_allclose(row["extent"], metres * 1000.0)
    stl = load_mesh(tmp_path / "bottle_0.stl")
    np.testing.assert_allclose(np.ptp(stl.vertices, axis=0), metres * 1000.0, rtol=1e-5)
    assert main(["objects", "--name", "teacup"]) == 2
    if default_shared_directory().is_dir():
        assert main(["objects", "--json", "--name", "shared:hammer"]) == 0
        row = json.loads(capsys.readouterr().out)["objects"][0]
        assert row["source"] == "shared" and row["handle_parts"] == ["hammerhandle"]
