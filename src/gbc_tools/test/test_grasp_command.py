"""`gbc grasp`: the whole offline pipeline through the command line, JSON checked exactly."""

import json

import numpy as np
import pytest

from gbc_common.geometry import face_normals
from gbc_common.meshio import load_mesh, save_mesh, scaled
from gbc_objects.catalog import default_shared_directory
from gbc_tools.cli import main

HAMMER = default_shared_directory() / "hammer.ply"
pytestmark = pytest.mark.skipif(not HAMMER.is_file(), reason="shared meshes not available")


def _run(capsys, *arguments):
    code = main(["grasp", str(HAMMER), "--json", "--time-budget", "5", *arguments])
    return code, json.loads(capsys.readouterr().out)


def test_grasp_json_reports_a_verified_grasp_on_the_handle(capsys):
    code, payload = _run(capsys, "--fingers", "4", "--mu", "0.5")
    assert code == 0 and payload["success"] and payload["force_closure"]
    mesh = load_mesh(HAMMER)
    labels = np.array(payload["face_labels"])
    assert labels.shape == (mesh.face_count,)
    assert len(payload["contacts"]) == 4 and payload["mu"] == 0.5
    normals = face_normals(mesh)
    for contact in payload["contacts"]:
        assert labels[contact["face"]] == payload["handle_part"]
        np.testing.assert_allclose(contact["normal"], normals[contact["face"]], atol=1e-9)
    assert payload["normal_convention"] == "outward"
    assert payload["epsilon"] > 0 and 0 < payload["basis_quality"] <= 1
    assert set(payload["timings"]) >= {"segmentation", "superquadric", "handle", "grasp", "total"}


def test_grasp_positions_come_back_in_input_units(capsys, tmp_path):
    mesh = load_mesh(HAMMER)
    in_millimetres = save_mesh(scaled(mesh, 1000.0), tmp_path / "hammer_mm.ply")
    _, metres = _run(capsys)
    code = main(["grasp", str(in_millimetres), "--units", "mm", "--json", "--time-budget", "5"])
    millimetres = json.loads(capsys.readouterr().out)
    assert code == 0 and metres["success"] and millimetres["success"]
    assert millimetres["handle_part"] == metres["handle_part"]
    for mm, m in zip(millimetres["contacts"], metres["contacts"], strict=True):
        assert mm["face"] == m["face"]
        np.testing.assert_allclose(mm["position"], 1000.0 * np.array(m["position"]), rtol=1e-6)
        # PLY stores float32 coordinates: thin faces' normals move by ~1e-7.
        np.testing.assert_allclose(mm["normal"], m["normal"], atol=1e-5)
    assert millimetres["epsilon"] == pytest.approx(metres["epsilon"], rel=1e-4)


def test_bad_fingers_give_a_clear_failure(capsys):
    code, payload = _run(capsys, "--fingers", "2")
    assert code == 2 and not payload["success"]  # a parameter error: the caller's to fix
    assert payload["code"] == "INVALID_PARAMETER" and "fingers" in payload["message"]
    assert payload["contacts"] == [] and payload["force_closure"] is False


def test_grasps_list_carries_every_field_of_the_best_grasp(capsys):
    code, payload = _run(capsys)
    assert code == 0 and payload["hand_name"] == "none" and len(payload["grasps"]) == 1
    best = payload["grasps"][0]
    assert set(best) >= {
        "id", "hand_name", "grasp_pose", "pre_grasp_posture", "grasp_posture", "pre_grasp_approach",
        "post_grasp_retreat", "max_contact_force", "contacts", "epsilon", "grasp_quality",
    }
    assert best["contacts"] == payload["contacts"] and best["epsilon"] == payload["epsilon"]
    # Point contacts: no posture, and the pose is the contacts' centroid.
    assert best["grasp_posture"] == {"joint_names": [], "positions": []}
    centroid = np.mean([c["position"] for c in best["contacts"]], axis=0)
    np.testing.assert_allclose(best["grasp_pose"]["position"], centroid, atol=1e-12)
    assert best["grasp_pose"]["quaternion"] == [0.0, 0.0, 0.0, 1.0]


def test_unknown_hand_fails_at_once_naming_the_known_hands(capsys):
    code, payload = _run(capsys, "--hand", "no_such_hand")
    assert code == 2 and payload["code"] == "INVALID_PARAMETER"
    assert "unknown hand 'no_such_hand'" in payload["message"] and "franka_hand" in payload["message"]
    assert payload["grasps"] == [] and "segmentation" not in payload["timings"]
