"""A hand placed on an object, and the exact checks every returned hand grasp passes.

A placement is a wrist pose (4x4, object frame) and a posture of the actuated joints.
It is accepted when, with python-fcl on the real meshes:
- every link but the fingertip links keeps `clearance` from the object;
- each fingertip link, moved back by `max_penetration` along its pad normal, clears the
  object: its penetration depth is at most that (the smallest such back-off of 0, 1/4,
  1/2 or all of it is reported as the penetration bound);
- no two links that are apart in the open posture intersect (self-collision);
- the pre-grasp (open posture, wrist backed off by pre_grasp_approach.desired against the
  approach) and the open hand at the grasp pose do not touch the object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbc_grasp.wrench import tangent_frames
from gbc_hands import Hand, ObjectCollider

BACK_OFF_STEPS = (0.0, 0.25, 0.5, 1.0)  # shares of max_penetration tried, smallest first
THIN_SHARE = 0.7  # a part's thinnest axis is special when its spread is below this of the next


@dataclass
class PlacementCheck:
    ok: bool
    reason: str  # "" when ok; else "collision" with the link named in detail
    detail: str = ""
    clearance: float = float("inf")  # smallest distance of a non-tip link to the object, m
    penetration: float = 0.0  # bound on the deepest fingertip penetration, m


def world_poses(hand: Hand, wrist: np.ndarray, posture: np.ndarray) -> dict[str, np.ndarray]:
    """Every link's pose in the object frame."""
    return {name: wrist @ pose for name, pose in hand.model.link_poses(posture).items()}


def tip_links(hand: Hand) -> list[str]:
    return [f.tip_link for f in hand.spec.fingers]


def body_links(hand: Hand) -> list[str]:
    tips = set(tip_links(hand))
    return [name for name in sorted(hand.collider.bodies) if name not in tips]


def links_moved_by_joints(hand: Hand) -> list[set[str]]:
    """Per actuated joint, the body links (collision links but the fingertips) it moves."""
    body = set(body_links(hand))
    return [set(moved & body) for moved in hand.model.joint_links]


def settled_links(moved: list[set[str]], joints: np.ndarray, fixed: np.ndarray) -> list[str]:
    """The body links that `joints` move and that no joint still free moves once `joints` are
    fixed too (`fixed`: a mask over the actuated joints, those fixed before): where they are
    now is where the grasp has them."""
    still_free = ~fixed
    still_free[joints] = False
    links = set().union(*(moved[j] for j in joints))
    links -= set().union(*(moved[j] for j in np.flatnonzero(still_free)))
    return sorted(links)


def links_touch(hand: Hand, target: ObjectCollider, wrist: np.ndarray, posture: np.ndarray,
                links: list[str]) -> bool:
    """Whether any of `links`, at `posture` with the wrist at `wrist`, touches the object."""
    collider = hand.collider
    for name, pose in hand.model.link_poses_of(posture, links).items():
        collider.set_link_pose(name, wrist @ pose)
    return collider.intersects(target, links) is not None


def check_placement(
    hand: Hand,
    target: ObjectCollider,
    wrist: np.ndarray,
    posture: np.ndarray,
    approach: np.ndarray,
    clearance: float,
    max_penetration: float,
) -> PlacementCheck:
    """The module's checks, cheapest verdicts first; `approach` is a unit object-frame vector."""
    collider = hand.collider
    poses = world_poses(hand, wrist, posture)
    collider.set_poses(poses)
    # Most placements a search tries put some link into the object: fcl's overlap test
    # finds that far sooner than a distance, so every link is tested for it first.
    body = body_links(hand)
    hit = collider.intersects(target, body)
    if hit is not None:
        return PlacementCheck(False, "collision", f"link {hit} intersects the object")
    penetration = 0.0
    for finger in hand.spec.fingers:
        if finger.tip_link not in collider.bodies:
            continue
        pose = poses[finger.tip_link]
        pad_normal = pose[:3, :3] @ finger.pad_normal
        for share in BACK_OFF_STEPS:
            moved = pose.copy()
            moved[:3, 3] -= share * max_penetration * pad_normal
            collider.set_link_pose(finger.tip_link, moved)
            if not collider.link_intersects(finger.tip_link, target):
                penetration = max(penetration, share * max_penetration)
                break
        else:
            return PlacementCheck(False, "collision", f"fingertip {finger.tip_link} sinks into the object")
    collider.set_poses(poses)
    # Distances cost several overlap tests each: they come after the fingertips' overlaps.
    distances = collider.clearances(target, body, stop_below=clearance)
    smallest = min((c.distance for c in distances), default=np.inf)
    if smallest < clearance:
        return PlacementCheck(False, "collision", f"a link is {smallest * 1e3:.2f} mm from the object")
    pairs = collider.self_collisions()
    if pairs:
        return PlacementCheck(False, "collision", f"links {pairs[0][0]} and {pairs[0][1]} intersect")
    touching = open_hand_touches(hand, target, wrist, approach)
    if touching is not None:
        return PlacementCheck(False, "collision", touching)
    return PlacementCheck(True, "", clearance=float(smallest), penetration=penetration)


def open_hand_touches(hand: Hand, target: ObjectCollider, wrist: np.ndarray, approach: np.ndarray
                      ) -> str | None:
    """How the open hand at `wrist`, or at its pre-grasp (backed off along `approach`),
    touches the object, or None when it is clear: a verdict on the wrist pose alone, whatever
    the fingers then do, so a search can test it before placing any finger."""
    collider = hand.collider
    open_posture = hand.spec.posture("open")
    for back_off in (0.0, hand.spec.pre_grasp_approach.desired):
        moved = wrist.copy()
        moved[:3, 3] -= back_off * approach
        collider.set_poses(world_poses(hand, moved, open_posture))
        hit = collider.intersects(target)
        if hit is not None:
            where = "at the grasp pose" if back_off == 0 else "at the pre-grasp"
            return f"open hand {where}: link {hit} touches the object"
    return None


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs more than the product for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def frame_from_axes(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """3x3 orthonormal frame: columns first, second (made orthogonal), first x second."""
    x = first / np.sqrt(first @ first)
    y = second - (second @ x) * x
    y /= np.sqrt(y @ y)
    return np.column_stack([x, y, cross(x, y)])


def any_perpendicular(axis: np.ndarray) -> np.ndarray:
    """A unit vector across `axis`: the first tangent of the friction-cone frames."""
    return tangent_frames(axis)[0][0]


def thin_axis(points: np.ndarray) -> np.ndarray | None:
    """The unit direction of least spread of `points` (N, 3), None when the next axis is
    about as thin (a round bar: no direction across it is special)."""
    centred = points - points.mean(axis=0)
    moments, axes = np.linalg.eigh(centred.T @ centred)
    if np.sqrt(max(moments[0], 0.0)) > THIN_SHARE * np.sqrt(max(moments[1], 0.0)):
        return None
    return axes[:, 0]
