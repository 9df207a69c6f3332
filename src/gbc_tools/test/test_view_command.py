"""`gbc view DEPTH`: one depth image (as a driver writes it) to a grasp for each object."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from PIL import Image

from gbc_common.camera import CameraIntrinsics, look_at
from gbc_objects import make_object
from gbc_objects.views import DepthNoise, render_view, scene_layout
from gbc_tools.cli import main

CAMERA = CameraIntrinsics.from_fov(320, 240, 58.0)


@pytest.fixture(scope="module")
def two_objects(tmp_path_factory):
    """A mug and a hammer on a table, as a 16-bit millimetre PNG and its calibration YAML."""
    folder = tmp_path_factory.mktemp("view")
    objects = [make_object("mug", seed=101), make_object("hammer", seed=101)]
    placed = scene_layout([o.mesh for o in objects], np.random.default_rng(2))
    pose = look_at(np.array([0.0, -0.55, 0.5]), np.array([0.0, 0.0, 0.04]))
    view = render_view([(v, o.mesh.faces) for v, o in zip(placed, objects, strict=True)], pose, CAMERA,
                       DepthNoise(), np.random.default_rng(5))
    millimetres = np.nan_to_num(np.round(view.depth * 1000.0), nan=0.0).astype(np.uint16)
    Image.fromarray(millimetres).save(folder / "table.png")
    info = {"image_width": CAMERA.width, "image_height": CAMERA.height,
            "camera_matrix": {"rows": 3, "cols": 3, "data": CAMERA.matrix.reshape(-1).tolist()}}
    (folder / "camera.yaml").write_text(yaml.safe_dump(info))
    return folder, view


def test_each_object_gets_its_own_answer_in_the_camera_frame(two_objects, capsys) -> None:
    folder, view = two_objects
    code = main(["view", str(folder / "table.png"), "--camera-info", str(folder / "camera.yaml"),
                 "--json", "--png", str(folder / "out.png")])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    assert payload["view_id"] == "table"
    assert len({int(k) for k in np.unique(view.object_index) if k >= 0}) == 2
    assert [o["object_id"] for o in payload["objects"]] == ["table/object_0", "table/object_1"]
    for entry in payload["objects"]:
        assert entry["seen_points"] > 500
        assert entry["code"] in ("OK", "HAND_APERTURE", "HAND_COLLISION", "HAND_UNREACHABLE")
        for grasp in entry["grasps"]:
            # Contacts in the optical frame: in front of the camera, inside its view.
            for contact in grasp["contacts"]:
                assert isinstance(contact["seen"], bool)
                x, y, z = contact["position"]
                assert abs(y / z * CAMERA.fy) < CAMERA.height
                assert z > 0.2 and abs(x / z * CAMERA.fx) < CAMERA.width
    # The table, in the camera's optical frame: its normal is the world's up seen from there.
    plane = np.array(payload["plane"])
    np.testing.assert_allclose(plane[:3], view.camera_pose[:3, :3].T @ [0.0, 0.0, 1.0], atol=0.02)
    assert plane[3] == pytest.approx(view.camera_pose[2, 3], abs=0.01)
    assert (folder / "out.png").stat().st_size > 10_000


def test_a_missing_or_mismatched_camera_is_refused_by_name(two_objects, capsys) -> None:
    folder, _ = two_objects
    assert main(["view", str(folder / "table.png")]) != 0
    assert "--camera-info" in capsys.readouterr().err
    (folder / "small.yaml").write_text(yaml.safe_dump(
        {"image_width": 64, "image_height": 48, "camera_matrix": {"data": [50, 0, 32, 0, 50, 24, 0, 0, 1]}}))
    assert main(["view", str(folder / "table.png"), "--camera-info", str(folder / "small.yaml")]) != 0
    assert "the depth image is 320x240, the camera 64x48" in capsys.readouterr().err
    np.save(folder / "rgb.npy", np.zeros((4, 4, 3), dtype=np.uint8))
    assert main(["view", str(folder / "rgb.npy"), "--intrinsics", "50", "50", "2", "2"]) != 0
    assert "one channel" in capsys.readouterr().err
