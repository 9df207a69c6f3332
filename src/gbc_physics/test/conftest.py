"""The box and the Franka Hand grasps on it that the physics tests share."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from gbc_common.model import Contact, Grasp, GripperTranslation, ObjectMesh, Pose, Posture
from gbc_hands.catalog import load_hand

HALF = np.array([0.02, 0.02, 0.05])  # box half extents, m
TCP_DEPTH = 0.1034  # franka_hand tcp along its approach axis
GRASP_HEIGHT = 0.03  # the pads close this far above the box's centre


@pytest.fixture(scope="session")
def box() -> ObjectMesh:
    mesh = trimesh.creation.box(2 * HALF)
    return ObjectMesh(mesh.vertices, mesh.faces, object_id="box")


def make_pinch(opening: float = HALF[1], sideways: float = 0.0) -> Grasp:
    """The Franka Hand from above, its fingers closing along y on the box's +-y faces;
    `opening` is each finger's distance from the centre, `sideways` shifts the wrist in y."""
    hand = load_hand("franka_hand")
    rotation = np.diag([1.0, -1.0, -1.0])  # approach (wrist z) points down
    position = np.array([0.0, sideways, GRASP_HEIGHT + TCP_DEPTH])
    joints = list(hand.spec.actuated_joints)
    contacts = [
        Contact([0.0, -HALF[1], GRASP_HEIGHT], [0.0, -1.0, 0.0], finger=0),
        Contact([0.0, HALF[1], GRASP_HEIGHT], [0.0, 1.0, 0.0], finger=1),
    ]
    return Grasp(
        contacts=contacts, force_closure=True, object_id="box", hand_name="franka_hand", id="box/0",
        grasp_pose=Pose(position, Rotation.from_matrix(rotation).as_quat()),
        pre_grasp_posture=Posture(joints, [0.04]),
        grasp_posture=Posture(joints, [float(opening)]),
        pre_grasp_approach=GripperTranslation([0.0, 0.0, -1.0], 0.10, 0.05),
        post_grasp_retreat=GripperTranslation([0.0, 0.0, 1.0], 0.10, 0.05),
    )


@pytest.fixture(scope="session")
def pinch():
    return make_pinch


@pytest.fixture(scope="session")
def half() -> np.ndarray:
    return HALF
