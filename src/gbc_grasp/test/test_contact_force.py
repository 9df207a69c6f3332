"""The payload a hand grasp must hold, the LP force against its weight, and what both do to
the ranked list: against trimesh's mass properties, six separate LPs, and a pinch worked
out by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from scipy.optimize import linprog

from gbc_common.model import ObjectMesh, SegmentedObject
from gbc_grasp.contact_force import (
    GRAVITY,
    GRAVITY_DIRECTIONS,
    Payload,
    object_payload,
    required_normal_force,
)
from gbc_grasp.hand_planner import FORCE_SAFETY, MIN_CONTACT_FORCE, held_share, plan_hand_grasps
from gbc_grasp.params import GraspParams
from gbc_grasp.sampler import part_center_and_length
from gbc_grasp.soft_contact import soft_wrenches
from gbc_grasp.wrench import primitive_wrenches
from gbc_hands import load_hand
from gbc_objects import make_object

MU, EDGES = 0.5, 8


SIZE, SHIFT = np.array([0.04, 0.06, 0.10]), np.array([0.1, -0.2, 0.3])


def _box(faces_from: int = 0, inverted: bool = False) -> ObjectMesh:
    box = trimesh.creation.box(SIZE)
    faces = box.faces[faces_from:, ::-1] if inverted else box.faces[faces_from:]
    return ObjectMesh(box.vertices + SHIFT, np.ascontiguousarray(faces), object_id="box")


def test_a_closed_mesh_weighs_its_enclosed_volume():
    payload = object_payload(_box(), 800.0)
    assert payload.mass == pytest.approx(800.0 * np.prod(SIZE), rel=1e-9)
    np.testing.assert_allclose(payload.center_of_mass, SHIFT, atol=1e-12)


def test_an_inside_out_mesh_weighs_the_same():
    payload = object_payload(_box(inverted=True), 800.0)
    assert payload.mass == pytest.approx(800.0 * np.prod(SIZE), rel=1e-9)
    np.testing.assert_allclose(payload.center_of_mass, SHIFT, atol=1e-12)


def test_an_open_mesh_weighs_its_convex_hull():
    opened = _box(faces_from=2)  # one side of the box missing: its hull is the box
    payload = object_payload(opened, 800.0)
    assert payload.mass == pytest.approx(800.0 * np.prod(SIZE), rel=1e-9)
    np.testing.assert_allclose(payload.center_of_mass, SHIFT, atol=1e-12)


def test_a_flat_sheet_weighs_nothing():
    sheet = ObjectMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float),
                       np.array([[0, 1, 2], [1, 3, 2]]), object_id="sheet")
    assert object_payload(sheet, 1000.0).mass == 0.0


def _one_direction(wrenches: np.ndarray, external: np.ndarray) -> float:
    """The smallest largest normal force that balances one external wrench."""
    contacts, per, _ = wrenches.shape
    count = contacts * per
    cost = np.append(np.zeros(count), 1.0)
    a_eq = np.hstack([wrenches.reshape(count, 6).T, np.zeros((6, 1))])
    a_ub = np.zeros((contacts, count + 1))
    for i in range(contacts):
        a_ub[i, i * per:(i + 1) * per] = 1.0
    a_ub[:, -1] = -1.0
    found = linprog(cost, A_ub=a_ub, b_ub=np.zeros(contacts), A_eq=a_eq, b_eq=-external,
                    bounds=[(0, None)] * (count + 1), method="highs")
    return float(found.x[-1]) if found.status == 0 else float("inf")


def test_the_force_is_the_worst_of_six_separate_balances():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(4, 3)) * 0.03
    normals = points / np.linalg.norm(points, axis=1, keepdims=True)  # a sphere-ish grip
    center, length = points.mean(axis=0), 0.05
    wrenches = primitive_wrenches(points, normals, MU, EDGES, center, length)
    payload = Payload(0.3, np.array([0.01, -0.02, 0.015]))
    separate = []
    for direction in GRAVITY_DIRECTIONS:
        force = payload.mass * GRAVITY * direction
        lever = (payload.center_of_mass - center) / length
        separate.append(_one_direction(wrenches, np.concatenate([force, np.cross(lever, force)])))
    assert required_normal_force(wrenches, payload, center, length) == pytest.approx(max(separate), rel=1e-6)
    doubled = Payload(0.6, payload.center_of_mass)
    assert required_normal_force(wrenches, doubled, center, length) == pytest.approx(2 * max(separate),
                                                                                      rel=1e-6)


def test_a_pinch_through_the_centre_of_mass_needs_its_weight_over_two_mu():
    # Two soft pads on +-x, the centre of mass between them: along x one pad pushes the
    # whole weight; across, friction of both pads carries it, 2 mu N >= m g (the cone's
    # inscribed polygon carries a little less in between its edges).
    points = np.array([[-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]])
    normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    wrenches = soft_wrenches(points, normals, MU, EDGES, np.zeros(3), 0.05, 0.003)
    weight = 0.2 * GRAVITY
    needed = required_normal_force(wrenches, Payload(0.2, np.zeros(3)), np.zeros(3), 0.05)
    assert weight / (2 * MU) - 1e-9 <= needed <= weight / (2 * MU * np.cos(np.pi / EDGES)) + 1e-9


def test_a_grip_that_cannot_balance_the_weight_needs_infinite_force():
    # Two hard contacts have no torque about the line through them.
    points = np.array([[-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]])
    normals = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    wrenches = primitive_wrenches(points, normals, MU, EDGES, np.zeros(3), 0.05)
    off_axis = Payload(0.2, np.array([0.0, 0.03, 0.0]))
    assert required_normal_force(wrenches, off_axis, np.zeros(3), 0.05) == float("inf")


def _labelled(name: str) -> SegmentedObject:
    labelled = make_object(name, seed=101)
    return SegmentedObject(mesh=labelled.mesh, face_labels=labelled.face_part, parts=[],
                           handle_part=labelled.handle_labels[0])


@pytest.mark.parametrize("payload_mass", [0.0, 50.0], ids=["weighed", "too heavy for the hand"])
def test_hand_grasps_are_ranked_by_epsilon_times_the_weight_held(payload_mass):
    hand = load_hand("franka_hand")
    segmented = _labelled("mug")
    params = GraspParams(hand="franka_hand", time_budget=30.0, seed=101, hand_grasps=4,
                         payload_mass=payload_mass)
    plan = plan_hand_grasps(segmented, params)
    weighed = object_payload(segmented.mesh, params.payload_density)
    payload = Payload(payload_mass or weighed.mass, weighed.center_of_mass)
    part = segmented.part_faces(plan.part)
    center, length = part_center_and_length(segmented.mesh, part)
    qualities = [g.grasp_quality for g in plan.grasps]
    assert qualities == sorted(qualities, reverse=True)
    limit = hand.spec.max_finger_force
    for grasp, found in zip(plan.grasps, plan.candidates, strict=True):
        force = required_normal_force(found.wrenches, payload, center, length)
        assert grasp.grasp_quality == pytest.approx(found.epsilon * held_share(hand, force))
        squeeze = min(limit, max(FORCE_SAFETY * force, MIN_CONTACT_FORCE, hand.spec.min_finger_force))
        assert grasp.max_contact_force == pytest.approx(squeeze, rel=1e-5)
        if payload_mass:
            assert force > limit and grasp.grasp_quality < grasp.epsilon
            assert grasp.max_contact_force == pytest.approx(limit)
    if not payload_mass:
        # A mug of water-dense ceramic needs far less than the Franka's 70 N when held in
        # the handle's plane; pinched across the ring, its weight's torque about the closing
        # axis meets only the pads' torsional friction, and such a grasp ranks lower.
        assert plan.grasps[0].max_contact_force < limit


def test_a_set_payload_mass_replaces_the_weighed_one():
    segmented = _labelled("hammer")
    light, heavy = (plan_hand_grasps(segmented, GraspParams(hand="franka_hand", time_budget=30.0, seed=101,
                                                            hand_grasps=2, payload_mass=mass))
                    for mass in (0.05, 0.5))
    for a, b in zip(light.grasps, heavy.grasps, strict=True):
        assert a.max_contact_force <= b.max_contact_force
    assert dataclasses.replace(GraspParams(), payload_mass=0.0).payload_density == 1000.0


def test_no_grasp_asks_less_than_the_hands_least_grip():
    hand = load_hand("robotiq_2f85")
    assert hand.spec.min_finger_force == 20.0  # the 2F-85's data sheet: 20 to 235 N
    params = GraspParams(hand="robotiq_2f85", time_budget=30.0, seed=101, hand_grasps=2, payload_mass=0.01)
    plan = plan_hand_grasps(_labelled("hammer"), params)
    assert all(g.max_contact_force == pytest.approx(20.0) for g in plan.grasps)
