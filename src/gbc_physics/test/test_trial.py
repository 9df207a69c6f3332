"""The physics check on cases whose answer is known: a box pinched by the Franka Hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.headless import import_mujoco
from gbc_common.model import ObjectMesh, Posture
from gbc_hands.catalog import load_hand
from gbc_physics import SimulationParams, Simulator
from gbc_physics.params import GRAVITY
from gbc_physics.trial import TEST_NAMES, simulate_grasp
from gbc_physics.validate import grasp_to_simulate

mujoco = import_mujoco()


@pytest.fixture(scope="module")
def simulator() -> Simulator:
    return Simulator()


def test_a_pinched_box_holds_in_every_test(box, simulator, pinch):
    result = simulator.simulate(box, pinch(), SimulationParams())
    assert [t.name for t in result.tests] == list(TEST_NAMES)
    assert result.held and result.held_share == 1.0
    assert result.fingers_after_squeeze == 2
    assert result.displacement < 0.005 and result.rotation < 5.0


def test_closing_on_air_does_not_hold(box, simulator, pinch):
    result = simulator.simulate(box, pinch(opening=0.04), SimulationParams())  # stays open
    assert not result.held
    assert result.fingers_after_squeeze == 0
    assert result.held_share < 0.5


def test_one_face_only_does_not_hold(box, simulator, pinch):
    # The wrist 4.5 cm to the side: one finger reaches the +y face, the other closes on air.
    result = simulator.simulate(box, pinch(sideways=0.045), SimulationParams())
    assert not result.held
    assert result.fingers_after_squeeze < 2


def test_an_object_heavier_than_the_grip_slips(box, simulator, pinch, half):
    hand = load_hand("franka_hand")
    volume = float(np.prod(2 * half))
    # Friction can carry at most 2 mu F; make the box weigh twice that.
    density = 2.0 * 2 * 0.5 * hand.spec.max_finger_force / GRAVITY / volume
    heavy = simulator.simulate(box, pinch(), SimulationParams(density=density))
    assert not heavy.held
    lift = heavy.tests[0]
    assert lift.name == "lift_shake" and not lift.held and lift.displacement > 0.02


def test_a_grip_well_inside_its_friction_limit_does_not_creep(box, simulator, pinch, half):
    # A third of what friction can carry: the box must stay put, not slide slowly through
    # the pads as MuJoCo's soft contacts let it without the noslip pass (3 mm here).
    hand = load_hand("franka_hand")
    density = 0.3 * 2 * 0.5 * hand.spec.max_finger_force / GRAVITY / float(np.prod(2 * half))
    result = simulator.simulate(box, pinch(), SimulationParams(density=density))
    assert result.held
    assert max(t.displacement for t in result.tests) < 5e-4


def test_the_arm_holds_the_wrist_where_it_is_told_under_the_load(box, simulator, pinch, half):
    # A box near the grip's limit loads the wrist; the arm's weld must not give (its anchor at
    # the root link, not a metre off it) or the hand's own sag would be scored as a slip.
    hand = load_hand("franka_hand")
    density = 0.3 * 2 * 0.5 * hand.spec.max_finger_force / GRAVITY / float(np.prod(2 * half))
    params = SimulationParams(density=density, record_every=25)
    grasp = pinch()
    result = simulator.simulate(box, grasp, params)
    scene = simulator.scene(box, hand, params)
    root = scene.model.body(scene.root_body).name
    target = grasp_to_simulate(grasp, hand).wrist @ scene.root_in_wrist
    gravity_frames = [f for f in result.frames if f.phase.startswith("gravity")]
    assert gravity_frames
    sag = max(float(np.linalg.norm(f.link_poses[root][:3, 3] - target[:3, 3])) for f in gravity_frames)
    assert sag < 2e-4  # m; anchored a metre off, it gives 0.6 mm here (27 mm under a 0.8 kg bottle)
    assert result.held


def _squeezed_finger_forces(scene, grasp) -> list[float]:
    """Each finger's summed normal force on the object after approach, close and squeeze
    (the tests after them cut to one step each)."""
    params = scene.params
    scene.params = dataclasses.replace(params, lift_time=params.timestep, shake_time=params.timestep,
                                       settle_time=params.timestep, gravity_time=params.timestep)
    try:
        simulate_grasp(scene, grasp)
    finally:
        scene.params = params
    model, data = scene.model, scene.data  # the last step's contacts and forces, as simulated
    per_body: dict[int, float] = {}
    force = np.zeros(6)
    for index in range(data.ncon):
        contact = data.contact[index]
        bodies = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
        if scene.object_body in bodies:
            mujoco.mj_contactForce(model, data, index, force)
            other = (bodies - {scene.object_body}).pop()
            per_body[other] = per_body.get(other, 0.0) + force[0]
    return [f for body, f in per_body.items() if body in scene.finger_of_body]


def test_the_squeeze_is_capped_by_the_hands_force_limit(box, pinch):
    hand = load_hand("franka_hand")
    scene = Simulator().scene(box, hand, SimulationParams())
    finger_forces = _squeezed_finger_forces(scene, grasp_to_simulate(pinch(), hand))
    assert len(finger_forces) == 2
    limit = hand.spec.max_finger_force
    assert all(0.5 * limit < f < 1.1 * limit for f in finger_forces), finger_forces


def test_the_squeeze_is_the_grasps_max_contact_force_and_the_scene_keeps_the_hands(box, pinch):
    hand = load_hand("franka_hand")
    scene = Simulator().scene(box, hand, SimulationParams())
    asked = dataclasses.replace(pinch(), max_contact_force=20.0)
    gentle = _squeezed_finger_forces(scene, grasp_to_simulate(asked, hand))
    assert len(gentle) == 2 and all(10.0 < f < 22.0 for f in gentle), gentle
    # A trial scales the shared scene's actuators only while it runs.
    full = _squeezed_finger_forces(scene, grasp_to_simulate(pinch(), hand))
    assert all(0.5 * hand.spec.max_finger_force < f for f in full), full


def test_a_grasp_asking_too_little_force_for_the_weight_slips(box, simulator, pinch, half):
    weight = float(np.prod(2 * half)) * SimulationParams().density * GRAVITY
    # Friction carries at most 2 mu F = F at mu 0.5: ask for half the weight.
    weak = simulator.simulate(box, dataclasses.replace(pinch(), max_contact_force=0.5 * weight),
                              SimulationParams())
    assert not weak.held and not weak.tests[0].held
    assert simulator.simulate(box, pinch(), SimulationParams()).held


def test_the_check_is_deterministic_for_a_seed(box, simulator, pinch, half):
    grasp = pinch(opening=half[1] + 0.002)
    first = simulator.simulate(box, grasp, SimulationParams(seed=3))
    again = simulator.simulate(box, grasp, SimulationParams(seed=3))
    assert [t.displacement for t in first.tests] == [t.displacement for t in again.tests]
    assert [t.rotation for t in first.tests] == [t.rotation for t in again.tests]


def test_coupled_joints_follow_the_coupling_map():
    """Robotiq's four-bar is URDF mimic joints; in the simulation they track the map the
    planner uses (HandModel.full_positions) while the gripper closes on air, within 1.5
    degrees (the equalities are stiff constraints, not exact)."""
    hand = load_hand("robotiq_2f85")
    far_away = trimesh.creation.box([0.02, 0.02, 0.02])
    far_away.apply_translation([1.0, 1.0, 1.0])
    mesh = ObjectMesh(far_away.vertices, far_away.faces, object_id="far")
    scene = Simulator().scene(mesh, hand, SimulationParams())
    model, data = scene.model, scene.data
    mujoco.mj_resetData(model, data)
    target = 0.5 * (hand.spec.posture("open") + hand.spec.posture("closed"))
    data.ctrl[:] = target
    for _ in range(500):
        mujoco.mj_step(model, data)
    actuated = data.qpos[scene.actuator_joints]
    expected = hand.model.full_positions(actuated)
    simulated = np.array([
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)]]
        for joint in hand.model.moving_joints
    ])
    assert np.abs(actuated - target).max() < 0.02
    assert np.abs(simulated - expected).max() < np.radians(1.5)


def test_a_surface_with_no_volume_is_refused(simulator, pinch):
    sheet = trimesh.creation.box([0.04, 0.04, 0.1])
    open_mesh = ObjectMesh(sheet.vertices, sheet.faces[:-2], object_id="open_box")
    with pytest.raises(GbcError) as error:
        simulator.simulate(open_mesh, pinch(), SimulationParams())
    assert error.value.code == ErrorCode.INVALID_INPUT
    assert "closed surface" in str(error.value)


def test_a_grasp_without_a_hand_is_refused(box, simulator, pinch):
    point_contacts = dataclasses.replace(pinch(), hand_name="none", grasp_posture=Posture())
    with pytest.raises(GbcError) as error:
        simulator.simulate(box, point_contacts, SimulationParams())
    assert error.value.code == ErrorCode.INVALID_INPUT
    assert "hand" in str(error.value)


@pytest.mark.parametrize("field, value", [
    ("friction", 0.0), ("density", -1.0), ("timestep", 0.05), ("max_rotation", float("nan")),
    ("min_fingers", 0), ("seed", -1),
])
def test_bad_simulation_parameters_are_refused_by_name(field, value):
    with pytest.raises(GbcError) as error:
        SimulationParams(**{field: value})
    assert error.value.code == ErrorCode.INVALID_PARAMETER
    assert field in str(error.value)


def test_only_a_parallel_jaw_squeezes_with_the_grasps_force(pinch):
    from gbc_physics.validate import squeeze_force

    jaw, fingers = load_hand("franka_hand"), load_hand("barrett_bh282")
    asked = dataclasses.replace(pinch(), max_contact_force=12.0)
    assert squeeze_force(asked, jaw) == 12.0
    assert squeeze_force(pinch(), jaw) == jaw.spec.max_finger_force  # no force given
    assert squeeze_force(dataclasses.replace(asked, hand_name="barrett_bh282"), fingers) == \
        fingers.spec.max_finger_force


def _deepest_penetration(scene) -> float:
    data = scene.data
    return max((-float(c.dist) for c in data.contact[: data.ncon]), default=0.0)


def test_a_light_object_squeezed_at_full_force_is_not_sunk_into(box, pinch):
    """A 16 g box pinched at the Franka Hand's 70 N. With MuJoCo's default contact softness
    the pads sink 2.4 mm into it and push with 5 N; the scene's contacts: 0.7 mm, 52 N."""
    hand = load_hand("franka_hand")
    scene = Simulator().scene(box, hand, SimulationParams(density=100.0))
    forces = _squeezed_finger_forces(scene, grasp_to_simulate(pinch(), hand))
    assert len(forces) == 2 and all(f > 0.5 * hand.spec.max_finger_force for f in forces), forces
    assert _deepest_penetration(scene) < 1e-3
