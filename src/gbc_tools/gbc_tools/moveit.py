"""gbc_interfaces/Grasp -> moveit_msgs/Grasp, for a MoveIt pick pipeline.

The executable fields of a GBC grasp are shaped field for field like moveit_msgs/Grasp, so
the adapter only copies them: id, pre_grasp_posture, grasp_posture, grasp_pose,
grasp_quality, pre_grasp_approach, post_grasp_retreat, max_contact_force, and
allowed_touch_objects = [object_id]. post_place_retreat stays empty (GBC plans no place).
Every pose and direction stays in the grasp's header.frame_id, which MoveIt resolves
through tf. moveit_msgs is imported only when no class is given, so this module loads
without MoveIt installed.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from typing import Any

MOVEIT_PACKAGE = "ros-jazzy-moveit-msgs"


def moveit_grasp_class() -> type:
    """moveit_msgs.msg.Grasp; ImportError naming the package to install when absent."""
    try:
        from moveit_msgs.msg import Grasp
    except ImportError as error:
        raise ImportError(
            f"moveit_msgs is not installed: `apt install {MOVEIT_PACKAGE}` (and source "
            "/opt/ros/jazzy/setup.bash), or pass grasp_class to to_moveit_grasp"
        ) from error
    return Grasp


def _copy_translation(source: Any, target: Any) -> None:
    """gbc_interfaces/GripperTranslation onto moveit_msgs/GripperTranslation (same fields)."""
    target.direction = copy.deepcopy(source.direction)
    target.desired_distance = float(source.desired_distance)
    target.min_distance = float(source.min_distance)


def to_moveit_grasp(
    grasp_msg: Any, grasp_class: type | None = None, allowed_touch_objects: list[str] | None = None
) -> Any:
    """A moveit_msgs/Grasp (or `grasp_class`, structured like it) of one GBC grasp.

    `allowed_touch_objects` defaults to [object_id]: the planning-scene id of the object is
    taken to be GBC's object_id; give the scene's id when it differs.
    """
    if grasp_msg.status.code != grasp_msg.status.OK:
        raise ValueError(f"grasp {grasp_msg.object_id!r} carries a failure: {grasp_msg.status.message}")
    cls = grasp_class if grasp_class is not None else moveit_grasp_class()
    out = cls()
    out.id = grasp_msg.id
    out.pre_grasp_posture = copy.deepcopy(grasp_msg.pre_grasp_posture)
    out.grasp_posture = copy.deepcopy(grasp_msg.grasp_posture)
    out.grasp_pose = copy.deepcopy(grasp_msg.grasp_pose)
    out.grasp_quality = float(grasp_msg.grasp_quality)
    _copy_translation(grasp_msg.pre_grasp_approach, out.pre_grasp_approach)
    _copy_translation(grasp_msg.post_grasp_retreat, out.post_grasp_retreat)
    out.max_contact_force = float(grasp_msg.max_contact_force)
    touch = allowed_touch_objects if allowed_touch_objects is not None else [grasp_msg.object_id]
    out.allowed_touch_objects = [name for name in touch if name]
    return out


def to_moveit_grasps(grasps: Iterable[Any], grasp_class: type | None = None) -> list[Any]:
    """Every grasp of a ranked list (a GraspList's `grasps`, or a PlanGrasp response's),
    best first; grasp_quality keeps the rank for a pipeline that sorts by it."""
    return [to_moveit_grasp(g, grasp_class) for g in grasps]
