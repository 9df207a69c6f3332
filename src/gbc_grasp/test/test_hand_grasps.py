"""Hand grasps: every returned grasp re-checked independently of the search that made it.

For each shipped hand on a procedural hammer (a handle all of them grasp at this seed):
FK of the returned joints puts every pad on its contact within 1 mm; the links other
than the fingertips keep the clearance from the object (checked with trimesh's own fcl
collision manager, not the search's colliders);
the LP says force closure; the list is ranked. A placement pushed into the object is
rejected; a part wider than the jaw answers HAND_APERTURE; a bad hand name is refused.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Part, SegmentedObject
from gbc_grasp import hand_planner
from gbc_grasp.closure import lp_force_closure
from gbc_grasp.hand_placement import (
    check_placement,
    links_moved_by_joints,
    settled_links,
    thin_axis,
    tip_links,
)
from gbc_grasp.hand_planner import plan_grasps, plan_hand_grasps
from gbc_grasp.hand_result import HandSearchResult
from gbc_grasp.params import GraspParams
from gbc_hands import ObjectCollider, hand_names, load_hand
from gbc_objects import make_object

# The search stops at hand_grasps; the budget is only a cap a slow machine should not reach.
PARAMS = GraspParams(time_budget=30.0, seed=101, hand_grasps=3)


def _labelled(name: str) -> SegmentedObject:
    labelled = make_object(name, seed=101)  # ground-truth parts: the test is of the hand search
    return SegmentedObject(mesh=labelled.mesh, face_labels=labelled.face_part, parts=[],
                           handle_part=labelled.handle_labels[0])


@pytest.fixture(scope="module")
def mug() -> SegmentedObject:
    return _labelled("mug")


@pytest.fixture(scope="module")
def hammer() -> SegmentedObject:
    return _labelled("hammer")


def _wrist(grasp) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(grasp.grasp_pose.orientation).as_matrix()
    pose[:3, 3] = grasp.grasp_pose.position
    return pose


@pytest.mark.parametrize("name", hand_names())
def test_every_returned_hand_grasp_rechecks(hammer: SegmentedObject, name: str) -> None:
    hand = load_hand(name)
    plan = plan_hand_grasps(hammer, dataclasses.replace(PARAMS, hand=name))
    assert plan.grasps, "no grasp"
    qualities = [g.grasp_quality for g in plan.grasps]
    assert qualities == sorted(qualities, reverse=True)
    reference = trimesh.collision.CollisionManager()
    reference.add_object("object", trimesh.Trimesh(hammer.mesh.vertices, hammer.mesh.faces, process=False))
    tips = set(tip_links(hand))
    for grasp, found in zip(plan.grasps, plan.candidates, strict=True):
        assert grasp.hand_name == name and grasp.force_closure
        assert grasp.grasp_posture.joint_names == list(hand.spec.actuated_joints)
        posture = np.array(grasp.grasp_posture.positions)
        assert hand.model.within_limits(posture)
        wrist = _wrist(grasp)
        poses = hand.model.link_poses(posture)
        # The touching point of each fingertip link (its pad point, or where a closing
        # finger's link met the object), moved by FK of the returned joints.
        fingers = [hand.spec.fingers[c.finger] for c in grasp.contacts]
        assert len(fingers) >= min(3, len(hand.spec.fingers))
        pads = np.array([(wrist @ poses[f.tip_link] @ np.append(local, 1.0))[:3]
                         for f, local in zip(fingers, found.pad_points, strict=True)])
        contacts = np.array([c.position for c in grasp.contacts])
        assert np.linalg.norm(pads - contacts, axis=1).max() <= 1e-3
        # Every contact, closing fingers' included, is on the part the grasp names.
        faces = np.array([c.face for c in grasp.contacts])
        assert np.all(hammer.face_labels[faces] == grasp.handle_part), faces
        assert lp_force_closure(found.wrenches.reshape(-1, 6))
        for link, mesh in hand.collider.meshes.items():
            if link in tips:
                continue
            distance = reference.min_distance_single(mesh, transform=wrist @ poses[link])
            assert distance >= PARAMS.clearance - 1e-6, f"{link} is {distance} m from the object"
        approach = np.asarray(grasp.pre_grasp_approach.direction)
        np.testing.assert_allclose(np.linalg.norm(approach), 1.0, atol=1e-9)
        assert grasp.max_contact_force > 0


def test_a_placement_pushed_into_the_object_is_rejected(mug: SegmentedObject) -> None:
    name = "franka_hand"
    hand = load_hand(name)
    plan = plan_hand_grasps(mug, dataclasses.replace(PARAMS, hand=name))
    found = plan.candidates[0]
    target = ObjectCollider(mug.mesh.vertices, mug.mesh.faces)
    assert check_placement(hand, target, found.wrist, found.posture, found.approach,
                           PARAMS.clearance, PARAMS.max_penetration).ok
    pushed = found.wrist.copy()
    pushed[:3, 3] += 0.03 * found.approach  # 3 cm further in along the approach
    check = check_placement(hand, target, pushed, found.posture, found.approach,
                            PARAMS.clearance, PARAMS.max_penetration)
    assert not check.ok and check.reason == "collision"


def test_a_part_wider_than_the_jaw_answers_hand_aperture() -> None:
    box = trimesh.creation.box((0.3, 0.3, 0.3))
    mesh = ObjectMesh(vertices=box.vertices, faces=box.faces, object_id="box")
    segmented = SegmentedObject(mesh=mesh, face_labels=np.zeros(len(box.faces), dtype=int), parts=[],
                                handle_part=0)
    with pytest.raises(GbcError) as raised:
        plan_grasps(segmented, dataclasses.replace(PARAMS, hand="franka_hand", time_budget=2.0))
    assert raised.value.code == ErrorCode.HAND_APERTURE
    assert "aperture" in str(raised.value)


@pytest.mark.parametrize("stop", ["deadline", "cancel"])
def test_a_search_the_request_stops_answers_timeout_or_canceled(mug: SegmentedObject, stop: str) -> None:
    # Friction 0.01 gives the Barrett hand no force closure on the mug (600 wrist poses take
    # about 3 s): with no cap on the poses, only the request can end this 30 s search, and
    # 2 s leaves the search room to start however slow the machine.
    fruitless = dataclasses.replace(PARAMS, hand="barrett_bh282", friction_coefficient=0.01,
                                    hand_poses=1_000_000)
    load_hand("barrett_bh282")  # loaded before the clock starts: the deadline falls in the search
    if stop == "deadline":
        deadline = Deadline(2.0)
    else:
        deadline = Deadline(None)
        threading.Timer(2.0, deadline.cancel).start()
    started = time.monotonic()
    with pytest.raises(GbcError) as raised:
        plan_grasps(mug, fruitless, deadline)
    assert time.monotonic() - started < 10.0
    expected = ErrorCode.TIMEOUT if stop == "deadline" else ErrorCode.CANCELED
    assert raised.value.code == expected and raised.value.stage == "grasp", str(raised.value)
    assert "barrett_bh282" in str(raised.value) and "wrist poses" in str(raised.value)


@pytest.mark.parametrize("poses", [0, 5])
def test_a_search_whose_own_budget_runs_out_says_what_it_tried(mug: SegmentedObject, monkeypatch,
                                                                 poses: int) -> None:
    # A jaw search that spends its whole budget, having tried `poses` wrist poses.
    def spent(hand, target, candidates, params, deadline, on_part=None, first_grasp_by=None):
        while not deadline.expired():
            time.sleep(0.01)
        result = HandSearchResult(poses_tried=poses)
        result.rejections["unreachable"] += poses
        return result

    monkeypatch.setattr(hand_planner, "search_jaw_grasps", spent)
    params = dataclasses.replace(PARAMS, hand="franka_hand", time_budget=0.05, fallback_to_next_part=False)
    with pytest.raises(GbcError) as raised:
        plan_grasps(mug, params)
    if poses == 0:  # nothing tried proves nothing about the part
        assert raised.value.code == ErrorCode.TIMEOUT and "before any wrist pose" in str(raised.value)
    else:
        assert raised.value.code == ErrorCode.HAND_UNREACHABLE
        assert "5 wrist poses" in str(raised.value) and "own budget of 0.05 s ran out" in str(raised.value)
    assert raised.value.stage == "grasp"


def test_a_handle_with_no_grasp_in_its_share_of_the_budget_gives_way_to_the_next_part(
        mug: SegmentedObject, monkeypatch) -> None:
    # The handle's search finds nothing (it runs until it gives up); the next part's is the
    # real search. The next part must get time left to find its grasps.
    labels = np.unique(mug.face_labels)
    mug = dataclasses.replace(mug, parts=[
        Part(int(label), int((mug.face_labels == label).sum()),
             handle_score=1.0 if label == mug.handle_part else 0.0) for label in labels])
    real_search = hand_planner.search_jaw_grasps
    calls = []

    def search(hand, target, candidates, params, deadline, on_part=None, first_grasp_by=None):
        handle = bool(on_part[mug.part_faces(mug.handle_part)].all())
        calls.append(handle)
        if not handle:
            return real_search(hand, target, candidates, params, deadline, on_part, first_grasp_by)
        result = HandSearchResult(poses_tried=1)
        result.rejections["unreachable"] += 1
        while not (deadline.expired() or result.gives_up(first_grasp_by)):
            time.sleep(0.005)
        calls.append(deadline.remaining())
        return result

    monkeypatch.setattr(hand_planner, "search_jaw_grasps", search)
    params = dataclasses.replace(PARAMS, hand="franka_hand", time_budget=4.0, first_grasp_share=0.5)
    plan = plan_hand_grasps(mug, params)
    assert calls[0] is True and calls[2] is False
    assert 1.0 < calls[1] <= 2.0  # it gave up with about half the budget left, not at its end
    assert plan.part != mug.handle_part and plan.grasps
    assert all(plan.part == mug.face_labels[c.face] for g in plan.grasps for c in g.contacts)


def test_the_last_part_searches_to_the_end_of_the_budget(mug: SegmentedObject, monkeypatch) -> None:
    given = []

    def search(hand, target, candidates, params, deadline, on_part=None, first_grasp_by=None):
        given.append(first_grasp_by)
        return HandSearchResult()

    monkeypatch.setattr(hand_planner, "search_jaw_grasps", search)
    params = dataclasses.replace(PARAMS, hand="franka_hand", time_budget=1.0, fallback_to_next_part=False)
    with pytest.raises(GbcError):
        plan_hand_grasps(mug, params)
    assert given == [None]


def test_a_bad_hand_name_is_refused(mug: SegmentedObject) -> None:
    with pytest.raises(GbcError) as raised:
        plan_grasps(mug, dataclasses.replace(PARAMS, hand="no_such_hand"))
    assert raised.value.code == ErrorCode.INVALID_PARAMETER
    assert "no_such_hand" in str(raised.value)


def test_point_contacts_stay_available_with_hand_none(mug: SegmentedObject) -> None:
    grasps = plan_grasps(mug, dataclasses.replace(PARAMS, hand="none", time_budget=2.0))
    assert len(grasps) == 1 and grasps[0].hand_name == "none"
    contacts = np.array([c.position for c in grasps[0].contacts])
    np.testing.assert_allclose(grasps[0].grasp_pose.position, contacts.mean(axis=0))


@pytest.mark.parametrize("name", ["barrett_bh282", "franka_hand"])
def test_contacts_stay_on_the_grasped_part(mug: SegmentedObject, name: str) -> None:
    """A mug's handle closes onto its body: fingers that close until they touch (Barrett)
    and jaw rays that cross the hole (Franka) must not count a touch of the body; no grasp
    of the handle at all is an honest answer."""
    try:
        plan = plan_hand_grasps(mug, dataclasses.replace(PARAMS, hand=name, hand_poses=300))
    except GbcError as error:
        assert error.code in (ErrorCode.HAND_UNREACHABLE, ErrorCode.NO_FORCE_CLOSURE), error
        return
    for grasp in plan.grasps:
        faces = np.array([c.face for c in grasp.contacts])
        assert np.all(mug.face_labels[faces] == grasp.handle_part), (grasp.id, faces)


def test_a_hollow_cup_narrower_than_the_jaw_is_grasped_round_its_outside():
    """A thin-walled can (5.4 cm across, 2 mm wall, capped, no handle): the Franka jaw
    (7.8 cm) squeezes it across the whole body; pinching the wall alone would put a finger
    inside."""
    outer = trimesh.creation.cylinder(radius=0.027, height=0.12, sections=64)
    inner = trimesh.creation.cylinder(radius=0.025, height=0.12, sections=64)
    inner.invert()
    cup = trimesh.util.concatenate([outer, inner])
    segmented = SegmentedObject(
        mesh=ObjectMesh(cup.vertices, cup.faces, object_id="cup"),
        face_labels=np.zeros(len(cup.faces), dtype=np.int64), parts=[], handle_part=0)
    plan = plan_hand_grasps(segmented, dataclasses.replace(PARAMS, hand="franka_hand"))
    widths = [np.linalg.norm(c.points[1] - c.points[0]) for c in plan.candidates]
    assert min(widths) > 0.05, widths  # across the body, not across the 2 mm wall
    for candidate in plan.candidates:
        assert lp_force_closure(candidate.wrenches.reshape(-1, 6))


def _bar_before_a_wall(gap: float, radius: float = 0.008) -> SegmentedObject:
    """A 30 cm bar (the part to grasp) `gap` in front of a wall (another part): a handle
    next to its cup, where fingers reaching past the bar meet what is behind it."""
    bar = trimesh.creation.cylinder(radius=radius, height=0.3, sections=48)
    wall = trimesh.creation.box(extents=(0.01, 0.2, 0.3))
    wall.apply_translation((radius + gap + 0.005, 0.0, 0.0))
    mesh = trimesh.util.concatenate([bar, wall])
    labels = np.r_[np.zeros(len(bar.faces), dtype=np.int64), np.ones(len(wall.faces), dtype=np.int64)]
    return SegmentedObject(mesh=ObjectMesh(mesh.vertices, mesh.faces, object_id="bar"),
                           face_labels=labels, parts=[], handle_part=0)


def _ring_beside_a_cup(major: float = 0.016, minor: float = 0.005, cup_radius: float = 0.027,
                      height: float = 0.07) -> SegmentedObject:
    """A ring handle (by default 4.2 cm across, 1 cm thick) in the x-z plane on a cup's side."""
    ring = trimesh.creation.torus(major_radius=major, minor_radius=minor, major_sections=48,
                                  minor_sections=16)
    ring.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0]))
    ring.apply_translation((cup_radius + major - minor / 2, 0.0, height / 2 + 0.005))
    cup = trimesh.creation.cylinder(radius=cup_radius, height=height, sections=64)
    cup.apply_translation((0.0, 0.0, height / 2))
    mesh = trimesh.util.concatenate([ring, cup])
    labels = np.r_[np.zeros(len(ring.faces), dtype=np.int64), np.ones(len(cup.faces), dtype=np.int64)]
    return SegmentedObject(mesh=ObjectMesh(mesh.vertices, mesh.faces, object_id="ring"),
                           face_labels=labels, parts=[], handle_part=0)


@pytest.mark.parametrize("name", ["franka_hand", "robotiq_2f85"])
def test_a_ring_handle_is_also_closed_on_across_its_plane(name: str, monkeypatch) -> None:
    """Pads flat on the ring: some grasps close along the ring's normal (the part's thinnest
    axis). The pairs along the candidates' normals alone close along diameters of the bar's
    section, none of them square to the ring."""
    import gbc_grasp.jaw_search as jaw_search

    segmented = _ring_beside_a_cup()
    params = dataclasses.replace(PARAMS, hand=name, hand_grasps=6, fallback_to_next_part=False, seed=0)

    def closings(plan) -> np.ndarray:
        return np.array([abs(c.points[1] - c.points[0])[1] / np.linalg.norm(c.points[1] - c.points[0])
                         for c in plan.candidates])

    plan = plan_hand_grasps(segmented, params)
    assert len(plan.grasps) == 6 and plan.part == 0
    assert closings(plan).max() > np.cos(np.radians(1.0)), closings(plan)
    for candidate in plan.candidates:
        assert lp_force_closure(candidate.wrenches.reshape(-1, 6))
    monkeypatch.setattr(jaw_search, "thin_axis_pairs", lambda *args: [])
    along_normals = plan_hand_grasps(segmented, params)
    assert closings(along_normals).max() < np.cos(np.radians(5.0)), closings(along_normals)


def test_a_multi_finger_hand_pinches_a_ring_handle_across_its_plane(monkeypatch) -> None:
    """The Allegro on a 6 cm ring beside an 8 cm cup, every wrist pose a pinch (the fingers
    closing along the ring's normal, approaching from beyond the cup): grasps on every seed,
    each with contacts on both faces of the ring."""
    import gbc_grasp.finger_search as finger_search

    monkeypatch.setattr(finger_search, "PINCH_SHARE", 1.0)
    segmented = _ring_beside_a_cup(major=0.025, minor=0.006, cup_radius=0.04, height=0.12)
    for seed in range(3):
        params = dataclasses.replace(PARAMS, hand="allegro_right", fallback_to_next_part=False,
                                     seed=seed, time_budget=120.0)
        plan = plan_hand_grasps(segmented, params)
        assert plan.part == 0 and plan.grasps
        for grasp, candidate in zip(plan.grasps, plan.candidates, strict=True):
            assert np.all(segmented.face_labels[[c.face for c in grasp.contacts]] == 0)
            assert lp_force_closure(candidate.wrenches.reshape(-1, 6))
            # Contacts on both faces of the ring: the fingers oppose each other along its normal.
            sides = np.sign(candidate.points[:, 1] - segmented.mesh.vertices[:, 1].mean())
            assert sides.min() < 0 < sides.max()


def test_a_round_bar_has_no_thin_axis() -> None:
    bar = trimesh.creation.cylinder(radius=0.008, height=0.3, sections=48).sample(2000, seed=0)
    plate = trimesh.creation.box(extents=(0.1, 0.05, 0.01)).sample(2000, seed=0)
    assert thin_axis(bar) is None
    np.testing.assert_allclose(np.abs(thin_axis(plate)), [0.0, 0.0, 1.0], atol=1e-2)


@pytest.mark.parametrize("name", ["franka_hand", "robotiq_2f85"])
def test_a_bar_close_to_a_wall_is_held_nearer_the_fingertips(name: str, monkeypatch) -> None:
    """4 mm behind the bar, pads centred on it put the fingers into the wall: the jaw backs
    off and holds the bar nearer its fingertips; every grasp still re-checks exactly."""
    import gbc_grasp.jaw_search as jaw_search

    segmented = _bar_before_a_wall(0.004)
    params = dataclasses.replace(PARAMS, hand=name, fallback_to_next_part=False)
    hand = load_hand(name)
    plan = plan_hand_grasps(segmented, params)
    reference = trimesh.collision.CollisionManager()
    reference.add_object("object", trimesh.Trimesh(segmented.mesh.vertices, segmented.mesh.faces,
                                                   process=False))
    tips = set(tip_links(hand))
    for grasp, found in zip(plan.grasps, plan.candidates, strict=True):
        assert np.all(segmented.face_labels[[c.face for c in grasp.contacts]] == 0)
        wrist, posture = _wrist(grasp), np.array(grasp.grasp_posture.positions)
        poses = hand.model.link_poses(posture)
        pads = np.array([(wrist @ poses[hand.spec.fingers[c.finger].tip_link] @ np.append(local, 1.0))[:3]
                         for c, local in zip(grasp.contacts, found.pad_points, strict=True)])
        contacts = np.array([c.position for c in grasp.contacts])
        assert np.linalg.norm(pads - contacts, axis=1).max() <= 1e-3
        assert lp_force_closure(found.wrenches.reshape(-1, 6))
        for link, mesh in hand.collider.meshes.items():
            if link not in tips:
                distance = reference.min_distance_single(mesh, transform=wrist @ poses[link])
                assert distance >= params.clearance - 1e-6, f"{link} is {distance} m from the object"
    monkeypatch.setattr(jaw_search, "MIN_PULL_BACK", 1.0)  # pads centred on the pair only
    with pytest.raises(GbcError) as error:
        plan_hand_grasps(segmented, params)
    assert error.value.code == ErrorCode.HAND_COLLISION


def test_a_found_grasps_pose_is_perturbed_about_its_contacts_middle_ever_narrower() -> None:
    from gbc_grasp.finger_search import REFINE_NARROW, REFINE_USES, _Refinable

    wrist = np.eye(4)
    wrist[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 0.1]).as_matrix()
    wrist[:3, 3] = [0.1, 0.0, 0.2]
    approach, pivot = wrist[:3, 2].copy(), np.array([0.1, 0.0, 0.3])
    refinable = _Refinable()
    refinable.add(wrist, approach, pivot, None)
    rng = np.random.default_rng(0)
    for _ in range(REFINE_USES):
        entry = refinable.pick()
        moved, turned = _Refinable.perturbed(entry, rng)
        _Refinable.missed(entry)
        turn = moved[:3, :3] @ wrist[:3, :3].T
        # A rigid motion near the grasp: the approach turns with the hand, and the hand's
        # offset from the contacts' middle keeps its length up to the shift.
        np.testing.assert_allclose(turned, turn @ approach, atol=1e-12)
        assert np.linalg.norm(Rotation.from_matrix(turn).as_rotvec()) < 1.0
        offset = np.linalg.norm(moved[:3, 3] - pivot) - np.linalg.norm(wrist[:3, 3] - pivot)
        assert abs(offset) < 0.05
    assert refinable.pick() is None  # each found pose is perturbed REFINE_USES times at most
    # Each perturbation that gave no grasp narrowed the next; a grasp found by the last one
    # would start from that narrower scale.
    assert entry.scale == pytest.approx(REFINE_NARROW ** REFINE_USES)
    refinable.add(moved, turned, pivot, entry)
    assert refinable.pick().scale == entry.scale


def test_perturbing_found_grasps_fills_the_list_in_fewer_wrist_poses(hammer: SegmentedObject,
                                                                     monkeypatch) -> None:
    """The Allegro on the hammer's handle: with half the poses perturbing found grasps, the
    list of 8 fills in fewer wrist poses than with random poses only; every grasp re-checks."""
    import gbc_grasp.finger_search as finger_search

    params = dataclasses.replace(PARAMS, hand="allegro_right", hand_grasps=8, hand_poses=600,
                                 fallback_to_next_part=False, time_budget=120.0)
    refined = plan_hand_grasps(hammer, params)
    assert len(refined.grasps) == 8
    for candidate in refined.candidates:
        assert lp_force_closure(candidate.wrenches.reshape(-1, 6))
    wrists = np.array([c.wrist for c in refined.candidates])
    assert len(np.unique(np.round(wrists, 9), axis=0)) == 8  # distinct poses, not one repeated
    monkeypatch.setattr(finger_search, "REFINE_SHARE", 0.0)
    random_only = plan_hand_grasps(hammer, params)
    assert len(random_only.grasps) == 8
    assert refined.search.poses_tried < 0.75 * random_only.search.poses_tried, (
        refined.search.poses_tried, random_only.search.poses_tried)


@pytest.mark.parametrize(("name", "expected"), [
    # The Barrett's spread (joint 0) also turns the second finger's knuckle, which is then settled.
    ("barrett_bh282", ["bh_finger_11_link", "bh_finger_12_link", "bh_finger_21_link"]),
    ("allegro_right", ["link_0.0", "link_1.0", "link_2.0", "link_3.0"]),
])
def test_the_links_a_placed_finger_settles_are_those_no_free_joint_moves(name: str, expected: list) -> None:
    hand = load_hand(name)
    moved = links_moved_by_joints(hand)
    first = hand.model.finger_joints[0]
    assert settled_links(moved, first, np.zeros(len(moved), dtype=bool)) == expected


def test_a_finger_whose_settled_links_touch_the_object_is_not_placed(hammer: SegmentedObject,
                                                                     monkeypatch) -> None:
    import gbc_grasp.finger_search as finger_search

    params = dataclasses.replace(PARAMS, hand="allegro_right", fallback_to_next_part=False, hand_poses=40)
    assert plan_hand_grasps(hammer, params).grasps
    monkeypatch.setattr(finger_search, "links_touch", lambda *args: True)
    with pytest.raises(GbcError) as error:
        plan_hand_grasps(hammer, params)
    # Fingers that reach contacts only with a link in the object: a collision.
    assert error.value.code == ErrorCode.HAND_COLLISION


def test_a_finger_whose_settled_links_touch_tries_its_next_contact(hammer: SegmentedObject,
                                                                  monkeypatch) -> None:
    """Each finger's first reached contact is refused (as if a link sank into the object):
    fingers go on to their next contacts, and some still reach one."""
    import gbc_grasp.finger_search as finger_search

    state = {"refuse": False, "refused": False}
    outcomes = []
    real_touch, real_ik = finger_search.links_touch, finger_search._ik_contact

    def refusing_touch(*args) -> bool:
        if state["refuse"]:
            state.update(refuse=False, refused=True)
            return True
        return real_touch(*args)

    def refusing_first(*args, **kwargs):
        state.update(refuse=True, refused=False)
        reached = real_ik(*args, **kwargs)
        outcomes.append((state["refused"], reached is not None))
        state["refuse"] = False
        return reached

    monkeypatch.setattr(finger_search, "links_touch", refusing_touch)
    monkeypatch.setattr(finger_search, "_ik_contact", refusing_first)
    params = dataclasses.replace(PARAMS, hand="allegro_right", fallback_to_next_part=False, hand_poses=60)
    try:
        plan_hand_grasps(hammer, params)
    except GbcError:
        pass  # whether a whole grasp is found does not matter here
    assert (True, True) in outcomes  # a contact refused, then another one reached


def test_a_pose_whose_open_hand_touches_the_object_places_no_finger(hammer: SegmentedObject,
                                                                     monkeypatch) -> None:
    import gbc_grasp.finger_search as finger_search

    def no_ik(*args, **kwargs):
        raise AssertionError("a finger was placed for a pose whose open hand touches the object")

    monkeypatch.setattr(finger_search, "open_hand_touches", lambda *args: "open hand touches")
    monkeypatch.setattr(finger_search, "_ik_contact", no_ik)
    monkeypatch.setattr(finger_search, "_closed_contact", no_ik)
    params = dataclasses.replace(PARAMS, hand="allegro_right", fallback_to_next_part=False, hand_poses=40)
    with pytest.raises(GbcError) as error:
        plan_hand_grasps(hammer, params)
    assert error.value.code == ErrorCode.HAND_COLLISION
    assert "40 wrist poses" in str(error.value)


@pytest.mark.parametrize("name", ["allegro_right", "barrett_bh282"])
def test_a_multi_finger_grasp_closes_from_a_pre_shape_clear_of_the_object(hammer: SegmentedObject,
                                                                          name: str) -> None:
    """The pre-grasp posture backs each pad off its contact along the normal, and the hand
    there, at the pre-grasp pose and all along its closing motion, touches nothing (trimesh's
    collision manager, at other fractions of the motion than the planner's)."""
    hand = load_hand(name)
    plan = plan_hand_grasps(hammer, dataclasses.replace(PARAMS, hand=name))
    assert plan.grasps, "no grasp"
    reference = trimesh.collision.CollisionManager()
    reference.add_object("object", trimesh.Trimesh(hammer.mesh.vertices, hammer.mesh.faces, process=False))
    open_posture = np.asarray(hand.spec.posture("open"))
    shaped = 0
    for grasp in plan.grasps:
        shape = np.array(grasp.pre_grasp_posture.positions)
        closed = np.array(grasp.grasp_posture.positions)
        assert hand.model.within_limits(shape)
        if np.allclose(shape, open_posture):
            continue
        shaped += 1
        wrist = _wrist(grasp)
        pre_grasp = wrist.copy()
        approach = grasp.pre_grasp_approach
        pre_grasp[:3, 3] -= approach.desired_distance * np.asarray(approach.direction)
        sweep = [(wrist, shape + s * (closed - shape)) for s in np.linspace(0, 0.7, 8)]
        placements = [(pre_grasp, shape), *sweep]
        for pose, posture in placements:
            links = hand.model.link_poses(posture)
            for link, mesh in hand.collider.meshes.items():
                assert not reference.in_collision_single(mesh, transform=pose @ links[link]), link
        pads, _ = hand.model.pad_frames(shape)
        for contact in grasp.contacts:
            pad = (wrist @ np.append(pads[contact.finger], 1.0))[:3]
            away = np.dot(pad - np.asarray(contact.position), contact.normal)
            assert away >= 0.005, f"finger {contact.finger}'s pad is {away * 1e3:.1f} mm out along its normal"
    assert shaped >= len(plan.grasps) / 2, f"{shaped} of {len(plan.grasps)} grasps pre-shaped"
