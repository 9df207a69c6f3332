"""A hand's link meshes posed in the object's frame, for pictures and RViz markers."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from gbc_common.model import Grasp
from gbc_hands.catalog import NO_HAND, Hand, load_hand

MAX_FACES_PER_LINK = 1500  # enough to recognise the hand; markers and PNGs stay light


def wrist_matrix(position: np.ndarray, orientation_xyzw: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(orientation_xyzw).as_matrix()
    pose[:3, 3] = position
    return pose


def posed_links(hand: Hand, link_poses: dict[str, np.ndarray]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices, faces) of each link's collision mesh at its 4x4 pose, faces thinned to
    MAX_FACES_PER_LINK; links without geometry are left out."""
    meshes = []
    for link, pose in link_poses.items():
        mesh = hand.collider.meshes.get(link)
        if mesh is None:
            continue
        faces = mesh.faces[:: max(1, len(mesh.faces) // MAX_FACES_PER_LINK)]
        meshes.append((mesh.vertices @ pose[:3, :3].T + pose[:3, 3], faces))
    return meshes


def posed_hand(hand: Hand, wrist: np.ndarray, posture: np.ndarray,
               back_off: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices, faces) per link at `posture`, the wrist at `wrist` moved by `back_off`."""
    moved = wrist.copy()
    if back_off is not None:
        moved[:3, 3] += back_off
    poses = hand.model.link_poses(np.asarray(posture, dtype=np.float64))
    return posed_links(hand, {link: moved @ pose for link, pose in poses.items()})


def grasp_and_pre_grasp(grasp: Grasp) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """A hand grasp's hand posed at the grasp, then at its pre-grasp (open, backed off
    along the approach); [] for point contacts."""
    if grasp.hand_name in ("", NO_HAND) or not grasp.grasp_posture.positions:
        return []
    hand = load_hand(grasp.hand_name)
    wrist = wrist_matrix(grasp.grasp_pose.position, grasp.grasp_pose.orientation)
    back_off = -grasp.pre_grasp_approach.direction * grasp.pre_grasp_approach.desired_distance
    return [
        posed_hand(hand, wrist, grasp.grasp_posture.positions),
        posed_hand(hand, wrist, grasp.pre_grasp_posture.positions, back_off),
    ]
