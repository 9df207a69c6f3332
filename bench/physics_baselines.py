"""The baselines of bench_physics: what the hand planner is compared with in the simulator.

- `whole_object`: the object as one part (no handle selection), for the hand planner itself.
- `dexnet_jaw_grasp`: Dex-Net-style parallel-jaw grasp: PAIRS random antipodal pairs on
  the whole mesh (area-weighted samples, a ray along the inward normal to the opposite
  surface, both normals inside the friction cone, width within the aperture) ranked by
  Ferrari-Canny epsilon; the jaw posed on the best pair that passes the planner's
  collision-free placement check (rolls about the closing axis), as `gbc_grasp.jaw_search`
  poses it.
- `ik_only_grasp`: contacts on the handle with the hand posed only by IK: no
  reachability-aware search and no collision check. Multi-finger hands: the point-contact
  grasp (hand "none", one contact per finger), the palm facing the contact centroid along
  the mean inward normal, each finger's IK to its contact from the open posture. Parallel
  jaws (the point-contact planner needs three contacts or more): the handle's antipodal
  pair of best epsilon (of PAIRS random ones), the closing axis through it, the jaw approaching toward the
  object's centroid.
Every one returns a `Grasp` assembled as `gbc_grasp.hand_planner` assembles its own, so the
simulator runs it the same way.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import linear_sum_assignment

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Grasp, ObjectMesh, Part, SegmentedObject
from gbc_grasp.closure import ferrari_canny_epsilon
from gbc_grasp.contact_force import required_normal_force
from gbc_grasp.finger_search import curl_axis, squeeze_centre
from gbc_grasp.hand_placement import any_perpendicular, check_placement, frame_from_axes
from gbc_grasp.hand_planner import _to_grasp, payload_of, plan_grasps
from gbc_grasp.hand_result import HandGraspCandidate
from gbc_grasp.jaw_search import ROLLS, antipodal_pairs, close_jaw, pad_torsion, pair_widths
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import ContactCandidates, part_center_and_length, sample_candidates
from gbc_grasp.soft_contact import soft_wrenches
from gbc_grasp.wrench import primitive_wrenches
from gbc_hands import Hand, ObjectCollider

PAIRS = 100  # random antipodal pairs ranked by epsilon (qhull: about 6 ms each)


def whole_object(mesh: ObjectMesh) -> SegmentedObject:
    """The mesh as a single part 0, chosen as the handle (no segmentation, no handle choice)."""
    return SegmentedObject(mesh=mesh, face_labels=np.zeros(mesh.face_count, dtype=np.int64),
                           parts=[Part(label=0, face_count=mesh.face_count)], handle_part=0)


def _assemble(found: HandGraspCandidate, hand: Hand, segmented: SegmentedObject, part: int,
              params: GraspParams, candidates: ContactCandidates) -> Grasp:
    force = required_normal_force(found.wrenches, payload_of(segmented, params), candidates.center,
                                  candidates.length)
    target = ObjectCollider(segmented.mesh.vertices, segmented.mesh.faces)
    return _to_grasp(found, 0, hand, segmented, part, params, force, target)


def _ranked_pairs(hand: Hand, target: ObjectCollider, candidates: ContactCandidates,
                  params: GraspParams, rng: np.random.Generator):
    """Up to PAIRS random antipodal pairs (points, normals, faces, soft wrenches, epsilon),
    force-closure ones only, best epsilon first."""
    # Dex-Net's pairs: along the contacts' normals, without the search's thin-axis pairs.
    pairs, thin = antipodal_pairs(target, candidates, params.friction_coefficient, pair_widths(hand), rng)
    pairs = pairs[thin:]
    torsion = pad_torsion(hand, params.friction_coefficient)
    scored = []
    for index, opposite, opposite_normal, opposite_face in pairs[:PAIRS]:
        points = np.array([candidates.points[index], opposite])
        normals = np.array([candidates.normals[index], opposite_normal])
        wrenches = soft_wrenches(points, normals, params.friction_coefficient, params.cone_edges,
                                 candidates.center, candidates.length, torsion)
        epsilon = ferrari_canny_epsilon(wrenches.reshape(-1, 6))
        if epsilon > 0:
            faces = np.array([candidates.faces[index], opposite_face])
            scored.append((points, normals, faces, wrenches, epsilon))
    scored.sort(key=lambda pair: -pair[4])
    return scored


def _jaw_candidate(hand: Hand, points, normals, faces, wrenches, epsilon, wrist, posture,
                   approach, pads, clearance=float("nan"), penetration=float("nan")) -> HandGraspCandidate:
    reached = pads @ wrist[:3, :3].T + wrist[:3, 3]
    return HandGraspCandidate(
        wrist=wrist, posture=posture.copy(), points=points, normals=normals, faces=faces,
        pad_points=np.array([f.pad_point for f in hand.spec.fingers]), wrenches=wrenches,
        approach=approach, epsilon=epsilon, ik_residuals=np.linalg.norm(reached - points, axis=1),
        clearance=clearance, penetration=penetration,
    )


def dexnet_jaw_grasp(hand: Hand, mesh: ObjectMesh, params: GraspParams, budget: float) -> Grasp:
    """The Dex-Net-style baseline on the whole mesh (module doc); GbcError when none passes.
    `budget` (s) bounds the placement search after the PAIRS pairs are ranked."""
    whole = whole_object(mesh)
    target = ObjectCollider(whole.mesh.vertices, whole.mesh.faces)
    candidates = sample_candidates(whole.mesh, np.arange(whole.mesh.face_count), params.candidate_count,
                                   params.friction_coefficient, params.cone_edges, params.seed)
    rng = np.random.default_rng(params.seed)
    pairs = _ranked_pairs(hand, target, candidates, params, rng)
    deadline = Deadline(budget)  # for the placements, once the pairs are ranked
    if not pairs:
        raise GbcError(ErrorCode.HAND_APERTURE, "no force-closure antipodal pair fits the jaw")
    for points, normals, faces, wrenches, epsilon in pairs:
        if deadline.expired():
            break
        width = float(np.linalg.norm(points[1] - points[0]))
        jaw = close_jaw(hand, width)
        closing = (points[1] - points[0]) / width
        base = any_perpendicular(closing)
        other = np.cross(closing, base)
        rolls = rng.uniform(0.0, 2.0 * np.pi / ROLLS) + 2.0 * np.pi * np.arange(ROLLS) / ROLLS
        for roll in rolls:
            approach = np.cos(roll) * base + np.sin(roll) * other
            wrist = jaw.wrist(points, approach)
            check = check_placement(hand, target, wrist, jaw.posture, approach, params.clearance,
                                    params.max_penetration)
            if check.ok:
                found = _jaw_candidate(hand, points, normals, faces, wrenches, epsilon, wrist,
                                       jaw.posture, approach, jaw.pads, check.clearance,
                                       check.penetration)
                return _assemble(found, hand, whole, 0, params, candidates)
    code = ErrorCode.TIMEOUT if deadline.expired() else ErrorCode.HAND_COLLISION
    raise GbcError(code, f"no collision-free jaw placement on {len(pairs)} antipodal pairs")


def _handle_candidates(segmented: SegmentedObject, params: GraspParams) -> ContactCandidates:
    faces = segmented.part_faces(segmented.handle_part)
    return sample_candidates(segmented.mesh, faces, params.candidate_count,
                             params.friction_coefficient, params.cone_edges, params.seed)


def _ik_only_jaw(hand: Hand, segmented: SegmentedObject, params: GraspParams) -> Grasp:
    target = ObjectCollider(segmented.mesh.vertices, segmented.mesh.faces)
    candidates = _handle_candidates(segmented, params)
    pairs = _ranked_pairs(hand, target, candidates, params, np.random.default_rng(params.seed))
    if not pairs:
        raise GbcError(ErrorCode.HAND_APERTURE, "no force-closure antipodal pair on the handle fits the jaw")
    points, normals, faces, wrenches, epsilon = pairs[0]
    width = float(np.linalg.norm(points[1] - points[0]))
    jaw = close_jaw(hand, width)
    closing = (points[1] - points[0]) / width
    centroid = part_center_and_length(segmented.mesh, np.arange(segmented.mesh.face_count))[0]
    towards = centroid - points.mean(axis=0)
    towards -= (towards @ closing) * closing
    length = float(np.linalg.norm(towards))
    approach = towards / length if length > 1e-6 else any_perpendicular(closing)
    wrist = jaw.wrist(points, approach)
    found = _jaw_candidate(hand, points, normals, faces, wrenches, epsilon, wrist, jaw.posture, approach,
                           jaw.pads)
    return _assemble(found, hand, segmented, segmented.handle_part, params, candidates)


def _long_axis(points: np.ndarray, approach: np.ndarray) -> np.ndarray:
    centred = points - points.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    axis = axis - (axis @ approach) * approach
    length = float(np.linalg.norm(axis))
    return axis / length if length > 1e-6 else any_perpendicular(approach)


def _ik_only_fingers(hand: Hand, segmented: SegmentedObject, params: GraspParams) -> Grasp:
    spec, model = hand.spec, hand.model
    count = len(spec.fingers)
    point_params = dataclasses.replace(params, hand="none", fingers=count)
    point = plan_grasps(segmented, point_params)[0]
    points = np.array([c.position for c in point.contacts])
    normals = np.array([c.normal for c in point.contacts])
    faces = np.array([c.face for c in point.contacts])
    centroid = points.mean(axis=0)
    inward = -normals.mean(axis=0)
    if np.linalg.norm(inward) < 0.2:  # the normals nearly cancel: face the object's middle
        inward = part_center_and_length(segmented.mesh, np.arange(segmented.mesh.face_count))[0] - centroid
    approach = inward / max(float(np.linalg.norm(inward)), 1e-12)
    part_faces = segmented.part_faces(point.handle_part)
    part_points = segmented.mesh.vertices[np.unique(segmented.mesh.faces[part_faces])]
    bar = _long_axis(part_points, approach)
    rotation = frame_from_axes(approach, bar) @ frame_from_axes(spec.approach_axis, curl_axis(hand)).T
    wrist = np.eye(4)
    wrist[:3, :3] = rotation
    wrist[:3, 3] = centroid - rotation @ squeeze_centre(hand)
    # Wrist-frame contacts; each finger gets the contact nearest its open pad.
    local_points = (points - wrist[:3, 3]) @ rotation
    local_normals = normals @ rotation
    posture = spec.posture("open")
    pads, _ = model.pad_frames(posture)
    fingers, contacts = linear_sum_assignment(
        np.linalg.norm(pads[:, None] - local_points[None], axis=2))
    fixed = np.zeros(posture.size, dtype=bool)
    residuals = np.zeros(count)
    pad_points = np.zeros((count, 3))
    for finger, contact in zip(fingers, contacts, strict=True):
        finger_spec = spec.fingers[finger]
        free = model.finger_joints[finger]
        free = free[~fixed[free]]
        goal, goal_normal = local_points[contact], -local_normals[contact]
        local = finger_spec.pad_point if finger_spec.tip_radius <= 0 else finger_spec.tip_centre
        if finger_spec.tip_radius > 0:
            goal = goal + finger_spec.tip_radius * local_normals[contact]
        if free.size:
            ik = model.solve_finger(finger, goal, goal_normal, posture, free,
                                    local_point=None if finger_spec.tip_radius <= 0 else local)
            posture = ik.actuated
            fixed[free] = True
        residuals[contact] = float(np.linalg.norm(
            model.pad_jacobian(posture, finger, local if finger_spec.tip_radius > 0 else None)[0] - goal))
        pad_points[contact] = finger_spec.pad_point
    order = np.argsort(contacts)
    finger_of_contact = fingers[order]
    candidates = _handle_candidates(segmented, params)
    wrenches = primitive_wrenches(points, normals, params.friction_coefficient, params.cone_edges,
                                  candidates.center, candidates.length)
    found = HandGraspCandidate(
        wrist=wrist, posture=posture, points=points, normals=normals, faces=faces,
        pad_points=pad_points, wrenches=wrenches, approach=approach, epsilon=point.epsilon,
        ik_residuals=residuals, clearance=float("nan"), penetration=float("nan"),
        fingers=finger_of_contact,
    )
    return _assemble(found, hand, segmented, point.handle_part, params, candidates)


def ik_only_grasp(hand: Hand, segmented: SegmentedObject, params: GraspParams) -> Grasp:
    """Contacts on the handle, the hand posed on them by IK alone (module doc)."""
    if hand.spec.parallel_jaw:
        return _ik_only_jaw(hand, segmented, params)
    return _ik_only_fingers(hand, segmented, params)
