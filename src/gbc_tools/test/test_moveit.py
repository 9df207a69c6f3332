"""The moveit_msgs/Grasp adapter, against a stand-in class shaped like moveit_msgs/Grasp
(moveit_msgs is not installed here)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

pytest.importorskip("gbc_interfaces.msg")

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from gbc_common import model
from gbc_common.errors import ErrorCode, GbcError
from gbc_ros import convert
from gbc_tools import moveit


@dataclass
class GripperTranslation:  # moveit_msgs/GripperTranslation
    direction: Vector3Stamped = field(default_factory=Vector3Stamped)
    desired_distance: float = 0.0
    min_distance: float = 0.0


@dataclass
class MoveItGrasp:  # moveit_msgs/Grasp, field for field
    id: str = ""
    pre_grasp_posture: JointTrajectory = field(default_factory=JointTrajectory)
    grasp_posture: JointTrajectory = field(default_factory=JointTrajectory)
    grasp_pose: PoseStamped = field(default_factory=PoseStamped)
    grasp_quality: float = 0.0
    pre_grasp_approach: GripperTranslation = field(default_factory=GripperTranslation)
    post_grasp_retreat: GripperTranslation = field(default_factory=GripperTranslation)
    post_place_retreat: GripperTranslation = field(default_factory=GripperTranslation)
    max_contact_force: float = 0.0
    allowed_touch_objects: list[str] = field(default_factory=list)


def hand_grasp_msg():
    grasp = model.Grasp(
        contacts=[model.Contact([0.01, 0, 0], [1, 0, 0], 0, 3),
                  model.Contact([-0.01, 0, 0], [-1, 0, 0], 1, 7)],
        friction_coefficient=0.5, cone_edges=8, force_closure=True, basis_quality=0.1, epsilon=0.05,
        grasp_quality=0.05, handle_part=1, object_id="mug_1", hand_name="franka_hand", id="mug_1/0",
        grasp_pose=model.Pose([0.1, 0.2, 0.3], [0, 0, math.sin(0.4), math.cos(0.4)]),
        pre_grasp_posture=model.Posture(["panda_finger_joint1"], [0.04]),
        grasp_posture=model.Posture(["panda_finger_joint1"], [0.012]),
        pre_grasp_approach=model.GripperTranslation([0, 0, -1], 0.1, 0.05),
        post_grasp_retreat=model.GripperTranslation([0, 0, 1], 0.15, 0.08),
        max_contact_force=20.0, contact_model="soft",
    )
    return convert.grasp_to_msg(grasp, Header(frame_id="world"), model.Status())


def test_every_executable_field_is_copied():
    msg = hand_grasp_msg()
    out = moveit.to_moveit_grasp(msg, MoveItGrasp)
    assert out.id == "mug_1/0" and out.grasp_quality == pytest.approx(0.05)
    assert out.grasp_pose.header.frame_id == "world"
    assert out.grasp_pose.pose.position.y == pytest.approx(0.2)
    assert out.grasp_pose.pose.orientation.w == pytest.approx(math.cos(0.4))
    assert out.pre_grasp_posture.joint_names == ["panda_finger_joint1"]
    assert list(out.pre_grasp_posture.points[0].positions) == [0.04]
    assert list(out.grasp_posture.points[0].positions) == [0.012]
    assert out.grasp_posture.header.frame_id == "world"
    approach, retreat = out.pre_grasp_approach, out.post_grasp_retreat
    assert approach.direction.header.frame_id == "world" and approach.direction.vector.z == -1.0
    assert approach.desired_distance == pytest.approx(0.1) and approach.min_distance == pytest.approx(0.05)
    assert retreat.direction.vector.z == 1.0 and retreat.desired_distance == pytest.approx(0.15)
    assert out.max_contact_force == pytest.approx(20.0)
    assert out.allowed_touch_objects == ["mug_1"]
    assert out.post_place_retreat.desired_distance == 0.0  # GBC plans no place
    # A copy, not a view: changing the MoveIt grasp leaves the GBC message as it was.
    out.grasp_pose.pose.position.x = 9.0
    assert msg.grasp_pose.pose.position.x == pytest.approx(0.1)


def test_ranked_list_keeps_its_order_and_touch_objects_can_be_named():
    first, second = hand_grasp_msg(), hand_grasp_msg()
    second.id = "mug_1/1"
    assert [g.id for g in moveit.to_moveit_grasps([first, second], MoveItGrasp)] == ["mug_1/0", "mug_1/1"]
    out = moveit.to_moveit_grasp(first, MoveItGrasp, allowed_touch_objects=["scene_mug"])
    assert out.allowed_touch_objects == ["scene_mug"]


def test_a_failure_is_not_converted():
    status = model.Status.failure(GbcError(ErrorCode.HAND_UNREACHABLE, "no reach"))
    failed = convert.grasp_to_msg(None, Header(frame_id="world"), status, object_id="mug_1")
    with pytest.raises(ValueError, match="no reach"):
        moveit.to_moveit_grasp(failed, MoveItGrasp)


def test_without_moveit_msgs_the_error_names_the_package(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_moveit(name, *args, **kwargs):
        if name.startswith("moveit_msgs"):
            raise ModuleNotFoundError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_moveit)
    with pytest.raises(ImportError, match="ros-jazzy-moveit-msgs"):
        moveit.to_moveit_grasp(hand_grasp_msg())
