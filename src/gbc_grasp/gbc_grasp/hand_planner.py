"""Ranked grasps for one object: point contacts (hand "none") or a real hand (7.4.2).

`plan_grasps(segmented, params)` returns the grasps best first. With a hand it tries
the handle, then (params.fallback_to_next_part) the other parts by handle score (a part
that gives no grasp within `first_grasp_share` of the time left gives way to the next;
the last part searches to the end of the budget), and
fails with the status naming why the last tried part gave no grasp when none did:
HAND_APERTURE (no antipodal pair fits the jaw), HAND_UNREACHABLE (no wrist pose let
every finger reach a contact), HAND_COLLISION (every reaching pose put a link into the
object or the hand into itself), NO_FORCE_CLOSURE, or TIMEOUT (CANCELED) when the
request's deadline (a cancel) cut the search short, or its own budget ran out before a
single wrist pose was tried: such a search proves nothing about the part.

Hand grasps are ranked by grasp_quality: epsilon, times the share of the payload's
weight the hand's finger force limit can hold (1 when the LP force against the weight,
`gbc_grasp.contact_force`, is within the limit). Each grasp's max_contact_force is
FORCE_SAFETY times that LP force, within the hand's force range (and at least
MIN_CONTACT_FORCE): the squeeze a robot stack should command.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import (
    Contact,
    Grasp,
    GripperTranslation,
    HiddenSide,
    Pose,
    Posture,
    SegmentedObject,
)
from gbc_grasp.closure import lp_force_closure
from gbc_grasp.contact_force import Payload, object_payload, required_normal_force
from gbc_grasp.finger_search import search_finger_grasps
from gbc_grasp.hand_result import REASON_CODES, HandGraspCandidate, HandSearchResult
from gbc_grasp.jaw_search import search_jaw_grasps
from gbc_grasp.params import GraspParams
from gbc_grasp.planner import STAGE, part_order, plan_grasp
from gbc_grasp.pre_shape import pre_shape_posture
from gbc_grasp.sampler import sample_candidates
from gbc_hands import NO_HAND, Hand, ObjectCollider, load_hand

FORCE_SAFETY = 2.0  # max_contact_force = this x the LP's force for the payload
MIN_CONTACT_FORCE = 1.0  # N: a payload too light to weigh is still squeezed, not touched


@dataclass
class HandPlan:
    grasps: list[Grasp]
    part: int
    search: HandSearchResult
    candidates: list[HandGraspCandidate]  # ranked like grasps


def plan_grasps(
    segmented: SegmentedObject, params: GraspParams, deadline: Deadline | None = None
) -> list[Grasp]:
    """The ranked grasps (best first, at least one); GbcError when there is none.

    A one-view object is grasped on what was seen where it can be: only when its seen side
    gives no grasp, and it carries a hidden side (the superquadric stage's), is it grasped
    again with that side completed, with the friction coefficient times
    `hidden_side_friction_share`; each contact then says whether it is seen (its `face`
    indexes `segmented.completed().mesh`, whose first faces are the seen mesh's)."""
    try:
        return _plan_grasps(segmented, params, deadline)
    except GbcError as error:
        hidden = segmented.hidden_side
        stopped = error.code == ErrorCode.CANCELED or (deadline is not None and deadline.expired())
        if hidden is None or stopped:
            raise
        refuted = _refuted_note(hidden)
        if hidden.face_count == 0:
            raise GbcError(error.code, f"{error}{refuted}", stage=error.stage) from None
        margin = dataclasses.replace(
            params, friction_coefficient=params.friction_coefficient * params.hidden_side_friction_share)
        try:
            grasps = _plan_grasps(segmented.completed(), margin, deadline)
        except GbcError as retry:
            raise GbcError(error.code, f"{error}; with the hidden side completed ({hidden.face_count} "
                           f"faces) {retry.code.name}: {retry}{refuted}", stage=error.stage) from None
    seen_faces = segmented.mesh.face_count
    for grasp in grasps:
        for contact in grasp.contacts:
            contact.seen = 0 <= contact.face < seen_faces
    return grasps


def hidden_side_note(segmented: SegmentedObject, grasp: Grasp, params: GraspParams) -> str:
    """What to tell the caller when the grasp is on a completed hidden side ('' when not)."""
    hidden = segmented.hidden_side
    if hidden is None or all(contact.seen for contact in grasp.contacts):
        return ""
    return (f"grasped with the hidden side completed by the parts' superquadrics ({hidden.face_count} "
            f"faces; friction x {params.hidden_side_friction_share}){_refuted_note(hidden)}")


def _refuted_note(hidden: HiddenSide) -> str:
    """'; ...' naming the parts whose fits the seen free space refuted ('' for none)."""
    if not hidden.refuted_parts:
        return ""
    return f"; the fits of parts {hidden.refuted_parts} cross seen free space: not completed"


def _plan_grasps(
    segmented: SegmentedObject, params: GraspParams, deadline: Deadline | None = None
) -> list[Grasp]:
    if params.hand in ("", NO_HAND):
        grasp = plan_grasp(segmented, params, deadline)
        grasp.hand_name = NO_HAND
        grasp.id = f"{segmented.object_id}/0"
        centroid = np.mean([c.position for c in grasp.contacts], axis=0)
        grasp.grasp_pose = Pose(centroid, [0.0, 0.0, 0.0, 1.0])
        return [grasp]
    return plan_hand_grasps(segmented, params, deadline).grasps


def plan_hand_grasps(
    segmented: SegmentedObject, params: GraspParams, deadline: Deadline | None = None,
    reachability_pruning: bool = True,
) -> HandPlan:
    """The ranked hand grasps and how the search went; `reachability_pruning` False is the
    multi-finger search without its workspace pruning (the benchmark's comparison)."""
    params.validate()
    hand = load_hand(params.hand)
    deadline = as_deadline(deadline)
    search_deadline = deadline.within(params.time_budget)
    target = ObjectCollider(segmented.mesh.vertices, segmented.mesh.faces)
    payload = payload_of(segmented, params)
    failures = []
    parts = part_order(segmented, params)
    for index, part in enumerate(parts):
        if search_deadline.expired():
            break
        # A part that gives no grasp in its share of the time gives way to the next one,
        # so an unreachable handle still leaves time to grasp the object elsewhere.
        last = index == len(parts) - 1
        first_grasp_by = None if last else search_deadline.within(
            params.first_grasp_share * max(search_deadline.remaining(), 0.0))
        faces = segmented.part_faces(part)
        try:
            candidates = sample_candidates(segmented.mesh, faces, params.candidate_count,
                                           params.friction_coefficient, params.cone_edges, params.seed)
        except GbcError as error:
            failures.append((part, error.code, str(error)))
            continue
        on_part = np.zeros(segmented.mesh.face_count, dtype=bool)
        on_part[faces] = True  # every contact on the part: a grasp of the handle holds the handle
        if hand.spec.parallel_jaw:
            search = search_jaw_grasps(hand, target, candidates, params, search_deadline, on_part,
                                       first_grasp_by)
        else:
            search = search_finger_grasps(hand, target, candidates, params, search_deadline, on_part,
                                          reachability_pruning, first_grasp_by)
        # The exact LP re-checks every grasp the search certified (qhull or the sufficient
        # condition); one it rejects is dropped and counted, never returned.
        verified = [g for g in search.grasps if lp_force_closure(g.wrenches.reshape(-1, 6))]
        search.verification_failures = len(search.grasps) - len(verified)
        search.grasps = verified
        if search.grasps:
            forces = [required_normal_force(g.wrenches, payload, candidates.center, candidates.length)
                      for g in search.grasps]
            qualities = [g.epsilon * held_share(hand, f) for g, f in zip(search.grasps, forces, strict=True)]
            order = sorted(range(len(forces)), key=lambda i: -qualities[i])
            ranked = [search.grasps[i] for i in order]
            grasps = [_to_grasp(search.grasps[i], rank, hand, segmented, part, params, forces[i], target)
                      for rank, i in enumerate(order)]
            return HandPlan(grasps, part, search, ranked)
        if deadline.expired():
            # The request's deadline cut the search short: that, not the part, is the answer.
            failures.append((part, *_cut_short(hand, part, search, deadline)))
            continue
        reason = search.failure_reason()
        explained = _explain(hand, part, reason, search)
        if search_deadline.expired():
            if search.poses_tried == 0:  # nothing tried proves nothing about the part
                failures.append((part, ErrorCode.TIMEOUT, f"{STAGE}: the {hand.name} search's budget of "
                                 f"{params.time_budget} s ran out on part {part} before any wrist pose"))
                continue
            explained += f"; the search's own budget of {params.time_budget} s ran out"
        elif search.gives_up(first_grasp_by):
            explained += (f"; no grasp within its share ({params.first_grasp_share}) of the search's "
                          "time, the next part was tried")
        failures.append((part, REASON_CODES[reason], explained))
    if deadline.expired() and not failures:
        raise GbcError(ErrorCode.TIMEOUT, f"{STAGE}: time budget used up before the {hand.name} "
                       "search began", stage=STAGE)
    if not failures:
        raise GbcError(ErrorCode.TIMEOUT, f"{STAGE}: hand search budget of {params.time_budget} s "
                       "used up with no part tried", stage=STAGE)
    handle = [f for f in failures if f[0] == segmented.handle_part]
    part, code, message = (handle or failures)[0]
    others = "" if len(failures) == 1 else f"; {len(failures) - 1} other part(s) failed too"
    raise GbcError(code, message + others, stage=STAGE)


def _cut_short(hand: Hand, part: int, search: HandSearchResult, deadline: Deadline) -> tuple[ErrorCode, str]:
    """The code and message of a part whose search the request's deadline (or a cancel) stopped."""
    tried = f"after {search.poses_tried} wrist poses; rejections {_rejections(search)}"
    if deadline.cancelled:
        return ErrorCode.CANCELED, f"{STAGE}: the {hand.name} search on part {part} was cancelled ({tried})"
    return ErrorCode.TIMEOUT, (f"{STAGE}: the request's time budget ran out during the {hand.name} "
                               f"search on part {part} ({tried})")


def _rejections(search: HandSearchResult) -> str:
    return ", ".join(f"{k}: {v}" for k, v in sorted(search.rejections.items())) or "none"


def _explain(hand: Hand, part: int, reason: str, search: HandSearchResult) -> str:
    what = {
        "aperture": f"no antipodal pair on part {part} fits the {hand.name} jaw's aperture "
                    f"{hand.spec.aperture}",
        "unreachable": f"the {hand.name} fingers reach no force-closure contacts on part {part}",
        "collision": f"every {hand.name} placement on part {part} that reaches the contacts "
                     "puts a link into the object or into the hand",
        "no_force_closure": f"no contacts the {hand.name} reaches on part {part} are force-closure",
    }[reason]
    return f"{what} ({search.poses_tried} wrist poses; rejections {_rejections(search)})"


def payload_of(segmented: SegmentedObject, params: GraspParams) -> Payload:
    """What a hand grasp must hold: `payload_mass` at the object's centre of mass, or
    (0) the object weighed at `payload_density`."""
    weighed = object_payload(segmented.mesh, params.payload_density)
    if params.payload_mass > 0:
        return Payload(params.payload_mass, weighed.center_of_mass)
    return weighed


def held_share(hand: Hand, force: float) -> float:
    """The share of the payload's weight the hand's force limit holds, given the LP force
    `force` (N) that holds all of it."""
    return 1.0 if force <= hand.spec.max_finger_force else hand.spec.max_finger_force / force


def _to_grasp(found: HandGraspCandidate, rank: int, hand: Hand, segmented: SegmentedObject,
              part: int, params: GraspParams, force: float, target: ObjectCollider) -> Grasp:
    """The grasp message of a candidate; `force` (N) is its LP force for the payload. A jaw
    opens fully before it closes; a multi-finger hand from its pre-shape (`gbc_grasp.pre_shape`)."""
    spec = hand.spec
    names = list(spec.actuated_joints)
    if spec.parallel_jaw:
        pre_grasp = spec.posture("open")
    else:
        pre_grasp = pre_shape_posture(hand, target, found.wrist, found.approach, found.posture,
                                      found.normals, found.finger_indices())
    return Grasp(
        contacts=[Contact(p, n, finger=int(i), face=int(f)) for i, p, n, f in zip(
            found.finger_indices(), found.points, found.normals, found.faces, strict=True)],
        friction_coefficient=params.friction_coefficient,
        cone_edges=params.cone_edges,
        force_closure=True,
        epsilon=found.epsilon,
        grasp_quality=found.epsilon * held_share(hand, force),
        handle_part=part,
        object_id=segmented.object_id,
        hand_name=spec.name,
        id=f"{segmented.object_id}/{rank}",
        grasp_pose=Pose(found.wrist[:3, 3], Rotation.from_matrix(found.wrist[:3, :3]).as_quat()),
        pre_grasp_posture=Posture(names, [float(v) for v in pre_grasp]),
        grasp_posture=Posture(names, [float(v) for v in found.posture]),
        pre_grasp_approach=GripperTranslation(found.approach, spec.pre_grasp_approach.desired,
                                              spec.pre_grasp_approach.min),
        post_grasp_retreat=GripperTranslation(-found.approach, spec.post_grasp_retreat.desired,
                                              spec.post_grasp_retreat.min),
        max_contact_force=float(min(spec.max_finger_force,
                                    max(FORCE_SAFETY * force, MIN_CONTACT_FORCE, spec.min_finger_force))),
        contact_model="soft" if spec.parallel_jaw else "hard",
    )


