"""Parallel-jaw grasps on a part: antipodal pad pairs, closing axis, roll (paper 7.4.2).

A ray from each contact candidate into the object along its inward normal finds the
opposite surface; the pair is antipodal when the closing axis lies inside both friction
cones and its width is within the jaw's aperture. For each pair, rolls of the hand about
the closing axis are tried (the approach direction turns with them): the finger joint
comes from the jaw's pad distance (a table sampled once with FK), the wrist from mapping
the hand's pad midpoint and closing direction onto the pair's (or, where that collides,
the contacts nearer the fingertips' ends, the hand backed off). The pads are soft
contacts (`gbc_grasp.soft_contact`): a pair is force-closure exactly when the segment
between the pads lies strictly inside both friction cones (the screen), epsilon comes
from qhull on their wrenches (for a pair the hand holds), and the exact LP verifies what
is returned.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np

from gbc_common.deadline import Deadline
from gbc_grasp.closure import ferrari_canny_epsilon
from gbc_grasp.hand_placement import any_perpendicular, check_placement, cross, frame_from_axes, thin_axis
from gbc_grasp.hand_result import HandGraspCandidate, HandSearchResult
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import ContactCandidates
from gbc_grasp.soft_contact import soft_wrenches
from gbc_grasp.wrench import inside_cone_margin, tangent_frames
from gbc_hands import Hand, ObjectCollider

RAYS = 300  # contact candidates cast through the object
ROLLS = 8  # hand rolls about the closing axis tried per antipodal pair
TABLE_STEPS = 200  # pad-distance table over the finger joint's range
WIDTH_MARGIN = 0.002  # m: the open jaw must be this much wider than the part
PAD_OFFSET = 0.005  # m: the ray behind a pad starts this far outside its contact
TILTED_RAYS = 4  # rays per candidate besides its normal, round the friction cone
TILT_SHARE = 0.7  # of the cone's half-angle, off the normal: inside the cone, clear of its edge
PAD_EDGE_MARGIN = 0.005  # m: a contact stays this far inside the end of the fingertip link
MIN_PULL_BACK = 0.001  # m: a shorter pull-back is not worth a second placement check


# (candidate index, opposite point, opposite normal, opposite face)
Pair = tuple[int, np.ndarray, np.ndarray, int]


@functools.lru_cache(maxsize=16)
def pad_distance_table(hand: Hand) -> tuple[np.ndarray, np.ndarray]:
    """Jaw joint values and their pad-to-pad distances, sorted by distance (once per hand)."""
    joint = 0
    values = np.linspace(hand.model.lower[joint], hand.model.upper[joint], TABLE_STEPS)
    posture = hand.spec.posture("open")
    distances = []
    for value in values:
        posture[joint] = value
        points, _ = hand.model.pad_frames(posture)
        distances.append(np.linalg.norm(points[1] - points[0]))
    distances = np.array(distances)
    order = np.argsort(distances)
    return values[order], distances[order]


def pair_widths(hand: Hand) -> tuple[float, float]:
    """Pair widths the jaw can close on: within its aperture and its pad-distance table,
    WIDTH_MARGIN narrower than fully open."""
    _, distances = pad_distance_table(hand)
    low, high = hand.spec.aperture
    return max(low, distances[0]), min(high, distances[-1]) - WIDTH_MARGIN


def pad_torsion(hand: Hand, mu: float) -> float:
    """The pads' torsional friction coefficient mu_t (m), their mean."""
    return float(np.mean([f.torsional_friction(mu) for f in hand.spec.fingers]))


@dataclass(frozen=True)
class JawClosure:
    """The jaw closed to a pair's width: its posture, pad points and hand frame (wrist frame)."""

    posture: np.ndarray
    pads: np.ndarray  # (2, 3)
    frame: np.ndarray  # (3, 3): pad closing direction, then the approach across it
    approach_axis: np.ndarray  # (3,) the hand's, wrist frame
    tip_rotations: np.ndarray  # (2, 3, 3) the fingertip links' orientations, wrist frame
    # How far the hand may back off along the approach with the contacts still on the
    # fingertip links, PAD_EDGE_MARGIN inside their ends (m, >= 0).
    pull_back: float = 0.0

    def wrist(self, points: np.ndarray, approach: np.ndarray, back: float = 0.0) -> np.ndarray:
        """The wrist pose that puts the pads' midpoint and closing direction on the pair's
        (`points`, (2, 3)), approaching along `approach`, backed off by `back` (the
        contacts then lie `back` nearer the fingertips' ends than the pad points)."""
        closing = (points[1] - points[0]) / np.linalg.norm(points[1] - points[0])
        rotation = frame_from_axes(closing, approach) @ self.frame.T
        wrist = np.eye(4)
        wrist[:3, :3] = rotation
        wrist[:3, 3] = points.mean(axis=0) - rotation @ self.pads_at(back).mean(axis=0)
        return wrist

    def pads_at(self, back: float) -> np.ndarray:
        """Where on the closed jaw (wrist frame) the contacts lie with the hand backed off."""
        return self.pads + back * self.approach_axis


def close_jaw(hand: Hand, width: float) -> JawClosure:
    """The jaw closed until its pads are `width` apart (the pad-distance table interpolated)."""
    values, distances = pad_distance_table(hand)
    posture = hand.spec.posture("open")
    posture[0] = float(np.interp(width, distances, values))
    pads, _ = hand.model.pad_frames(posture)
    pad_closing = (pads[1] - pads[0]) / np.linalg.norm(pads[1] - pads[0])
    approach = hand.spec.approach_axis
    frame = frame_from_axes(pad_closing, approach - (approach @ pad_closing) * pad_closing)
    tips = hand.model.link_poses_of(posture, [f.tip_link for f in hand.spec.fingers])
    return JawClosure(posture, pads, frame, approach,
                      np.array([tips[f.tip_link][:3, :3] for f in hand.spec.fingers]),
                      _pull_back(hand, tips, pads))


def _pull_back(hand: Hand, tips: dict[str, np.ndarray], pads: np.ndarray) -> float:
    """How far past its pad point, along the approach, each fingertip link reaches (the
    least of the fingers), less PAD_EDGE_MARGIN: a part close to something behind it (a
    handle next to its cup) can be held nearer the fingertips, with the fingers short of
    what is behind."""
    reach = []
    for finger, pad in zip(hand.spec.fingers, pads, strict=True):
        mesh = hand.collider.meshes.get(finger.tip_link)
        if mesh is None:
            return 0.0
        pose = tips[finger.tip_link]
        ends = (mesh.vertices @ pose[:3, :3].T + pose[:3, 3] - pad) @ hand.spec.approach_axis
        reach.append(float(ends.max()))
    return max(0.0, min(reach) - PAD_EDGE_MARGIN)


def _link_offsets(hand: Hand, jaw: JawClosure, back: float) -> np.ndarray:
    """The contacts in each fingertip link's frame, with the hand backed off by `back`."""
    shift = back * jaw.approach_axis
    return np.array([f.pad_point + rotation.T @ shift
                     for f, rotation in zip(hand.spec.fingers, jaw.tip_rotations, strict=True)])


def antipodal_pairs(
    target: ObjectCollider, candidates: ContactCandidates, mu: float, width: tuple[float, float],
    rng: np.random.Generator, on_part: np.ndarray | None = None,
) -> tuple[list[Pair], int]:
    """(candidate index, opposite point, opposite normal, opposite face) of antipodal pairs,
    and how many of them (the first) close along the part's thinnest axis; with `on_part`
    (a mask over the object's faces) the opposite face must be on the part.

    Rays go along the part's thinnest axis from the candidates whose cones hold it (those
    pairs first), and along each candidate's inward normal. Only when no normal finds a
    pair (a part seen from one side: no opposite surface along any normal) do rays round
    each candidate's friction cone follow: TILTED_RAYS rays TILT_SHARE of its half-angle off
    the normal, which hold a cylinder seen from one side across its visible flanks.
    """
    picks = rng.permutation(candidates.count)[:RAYS]
    inward = -candidates.normals[picks]
    thin = thin_axis_pairs(target, candidates, picks, mu, width, on_part)
    pairs = _pairs_along(target, candidates, picks, inward, mu, width, on_part)
    if not pairs:
        tilt = TILT_SHARE * np.arctan(mu)
        first, second = tangent_frames(inward)
        azimuths = rng.uniform(0.0, 2.0 * np.pi) + 2.0 * np.pi * np.arange(TILTED_RAYS) / TILTED_RAYS
        round_cone = [np.cos(a) * first + np.sin(a) * second for a in azimuths]
        directions = np.concatenate([np.cos(tilt) * inward + np.sin(tilt) * across for across in round_cone])
        pairs = _pairs_along(target, candidates, np.tile(picks, TILTED_RAYS), directions, mu, width, on_part)
    return thin + pairs, len(thin)


def _search_order(pairs: int, thin: int, rng: np.random.Generator) -> np.ndarray:
    """The order the pairs are tried in: the thin-axis ones (the first `thin`) and the others
    taken in turn, each group shuffled. Both kinds reach the ranking: a pinch across a ring
    handle reaches where pairs in its plane collide, but holds a cup's weight, whose torque
    is about the closing axis, only by the pads' torsional friction."""
    groups = [rng.permutation(thin), thin + rng.permutation(pairs - thin)]
    turns = np.concatenate([np.arange(group.size) for group in groups])
    return np.concatenate(groups)[np.argsort(turns, kind="stable")]


def thin_axis_pairs(target: ObjectCollider, candidates: ContactCandidates, picks: np.ndarray,
                    mu: float, width: tuple[float, float], on_part: np.ndarray | None) -> list[Pair]:
    """Pairs closing along the part's thinnest axis, from candidates `picks` whose friction
    cones hold it. Flat pads lie flat only on a pair closing across a flat part (a ring
    handle closed on across its plane): on a round bar the pairs along the normals close
    along every diameter, and a pad tilted off the ring's plane cuts into the ring's curve."""
    axis = thin_axis(candidates.points)
    if axis is None:
        return []
    facing = -candidates.normals[picks] @ axis
    held = np.abs(facing) >= np.cos(np.arctan(mu))
    if not held.any():
        return []
    directions = np.sign(facing[held])[:, None] * axis
    return _pairs_along(target, candidates, picks[held], directions, mu, width, on_part)


def _pairs_along(target: ObjectCollider, candidates: ContactCandidates, picks: np.ndarray,
                 directions: np.ndarray, mu: float, width: tuple[float, float],
                 on_part: np.ndarray | None) -> list[Pair]:
    """The pairs of rays from candidates `picks` along `directions` (inside their cones)."""
    origins = candidates.points[picks] + 1e-6 * directions
    # Every face the ray leaves the part through within the aperture, not only the first:
    # across a thin wall, and across the whole of a hollow part (a cup held round its outside).
    distances, faces = target.hits_along(origins, directions, width[1])
    cosine = np.cos(np.arctan(mu))
    pairs = []
    for row, hit in zip(*np.nonzero(np.isfinite(distances)), strict=True):
        length, face = float(distances[row, hit]), int(faces[row, hit])
        if length < width[0]:
            continue
        if on_part is not None and not on_part[face]:
            continue  # the far pad would hold another part
        normal = target.mesh.face_normals[face]
        # Pad 0 pushes along the ray (into the object at the candidate), pad 1 against it;
        # the ray lies inside the candidate's cone, so only the far side's is in doubt.
        if normal @ directions[row] >= cosine:
            pairs.append((int(picks[row]), origins[row] + length * directions[row], normal, face))
    return pairs


def _clear_rolls(target: ObjectCollider, points: np.ndarray, normals: np.ndarray,
                 approaches: np.ndarray, depth: float) -> np.ndarray:
    """Rolls whose lines behind the pads (where the fingers go) meet no face within
    `depth`: a cheap necessary condition before the exact check."""
    starts = points + PAD_OFFSET * normals
    origins = np.repeat(starts[None], len(approaches), axis=0).reshape(-1, 3)
    directions = np.repeat(-approaches, len(starts), axis=0)
    distance, _ = target.first_hits(origins, directions)
    return (distance.reshape(len(approaches), len(starts)) > depth).all(axis=1)


def search_jaw_grasps(
    hand: Hand, target: ObjectCollider, candidates: ContactCandidates, params: GraspParams,
    deadline: Deadline, on_part: np.ndarray | None = None, first_grasp_by: Deadline | None = None,
) -> HandSearchResult:
    """Parallel-jaw grasps whose pads both touch the part (`on_part`: mask over the object's
    faces; None: anywhere on the object). The search gives up at `first_grasp_by` if it has
    found no grasp by then."""
    start = time.perf_counter()
    result = HandSearchResult()
    rng = np.random.default_rng(params.seed)
    spec = hand.spec
    pairs, thin = antipodal_pairs(target, candidates, params.friction_coefficient, pair_widths(hand),
                                  rng, on_part)
    if not pairs:
        result.rejections["aperture"] += 1
        return result
    torsion = pad_torsion(hand, params.friction_coefficient)
    depth = abs(float(spec.tcp @ spec.approach_axis))  # TCP to wrist origin along the approach
    for pair_index in _search_order(len(pairs), thin, rng):
        if (len(result.grasps) >= params.hand_grasps or result.poses_tried >= params.hand_poses
                or deadline.expired() or result.gives_up(first_grasp_by)):
            break
        index, opposite, opposite_normal, opposite_face = pairs[pair_index]
        points = np.array([candidates.points[index], opposite])
        normals = np.array([candidates.normals[index], opposite_normal])
        width = float(np.linalg.norm(points[1] - points[0]))
        closing = (points[1] - points[0]) / width
        margins = inside_cone_margin(normals, np.array([closing, -closing]),
                                     params.friction_coefficient, params.cone_edges)
        if margins.min() <= 0:  # the pads' segment leaves a cone: not force-closure
            result.rejections["no_force_closure"] += 1
            continue
        jaw = close_jaw(hand, width)
        posture = jaw.posture
        base = any_perpendicular(closing)
        other = cross(closing, base)
        rolls = rng.uniform(0.0, 2.0 * np.pi / ROLLS) + 2.0 * np.pi * np.arange(ROLLS) / ROLLS
        approaches = np.cos(rolls)[:, None] * base + np.sin(rolls)[:, None] * other
        clear = _clear_rolls(target, points, normals, approaches, depth)
        result.rejections["collision"] += int((~clear).sum())
        result.poses_tried += int((~clear).sum())
        # The pads' middle on the pair first; where a link then meets the object (a cup
        # behind its handle), the hand backed off as far as its fingertips allow.
        backs = (0.0, jaw.pull_back) if jaw.pull_back >= MIN_PULL_BACK else (0.0,)
        for approach in approaches[clear]:
            if deadline.expired() or result.gives_up(first_grasp_by):
                break
            for back in backs:
                result.poses_tried += 1
                wrist = jaw.wrist(points, approach, back)
                check = check_placement(hand, target, wrist, posture, approach,
                                        params.clearance, params.max_penetration)
                if check.ok:
                    break
            if not check.ok:
                result.rejections[check.reason] += 1
                continue
            # The hull is the costly part: only for the pairs a hand holds (qhull, for ranking).
            wrenches = soft_wrenches(points, normals, params.friction_coefficient, params.cone_edges,
                                     candidates.center, candidates.length, torsion)
            epsilon = ferrari_canny_epsilon(wrenches.reshape(-1, 6))
            if epsilon <= 0:
                result.rejections["no_force_closure"] += 1
                break
            reached = jaw.pads_at(back) @ wrist[:3, :3].T + wrist[:3, 3]
            now = time.perf_counter() - start
            result.grasps.append(HandGraspCandidate(
                wrist=wrist, posture=posture.copy(), points=points, normals=normals,
                faces=np.array([candidates.faces[index], opposite_face]),
                pad_points=_link_offsets(hand, jaw, back), wrenches=wrenches,
                approach=approach, epsilon=epsilon,
                ik_residuals=np.linalg.norm(reached - points, axis=1),
                clearance=check.clearance, penetration=check.penetration,
            ))
            if len(result.grasps) == 1:
                result.time_to_first = now
            break  # one roll per pair: the next grasp comes from another pair
    return result
