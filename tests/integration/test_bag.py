"""Bags: what `gbc bag record` writes is a rosbag2 MCAP directory that reads back exactly."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")
import yaml
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from gbc_common.model import Contact, Grasp, GripperTranslation, ObjectMesh, Posture, Status
from gbc_ros import convert
from gbc_tools.bag import BagWriter, read_bag


def test_bag_roundtrip_of_pipeline_messages(tmp_path):
    mesh = ObjectMesh(np.random.default_rng(0).normal(size=(50, 3)), np.arange(60).reshape(-1, 3) % 50, "obj")
    grasp = Grasp(
        contacts=[Contact([0, 0, i], [1, 0, 0], i, i) for i in range(3)],
        force_closure=True,
        epsilon=0.02,
        handle_part=1,
        object_id="obj",
        hand_name="franka_hand",
        id="obj/0",
        grasp_posture=Posture(["j1", "j2"], [0.01, 0.01]),
        pre_grasp_approach=GripperTranslation([0, 0, -1], 0.1, 0.05),
    )
    mesh_msg = convert.mesh_to_msg(mesh, Header(frame_id="world"))
    grasp_msg = convert.grasp_to_msg(grasp, Header(frame_id="world"), Status())
    bag = tmp_path / "run"
    with BagWriter(bag) as writer:
        writer.write("gbc/mesh", "gbc_interfaces/msg/ObjectMesh", serialize_message(mesh_msg), 1_000)
        writer.write("gbc/grasp", "gbc_interfaces/msg/Grasp", serialize_message(grasp_msg), 2_000)
        grasps_msg = convert.grasp_list_to_msg([grasp, grasp], Header(frame_id="world"), Status())
        writer.write("gbc/grasps", "gbc_interfaces/msg/GraspList", serialize_message(grasps_msg), 3_000)
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == "mcap" and metadata["message_count"] == 3
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in metadata["topics_with_message_count"]}
    assert topics["/gbc/grasp"]["type"] == "gbc_interfaces/msg/Grasp"
    messages = list(read_bag(bag))
    assert [m.topic for m in messages] == ["gbc/mesh", "gbc/grasp", "gbc/grasps"]
    back_mesh = convert.mesh_from_msg(messages[0].decode())
    np.testing.assert_array_equal(back_mesh.faces, mesh.faces)
    back_grasp = convert.grasp_from_msg(messages[1].decode())
    assert back_grasp.force_closure and back_grasp.handle_part == 1 and len(back_grasp.contacts) == 3
    assert back_grasp.grasp_posture == grasp.grasp_posture and back_grasp.id == "obj/0"
    back_list = convert.grasp_list_from_msg(messages[2].decode())
    assert [g.hand_name for g in back_list] == ["franka_hand"] * 2
    assert next(iter(read_bag(bag, {"gbc/grasp"}))).stamp_ns == 2_000


def test_writer_refuses_to_overwrite(tmp_path):
    from gbc_common.errors import GbcError

    (tmp_path / "exists").mkdir()
    with pytest.raises(GbcError, match="exists"):
        BagWriter(tmp_path / "exists")
