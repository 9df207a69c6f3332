"""`gbc fit --surfaces`: each part's fitted surface as a PLY in the input's frame and units."""

import json

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from gbc_common.meshio import save_mesh, scaled
from gbc_objects.catalog import make_object
from gbc_tools.cli import main


def test_surfaces_lie_on_their_parts_in_input_units(capsys, tmp_path):
    labelled = make_object("mug", 0)
    path = save_mesh(scaled(labelled.mesh, 1000.0), tmp_path / "mug_mm.ply")
    code = main(["fit", str(path), "--units", "mm", "--json", "--surfaces", str(tmp_path / "out")])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    labels = np.array(payload["face_labels"])
    vertices = labelled.mesh.vertices * 1000.0  # the input's frame and millimetres
    assert len(payload["surfaces"]) == len(payload["parts"]) >= 2
    for part, surface_path in zip(payload["parts"], payload["surfaces"], strict=True):
        surface = trimesh.load(surface_path, process=False)
        assert surface_path.endswith(f"part_{part['label']}.ply")
        assert surface.is_watertight
        part_vertices = vertices[np.unique(labelled.mesh.faces[labels == part["label"]])]
        diagonal = np.linalg.norm(np.ptp(part_vertices, axis=0))
        # Distances from the part's own vertices to points sampled on the written surface:
        # an independent check of pose, scale, taper and bend together.
        samples = trimesh.sample.sample_surface_even(surface, 20000, seed=0)[0]
        distances = cKDTree(samples).query(part_vertices)[0]
        assert np.median(distances) < 0.05 * diagonal, (part["model_class"], np.median(distances))
    classes = {part["model_class"] for part in payload["parts"]}
    assert "bent_cylinder" in classes  # the handle


def test_bad_surface_resolution_is_refused_before_any_work(capsys, tmp_path):
    path = save_mesh(make_object("mug", 0).mesh, tmp_path / "mug.ply")
    code = main(["fit", str(path), "--surfaces", str(tmp_path / "out"), "--surface-resolution", "2"])
    assert code == 2
    assert "--surface-resolution must be >= 3" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
