"""A multi-finger grasp's pre-grasp posture: the grasp posture with its pads backed off.

A robot closes its hand along the straight line in joint space from the pre-grasp posture
to the grasp posture (trajectory_msgs/JointTrajectory). From the hand's fully open posture
that line often sweeps a finger through the object before it reaches its contact: the
Allegro's thumb rotates into opposition through the handle it is meant to press, and the
free object is knocked away before the grasp closes (the physics check saw this on most
multi-finger grasps it lost while closing). The pre-shape instead backs every contact's pad
out along the contact's normal by PRE_SHAPE_DISTANCES (damped least squares on the pads'
Jacobians, within the joint limits), so closing moves each pad about straight onto its
contact. A pre-shape is kept only when the hand at it is clear of the object at the grasp
pose and at the pre-grasp pose, clear of itself, and its closing sweep clear of the object
at SWEEP_FRACTIONS; else the next distance is tried, and the open posture is the last
resort.
"""

from __future__ import annotations

import numpy as np

from gbc_grasp.hand_placement import world_poses
from gbc_hands import Hand, ObjectCollider

PRE_SHAPE_DISTANCES = (0.02, 0.01)  # m the pads back off, most open first
SWEEP_FRACTIONS = (0.25, 0.5, 0.75)  # of the closing motion, checked for contact with the object
IK_STEPS = 6
IK_DAMPING = 1e-4  # m^2


def backed_off_posture(hand: Hand, posture: np.ndarray, normals: np.ndarray, fingers: np.ndarray,
                       distance: float) -> np.ndarray:
    """`posture` (actuated joints) with each of `fingers`' pads moved `distance` along its
    contact's outward normal (`normals`, wrist frame), as near as the joint limits allow."""
    model = hand.model
    pads, _ = model.pad_frames(posture)
    goals = {int(f): pads[int(f)] + distance * np.asarray(n) for n, f in zip(normals, fingers, strict=True)}
    current = np.array(posture, dtype=np.float64)
    for _ in range(IK_STEPS):
        rows, errors = [], []
        for finger, goal in goals.items():
            point, _, jac_p, _ = model.pad_jacobian(current, finger)
            rows.append(jac_p)
            errors.append(goal - point)
        jac, error = np.concatenate(rows), np.concatenate(errors)
        step = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING * np.eye(len(error)), error)
        current = model.clip(current + step)
    return current


def _hand_touches(hand: Hand, target: ObjectCollider, wrist: np.ndarray, posture: np.ndarray) -> bool:
    hand.collider.set_poses(world_poses(hand, wrist, posture))
    return hand.collider.intersects(target) is not None


def clear_pre_shape(hand: Hand, target: ObjectCollider, wrist: np.ndarray, pre_grasp_wrist: np.ndarray,
                    shape: np.ndarray, posture: np.ndarray) -> bool:
    """Whether `shape` can open the grasp: no link in the object at the grasp pose (`wrist`)
    or the pre-grasp pose, no self-collision, and the closing sweep to `posture` clear."""
    if _hand_touches(hand, target, wrist, shape):
        return False
    if hand.collider.self_collisions():
        return False
    if _hand_touches(hand, target, pre_grasp_wrist, shape):
        return False
    return not any(_hand_touches(hand, target, wrist, shape + s * (posture - shape)) for s in SWEEP_FRACTIONS)


def pre_shape_posture(hand: Hand, target: ObjectCollider, wrist: np.ndarray, approach: np.ndarray,
                      posture: np.ndarray, normals: np.ndarray, fingers: np.ndarray) -> np.ndarray:
    """The pre-grasp posture of a multi-finger grasp (the module's doc): `wrist` (4, 4) and
    the unit `approach` in the object's frame, `normals` (n, 3) outward in the object's
    frame, `fingers` (n,) the finger of each contact."""
    in_wrist = np.asarray(normals, dtype=np.float64) @ wrist[:3, :3]  # R^T n, row by row
    pre_grasp_wrist = wrist.copy()
    pre_grasp_wrist[:3, 3] -= hand.spec.pre_grasp_approach.desired * np.asarray(approach)
    for distance in PRE_SHAPE_DISTANCES:
        shape = backed_off_posture(hand, posture, in_wrist, fingers, distance)
        if clear_pre_shape(hand, target, wrist, pre_grasp_wrist, shape, posture):
            return shape
    return np.asarray(hand.spec.posture("open"), dtype=np.float64)
