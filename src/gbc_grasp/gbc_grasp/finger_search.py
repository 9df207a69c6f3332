"""Multi-finger hand grasps on a part, RLG-style (paper 7.4.2).

For each wrist pose (the approach against the normal of a random anchor contact, the
part's middle where the pads squeeze, the fingers curling across the part's local axis
or at a random roll; on a flat part, PINCH_SHARE of the poses instead pinch it: the
fingers close along its thinnest axis through an anchor facing that way, the pads' pinch
point in the part's middle, the hand approaching from outside the object; once a pose
has given a grasp, REFINE_SHARE of the poses instead perturb a grasp's pose slightly,
which fills the ranked list sooner; a pose whose open hand touches the object, there or
at its pre-grasp, is dropped at once), the fingers are placed one after another, the most
constrained first, with the joints an earlier finger fixed (the Barrett's shared spread)
held:
- a finger with fewer than IK_DOF free joints cannot choose its contact: it closes from
  the open toward the closed posture until its fingertip link touches the object;
- a finger that can choose is offered only the contacts inside its reachable workspace
  (the RLG sphere, then the sampled workspace: a contact farther than REACH_SAMPLES
  spacings from every sample is skipped) facing its pad; once two contacts are placed,
  those the paper's sufficient condition certifies come first; each try is a fingertip
  IK within joint limits and couplings (a spherical tip touches where its surface faces
  the contact). A hand of more than MIN_CONTACTS fingers may leave some open.
A finger's contact counts only when the links it settles (those no joint left free moves
any more) do not intersect the object: else the finger tries its next contact, or a
closing finger gives none, since the placement check would reject the grasp anyway (a
pose lost that way counts as a collision).
The placed contacts then pass the qhull force-closure test (the planner verifies every
returned grasp with the LP) and the exact collision checks of `gbc_grasp.hand_placement`.

`pruning=False` (the benchmark's RLG-off row) is the same search with every contact offered to every
finger (IK from the open posture), for the benchmark's ratio.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from gbc_common.deadline import Deadline
from gbc_grasp import sufficient
from gbc_grasp.closure import ferrari_canny_epsilon
from gbc_grasp.hand_placement import (
    any_perpendicular,
    check_placement,
    cross,
    frame_from_axes,
    links_moved_by_joints,
    links_touch,
    open_hand_touches,
    settled_links,
    thin_axis,
)
from gbc_grasp.hand_result import HandGraspCandidate, HandSearchResult
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import ContactCandidates
from gbc_grasp.wrench import primitive_wrenches
from gbc_hands import Hand, ObjectCollider

IK_TRIES = 6  # contacts tried per finger and wrist pose
IK_STEPS = 25  # IK iterations per try (it starts at the nearest workspace sample)
IK_RESIDUAL = 1e-3  # m: a pad counts as on its contact within this
REACH_SAMPLES = 1.0  # a contact within this many sample spacings of the workspace samples
CERTIFY_KEEP = 4  # bases per placement for the last finger's sufficient condition
CLOSING_STEPS = 32  # fingertip poses tested from the open to the closed posture
BISECTIONS = 8  # halvings of the first colliding step: the touch is found within 1/8000 of the path
MIN_CONTACTS = 3  # hard contacts a grasp needs at least (two never reach force closure)
IK_DOF = 3  # a finger with fewer free joints cannot choose a contact: it closes until one
DEPTH_JITTER = (-0.02, 0.02)  # m, the TCP's offset along the approach from the part's middle
BAR_SHARE = 0.75  # share of wrist poses aligned with the part's local axis
BAR_RADIUS = 0.06  # m, the neighbourhood whose contacts give the part's local axis
PINCH_SHARE = 0.75  # share of wrist poses pinching a flat part across its thinnest axis
PINCH_TURN = np.pi / 2  # rad: a pinch's approach turns up to this off the inward direction
REFINE_SHARE = 0.5  # share of wrist poses that perturb an earlier grasp's, once there is one
REFINE_USES = 6  # perturbations of one grasp's wrist pose at most
REFINE_TURN = 0.15  # rad: standard deviation of a perturbation's turn
REFINE_SHIFT = 0.005  # m: standard deviation of its shift along each axis
REFINE_NARROW = 0.7  # a perturbation that gives no grasp scales the next ones by this


def curl_axis(hand: Hand) -> np.ndarray:
    """Wrist-frame axis the fingers curl about: the mean normal of the planes their pads
    sweep from the open to the closed posture (a bar grasped across lies along it)."""
    model = hand.model
    open_posture, closed_posture = hand.spec.posture("open"), hand.spec.posture("closed")
    normals = []
    for finger in range(len(hand.spec.fingers)):
        path = [model.pad_frames(open_posture + s * (closed_posture - open_posture))[0][finger]
                for s in np.linspace(0.0, 1.0, 12)]
        path = np.array(path) - np.mean(path, axis=0)
        normal = np.linalg.svd(path)[2][2]
        if normals and normal @ normals[0] < 0:
            normal = -normal
        normals.append(normal)
    axis = np.mean(normals, axis=0)
    axis -= (axis @ hand.spec.approach_axis) * hand.spec.approach_axis
    length = np.linalg.norm(axis)
    return axis / length if length > 1e-6 else any_perpendicular(hand.spec.approach_axis)


def squeeze_centre(hand: Hand) -> np.ndarray:
    """Wrist-frame point the part's middle should sit at: the mean of the pads where, on
    their way from open to closed, they face most squarely across the approach (side
    contacts that oppose each other, rather than pressing the part toward the palm)."""
    model = hand.model
    open_posture, closed_posture = hand.spec.posture("open"), hand.spec.posture("closed")
    best = []
    for finger in range(len(hand.spec.fingers)):
        frames = [model.pad_frames(open_posture + s * (closed_posture - open_posture))
                  for s in np.linspace(0.0, 1.0, 41)]
        across = [abs(n[finger] @ hand.spec.approach_axis) for _, n in frames]
        best.append(frames[int(np.argmin(across))][0][finger])
    best = np.array(best)
    return 0.5 * (best.min(axis=0) + best.max(axis=0))


def pinch_centre(hand: Hand) -> np.ndarray:
    """Wrist-frame point where the pads pinch a thin part: their mean at the first posture
    on the way from open to closed where they are closest together."""
    model = hand.model
    open_posture, closed_posture = hand.spec.posture("open"), hand.spec.posture("closed")
    frames = [model.pad_frames(open_posture + s * (closed_posture - open_posture))[0]
              for s in np.linspace(0.0, 1.0, 41)]
    spreads = [np.linalg.norm(pads[:, None] - pads[None], axis=2).max() for pads in frames]
    return frames[int(np.argmin(np.round(spreads, 4)))].mean(axis=0)


def _bar_axis(candidates: ContactCandidates, anchor: int, approach: np.ndarray) -> np.ndarray | None:
    """The part's local long axis at the anchor (PCA of the contacts around it), across the
    approach; None where the part is no bar there."""
    near = np.linalg.norm(candidates.points - candidates.points[anchor], axis=1) < BAR_RADIUS
    if near.sum() < 10:
        return None
    points = candidates.points[near] - candidates.points[near].mean(axis=0)
    _, spread, axes = np.linalg.svd(points, full_matrices=False)
    axis = axes[0] - (axes[0] @ approach) * approach
    length = np.linalg.norm(axis)
    return axis / length if spread[0] > 1.3 * spread[1] and length > 1e-6 else None


def _wrist_pose(hand: Hand, target: ObjectCollider, candidates: ContactCandidates,
                rng: np.random.Generator, curl: np.ndarray, squeeze: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """A wrist pose from a random anchor contact, and the approach direction.

    The approach is against the anchor's normal and the TCP lies inside the part under it
    (at a random depth), where the pads squeeze (`squeeze_centre`). In BAR_SHARE of the
    poses the fingers curl across the part's local long axis (bar grasps); the rest take a
    random roll.
    """
    anchor = int(rng.integers(candidates.count))
    point, normal = candidates.points[anchor], candidates.normals[anchor]
    depth = _depth_below(target, point, normal)
    approach = -normal
    centre = point - normal * depth * rng.uniform(0.3, 0.7) + approach * rng.uniform(*DEPTH_JITTER)
    bar = _bar_axis(candidates, anchor, approach) if rng.random() < BAR_SHARE else None
    if bar is None:
        reference = any_perpendicular(approach)
        roll = rng.uniform(0.0, 2.0 * np.pi)
        bar = np.cos(roll) * reference + np.sin(roll) * cross(approach, reference)
    elif rng.random() < 0.5:
        bar = -bar
    return _placed(hand, approach, bar, centre, curl, squeeze), approach


class _Pinch:
    """Pinches across a flat part (a ring handle): the candidates whose friction cones hold
    the part's thinnest axis, the anchors of wrist poses that close the fingers along it."""

    def __init__(self, target: ObjectCollider, candidates: ContactCandidates, mu: float) -> None:
        self.middle = target.mesh.vertices.mean(axis=0)  # the object's: "outside" is away from it
        self.axis = thin_axis(candidates.points)
        self.anchors = np.zeros(0, dtype=int)
        if self.axis is not None:
            facing = np.abs(candidates.normals @ self.axis)
            self.anchors = np.flatnonzero(facing >= np.cos(np.arctan(mu)))

    def pose(self, hand: Hand, target: ObjectCollider, candidates: ContactCandidates,
             rng: np.random.Generator, curl: np.ndarray, pinch: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
        """A wrist pose whose fingers close along the thin axis through a random anchor,
        the pads' pinch point (`pinch_centre`) in the part's middle there, approaching across
        the axis from outside."""
        anchor = int(rng.choice(self.anchors))
        point, normal = candidates.points[anchor], candidates.normals[anchor]
        depth = _depth_below(target, point, normal)
        # From outside: against the direction from the object's middle to the anchor, across
        # the axis, turned by up to PINCH_TURN about it (a handle is pinched from beyond
        # its cup, or from above or below it).
        outward = point - self.middle
        outward -= (outward @ self.axis) * self.axis
        length = np.linalg.norm(outward)
        reference = outward / length if length > 1e-9 else any_perpendicular(self.axis)
        turn = rng.uniform(-PINCH_TURN, PINCH_TURN)
        approach = -(np.cos(turn) * reference + np.sin(turn) * cross(self.axis, reference))
        centre = point - 0.5 * depth * normal + approach * rng.uniform(*DEPTH_JITTER)
        # The fingers curl about the hand's curl axis: across the approach and the thin axis.
        return _placed(hand, approach, cross(approach, self.axis), centre, curl, pinch), approach


@dataclass
class _FoundPose:
    """A wrist pose that gave a grasp, as the perturbations from it see it."""

    wrist: np.ndarray
    approach: np.ndarray
    pivot: np.ndarray  # the middle of its contacts: what a perturbation turns about
    uses: int = 0
    scale: float = 1.0  # of REFINE_TURN and REFINE_SHIFT


class _Refinable:
    """Wrist poses that gave a grasp, to perturb (a local search beside the random one: a
    pose near a grasp's more often gives one than a random pose does, which fills the
    ranked list). Each is perturbed at most REFINE_USES times, the latest first, about the
    middle of its contacts; a perturbation that gives no grasp narrows the next ones from
    that pose by REFINE_NARROW (a thin ring's grasps lie closer together than a bar's), and
    a grasp found by one inherits its scale."""

    def __init__(self) -> None:
        self.found: list[_FoundPose] = []  # the latest first

    def add(self, wrist: np.ndarray, approach: np.ndarray, pivot: np.ndarray,
            parent: _FoundPose | None) -> None:
        scale = 1.0 if parent is None else parent.scale
        self.found.insert(0, _FoundPose(wrist, approach, pivot, scale=scale))

    def pick(self) -> _FoundPose | None:
        return next((pose for pose in self.found if pose.uses < REFINE_USES), None)

    @staticmethod
    def missed(parent: _FoundPose | None) -> None:
        if parent is not None:
            parent.scale *= REFINE_NARROW

    @staticmethod
    def perturbed(pose: _FoundPose, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The pose's wrist turned about its pivot by a random small rotation and shifted,
        and its approach turned alike."""
        pose.uses += 1
        turn = Rotation.from_rotvec(rng.normal(0.0, pose.scale * REFINE_TURN, 3)).as_matrix()
        moved = np.eye(4)
        moved[:3, :3] = turn @ pose.wrist[:3, :3]
        moved[:3, 3] = (pose.pivot + turn @ (pose.wrist[:3, 3] - pose.pivot)
                        + rng.normal(0.0, pose.scale * REFINE_SHIFT, 3))
        return moved, turn @ pose.approach


def _depth_below(target: ObjectCollider, point: np.ndarray, normal: np.ndarray) -> float:
    """How far the object reaches under a surface point, against its normal (0 if open)."""
    distance, _ = target.first_hits((point - 1e-6 * normal)[None], -normal[None])
    return float(distance[0]) if np.isfinite(distance[0]) else 0.0


def _placed(hand: Hand, approach: np.ndarray, bar: np.ndarray, centre: np.ndarray,
            curl: np.ndarray, squeeze: np.ndarray) -> np.ndarray:
    """The wrist pose with the hand's approach along `approach`, its curl axis along `bar`
    and its squeeze centre at `centre`."""
    rotation = frame_from_axes(approach, bar) @ frame_from_axes(hand.spec.approach_axis, curl).T
    wrist = np.eye(4)
    wrist[:3, :3] = rotation
    wrist[:3, 3] = centre - rotation @ squeeze
    return wrist


def _certified(
    placed_wrenches: np.ndarray, offered_wrenches: np.ndarray, edges: int,
    rng: np.random.Generator, threshold: float,
) -> np.ndarray:
    """Which offered contacts (K, m, 6) the sufficient condition certifies as the next
    finger, given the placed fingers' wrenches (f >= 2, m, 6)."""
    wrenches, tests = placed_wrenches[None], offered_wrenches[None]
    if len(placed_wrenches) == 2:
        bases = sufficient.pair_bases(wrenches, rng, CERTIFY_KEEP, threshold)
        return sufficient.certify_third_finger(bases, tests)[0][0]
    bases = sufficient.placement_bases(wrenches, rng, CERTIFY_KEEP, threshold)
    return sufficient.certify_candidates(bases, tests, sufficient.cone_combinations(edges))[0][0]


class _Reachable:
    """Per finger, the candidate indices it may try at one wrist pose (wrist-frame points
    and normals), worked out when first asked: all of them with pruning off; else those
    inside its RLG sphere, near its sampled workspace and facing its pad."""

    def __init__(self, hand: Hand, points: np.ndarray, normals: np.ndarray, params: GraspParams,
                 pruning: bool) -> None:
        self.hand, self.points, self.normals, self.params = hand, points, normals, params
        self.pruning = pruning
        self.rows: dict[int, np.ndarray] = {}

    def __getitem__(self, finger: int) -> np.ndarray:
        if finger not in self.rows:
            self.rows[finger] = self._compute(finger)
        return self.rows[finger]

    def _compute(self, finger: int) -> np.ndarray:
        if not self.pruning:
            return np.arange(len(self.points))
        workspace = self.hand.workspaces[finger]
        rows = np.flatnonzero(workspace.in_sphere(self.points))
        if rows.size:
            distance, nearest = workspace.tree.query(self.points[rows],
                                                     distance_upper_bound=self._reach(workspace))
            found = np.isfinite(distance)
            rows, nearest = rows[found], nearest[found]
            facing = np.einsum("ij,ij->i", workspace.normals[nearest], -self.normals[rows])
            rows = rows[facing >= np.cos(self.params.pad_alignment + 0.5)]
        return rows

    @staticmethod
    def _reach(workspace) -> float:
        return REACH_SAMPLES * workspace.spacing + IK_RESIDUAL


class _SettledLinks:
    """A test of one finger's contacts at one wrist pose: the links the finger settles (no
    joint left free moves them any more) must not intersect the object. Counts the contacts
    it refused: a pose lost to them is lost to a collision, not to the fingers' reach."""

    def __init__(self, hand: Hand, target: ObjectCollider, wrist: np.ndarray, links: list[str]) -> None:
        self.hand, self.target, self.wrist, self.links = hand, target, wrist, links
        self.refused = 0

    def __call__(self, actuated: np.ndarray) -> bool:
        if self.links and links_touch(self.hand, self.target, self.wrist, actuated, self.links):
            self.refused += 1
            return False
        return True


def _apart(candidates: ContactCandidates, rows: np.ndarray, placed: list, params: GraspParams
           ) -> np.ndarray:
    """`rows` without the candidates closer than min_contact_distance to a placed contact."""
    distance = max(params.min_contact_distance, 1e-9)
    for point, *_ in placed:
        rows = rows[np.linalg.norm(candidates.points[rows] - point, axis=1) >= distance]
    return rows


def _close_finger(
    hand: Hand, target: ObjectCollider, finger: int, posture: np.ndarray, joints: np.ndarray,
    wrist: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, int] | None:
    """Close `joints` from `posture` toward the closed posture until the fingertip link
    touches the object (exact fcl tests along the path, then bisection).

    Returns (posture, contact on the object, point on the link in the link's frame, face,
    gap, the object's face) or None when the link closes without touching. The contact is
    where the link's surface meets the object, so a long distal link touches with the part
    of its pad that gets there first, as a real closing finger does.
    """
    link = hand.spec.fingers[finger].tip_link
    collider = hand.collider
    closed = hand.spec.posture("closed")

    def at(share: float) -> np.ndarray:
        moved = posture.copy()
        moved[joints] = posture[joints] + share * (closed[joints] - posture[joints])
        return moved

    def touches(share: float) -> bool:
        collider.set_link_pose(link, wrist @ hand.model.link_poses_of(at(share), [link])[link])
        return collider.link_intersects(link, target)

    if touches(0.0):
        return None
    shares = np.linspace(0.0, 1.0, CLOSING_STEPS)
    hit = next((k for k in range(1, CLOSING_STEPS) if touches(shares[k])), None)
    if hit is None:
        return None
    low, high = shares[hit - 1], shares[hit]
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if touches(middle) else (middle, high)
    touching = at(low)
    pose = wrist @ hand.model.link_poses_of(touching, [link])[link]
    collider.set_link_pose(link, pose)
    gap, on_link, on_object, face = collider.link_nearest(link, target)
    local = np.linalg.inv(pose) @ np.append(on_link, 1.0)
    return touching, on_object, local[:3], target.mesh.face_normals[face], gap, face


def search_finger_grasps(
    hand: Hand, target: ObjectCollider, candidates: ContactCandidates, params: GraspParams,
    deadline: Deadline, on_part: np.ndarray | None = None, pruning: bool = True,
    first_grasp_by: Deadline | None = None,
) -> HandSearchResult:
    """Multi-finger grasps whose contacts are all on the part (`on_part`: mask over the
    object's faces; None: anywhere on the object); `pruning` False offers every contact to
    every finger (the RLG-off comparison). The search gives up at `first_grasp_by` if it
    has found no grasp by then."""
    start = time.perf_counter()
    result = HandSearchResult()
    rng = np.random.default_rng(params.seed)
    model = hand.model
    count = len(hand.spec.fingers)
    open_posture = hand.spec.posture("open")
    curl, squeeze, pinch_point = curl_axis(hand), squeeze_centre(hand), pinch_centre(hand)
    pinch = _Pinch(target, candidates, params.friction_coefficient)
    moved = links_moved_by_joints(hand)
    refinable = _Refinable()
    parent: _FoundPose | None = None  # the found pose this wrist pose perturbs, if any

    def rejected(reason: str) -> None:
        result.rejections[reason] += 1
        refinable.missed(parent)

    while (len(result.grasps) < params.hand_grasps and result.poses_tried < params.hand_poses
           and not deadline.expired() and not result.gives_up(first_grasp_by)):
        result.poses_tried += 1
        # With REFINE_SHARE 0 no draw is made: the search's random stream is the one of a
        # search without perturbation.
        parent = refinable.pick() if REFINE_SHARE > 0 else None
        if parent is not None and rng.random() >= REFINE_SHARE:
            parent = None  # a random pose this time
        if parent is not None:
            wrist, approach = refinable.perturbed(parent, rng)
        elif pinch.anchors.size and rng.random() < PINCH_SHARE:
            wrist, approach = pinch.pose(hand, target, candidates, rng, curl, pinch_point)
        else:
            wrist, approach = _wrist_pose(hand, target, candidates, rng, curl, squeeze)
        if open_hand_touches(hand, target, wrist, approach) is not None:
            rejected("collision")  # a grasp needs the open hand clear: no finger placed
            continue
        inverse = wrist[:3, :3].T
        points = (candidates.points - wrist[:3, 3]) @ inverse.T
        normals = candidates.normals @ inverse.T
        posture = open_posture.copy()
        fixed = np.zeros(posture.size, dtype=bool)
        placed: dict[int, tuple] = {}  # finger -> (point, normal, face, point on its link)
        lost_to_links = False
        residuals: dict[int, float] = {}
        skipped: set[int] = set()
        reachable = _Reachable(hand, points, normals, params, pruning)
        while len(placed) + len(skipped) < count:
            finger, offered = _next_finger(hand, fixed, placed, skipped, reachable, candidates, params)
            free = model.finger_joints[finger]
            free = free[~fixed[free]]
            guard = _SettledLinks(hand, target, wrist, settled_links(moved, free, fixed))
            if offered is None:
                reached = _closed_contact(hand, target, finger, posture, free, wrist, rng, params,
                                          on_part, guard)
            else:
                reached = _ik_contact(hand, finger, posture, free, points, normals, candidates,
                                      offered, list(placed.values()), rng, params, pruning, guard)
            if reached is None:
                lost_to_links = guard.refused > 0
                # A hand of more than three fingers may grasp with some of them (a precision
                # grasp): the others stay open, and must clear the object like the palm.
                if count - len(skipped) - 1 < MIN_CONTACTS or free.size < IK_DOF:
                    break
                skipped.add(finger)
                continue
            posture, placed[finger], residuals[finger] = reached
            fixed[free] = True
        if len(placed) + len(skipped) < count:
            # The finger that ended the pose reached a contact only with a link in the object.
            rejected("collision" if lost_to_links else "unreachable")
            continue
        used = sorted(placed)
        contacts = [placed[f] for f in used]
        contact_points = np.array([c[0] for c in contacts])
        contact_normals = np.array([c[1] for c in contacts])
        wrenches = primitive_wrenches(contact_points, contact_normals, params.friction_coefficient,
                                      params.cone_edges, candidates.center, candidates.length)
        epsilon = ferrari_canny_epsilon(wrenches.reshape(-1, 6))  # qhull: > 0 iff force-closure
        if epsilon <= 0:
            rejected("no_force_closure")
            continue
        check = check_placement(hand, target, wrist, posture, approach, params.clearance,
                                params.max_penetration)
        if not check.ok:
            rejected(check.reason)
            continue
        refinable.add(wrist, approach, contact_points.mean(axis=0), parent)
        now = time.perf_counter() - start
        result.grasps.append(HandGraspCandidate(
            wrist=wrist, posture=posture.copy(), points=contact_points, normals=contact_normals,
            faces=np.array([c[2] for c in contacts]), pad_points=np.array([c[3] for c in contacts]),
            wrenches=wrenches, approach=approach, epsilon=epsilon,
            ik_residuals=np.array([residuals[f] for f in used]), fingers=np.array(used),
            clearance=check.clearance, penetration=check.penetration,
        ))
        if len(result.grasps) == 1:
            result.time_to_first = now
    return result


def _next_finger(hand: Hand, fixed: np.ndarray, placed: dict, skipped: set, reachable: _Reachable,
                 candidates: ContactCandidates, params: GraspParams) -> tuple[int, np.ndarray | None]:
    """The most constrained finger left and the contacts it is offered: one that can only
    close first (its contact is forced; None), else the one offered the fewest contacts
    (the thumb, typically)."""
    model = hand.model
    left = [f for f in range(len(hand.spec.fingers)) if f not in placed and f not in skipped]
    offers = []
    for finger in left:
        free = model.finger_joints[finger]
        if (~fixed[free]).sum() < IK_DOF:
            return finger, None
        offers.append(_apart(candidates, reachable[finger], list(placed.values()), params))
    best = int(np.argmin([offer.size for offer in offers]))
    return left[best], offers[best]


def _closed_contact(hand: Hand, target: ObjectCollider, finger: int, posture: np.ndarray,
                    free: np.ndarray, wrist: np.ndarray, rng: np.random.Generator,
                    params: GraspParams, on_part: np.ndarray | None = None,
                    clear: Callable[[np.ndarray], bool] = lambda actuated: True):
    """A finger with too few joints to choose its contact: its joints that do not close
    (a spread) are drawn within limits, the others close until the fingertip touches."""
    model = hand.model
    open_posture, closed_posture = hand.spec.posture("open"), hand.spec.posture("closed")
    closing = free[np.abs(closed_posture[free] - open_posture[free]) > 1e-9]
    drawn = free[np.abs(closed_posture[free] - open_posture[free]) <= 1e-9]
    start = posture.copy()
    if rng.random() < 0.5:  # half the poses keep the open posture's spread (fingers opposed)
        start[drawn] = rng.uniform(model.lower[drawn], model.upper[drawn])
    if not model.within_limits(start) or closing.size == 0:
        return None
    hit = _close_finger(hand, target, finger, start, closing, wrist)
    if hit is None:
        return None
    touching, point, local, normal, gap, face = hit
    if on_part is not None and not on_part[face]:
        return None  # it closed on another part: not a grasp of this one
    spec = hand.spec.fingers[finger]
    link = model.link_poses_of(touching, [spec.tip_link])[spec.tip_link]
    pad_normal = wrist[:3, :3] @ link[:3, :3] @ spec.pad_normal
    # The touching side must be the pad's: its normal against the surface's.
    if gap > IK_RESIDUAL or -(pad_normal @ normal) < np.cos(params.pad_alignment):
        return None
    if not clear(touching):
        return None
    return touching, (point, normal, face, local), gap


def _ik_contact(hand: Hand, finger: int, posture: np.ndarray, free: np.ndarray, points: np.ndarray,
                normals: np.ndarray, candidates: ContactCandidates, offered: np.ndarray,
                placed: list, rng: np.random.Generator, params: GraspParams, pruning: bool,
                clear: Callable[[np.ndarray], bool] = lambda actuated: True):
    """A finger that can choose: IK to the offered contacts, the most promising first."""
    model = hand.model
    if offered.size and len(placed) >= 2:
        # The paper's sufficient condition with the fingers already placed: the contacts
        # it certifies make the grasp force-closure whatever the other fingers do.
        placed_wrenches = primitive_wrenches(
            np.array([c[0] for c in placed]), np.array([c[1] for c in placed]),
            params.friction_coefficient, params.cone_edges, candidates.center, candidates.length)
        certified = _certified(placed_wrenches, candidates.wrenches[offered],
                                    candidates.cone_edges, rng, params.threshold)
        offered = np.concatenate([rng.permutation(offered[certified]), rng.permutation(offered[~certified])])
    elif offered.size and placed:
        # The second contact: opposite the first one first (a pinch), then the rest.
        opposition = np.round(candidates.normals[offered] @ placed[0][1], 1)
        offered = offered[np.lexsort((rng.random(offered.size), opposition))]
    elif pruning and offered.size:
        # The contacts nearest the sampled workspace first: their IK starts closest.
        distance = hand.workspaces[finger].tree.query(points[offered])[0]
        offered = offered[np.lexsort((rng.random(offered.size), np.round(distance, 3)))]
    else:
        offered = rng.permutation(offered)
    tries = offered[:IK_TRIES]
    if pruning and tries.size:
        starts = hand.workspaces[finger].nearest_postures(points[tries])
    for k, index in enumerate(tries):
        start = posture.copy()
        if pruning:
            start[free] = starts[k][free]
        spec = hand.spec.fingers[finger]
        if spec.tip_radius > 0:
            # A spherical tip touches where its surface faces the contact: its centre goes
            # tip_radius out along the surface normal.
            target = points[index] + spec.tip_radius * normals[index]
            ik = model.solve_finger(finger, target, -normals[index], start, free, IK_STEPS,
                                    local_point=spec.tip_centre)
        else:
            ik = model.solve_finger(finger, points[index], -normals[index], start, free, IK_STEPS)
        if (ik.residual <= IK_RESIDUAL and ik.normal_angle <= params.pad_alignment
                and model.within_limits(ik.actuated) and clear(ik.actuated)):
            local = spec.pad_point
            if spec.tip_radius > 0:
                link = model.link_poses_of(ik.actuated, [spec.tip_link])[spec.tip_link]
                local = spec.tip_centre - spec.tip_radius * (link[:3, :3].T @ normals[index])
            contact = (candidates.points[index], candidates.normals[index], int(candidates.faces[index]),
                       local)
            return ik.actuated, contact, ik.residual
    return None
