"""One MuJoCo model per (hand, object): the hand on a mocap wrist, the object a free body.

The hand comes from the same geometry-free URDF text that `gbc_hands.kinematics` compiles,
so joints, limits and frames are the planner's. Each collision mesh of a link becomes one
convex mesh geom (its hull); the object is its CoACD pieces (`gbc_physics.convex`). The
root link is welded to a mocap body: the arm is taken as a stiff position-controlled wrist. Every
actuated joint has a position actuator whose force (or torque) is capped at what makes
the hand's `max_finger_force` at the pad; URDF mimic joints and the YAML's couplings are
joint equalities, uncoupled passive joints are held at 0 as the planner assumes. Hand
bodies are gravity-compensated and do not collide with each other, only with the object.
All poses are in the object's frame, which is MuJoCo's world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.headless import import_mujoco
from gbc_hands.catalog import Hand
from gbc_hands.collision import load_link_mesh
from gbc_physics.params import SimulationParams

mujoco = import_mujoco()

HAND_GROUP, OBJECT_GROUP = 1, 2  # contype / conaffinity bits: hand-object pairs only
ROLLING_FRICTION = 1e-4
ARMATURE = 1e-3  # light finger links stay stable with the implicit integrator
WRIST_TARGET = "wrist_target"
WELD_TIME_CONSTANT = 0.005  # s: the arm holds the wrist this stiffly
COUPLING_IMPEDANCE = (0.99, 0.999, 0.001, 0.5, 2.0)
# MuJoCo's soft contacts let a grip creep under a steady load well inside its friction
# limit (an object slowly turning in the pads); the noslip pass removes that creep.
NOSLIP_ITERATIONS = 10
MIN_LEVER = 0.01  # m: a joint whose pad lever is shorter is capped as if it were this long
# Contacts as stiff as the step allows. MuJoCo's default (a 20 ms time constant, impedance
# 0.9-0.95) lets a finger servo sink millimetres into a light object (a 6 g spoon: 6 mm
# under a 4 N thumb), deeper than a thin handle is wide; these keep it to a few tenths.
CONTACT_TIME_CONSTANT = 0.005  # s, at least two steps (MuJoCo's stability rule)
CONTACT_IMPEDANCE = (0.95, 0.99, 0.001, 0.5, 2.0)


@dataclass
class Scene:
    hand: Hand
    model: mujoco.MjModel
    data: mujoco.MjData
    object_body: int
    root_body: int  # the hand's root link, welded to the arm's mocap target
    root_qpos: int  # qpos address of the root's free joint (position, then quaternion)
    root_in_wrist: np.ndarray  # (4, 4) the mocap root link's pose in the wrist frame
    actuator_joints: np.ndarray  # (A,) qpos address of each actuated joint
    moving_joints: np.ndarray  # (J,) qpos address of each moving joint (HandModel order)
    finger_of_body: dict[int, int]  # hand body -> finger that owns it
    link_bodies: dict[str, int]  # link name -> body id (links with geometry)
    object_com: np.ndarray  # (3,) centre of mass in the object's frame
    params: SimulationParams


def contact_solref(params: SimulationParams) -> list[float]:
    """Time constant and damping ratio of every hand-object contact."""
    return [max(CONTACT_TIME_CONSTANT, 2.0 * params.timestep), 1.0]


def _pad_levers(hand: Hand, posture: np.ndarray) -> np.ndarray:
    """Per actuated joint, the pads' displacement per unit of the joint, summed over the
    fingers it moves (m/rad, or m/m for a slide): by virtual work, the joint force that
    lets each of those pads push with the hand's finger force limit is that limit times
    this sum (a single-motor jaw needs twice its per-pad force)."""
    levers = np.zeros(len(hand.spec.actuated_joints))
    for finger in range(len(hand.spec.fingers)):
        _, _, jac_p, _ = hand.model.pad_jacobian(posture, finger)
        levers += np.linalg.norm(jac_p, axis=0)
    return np.maximum(levers, MIN_LEVER)


def _add_hand_geometry(spec: mujoco.MjSpec, hand: Hand, params: SimulationParams) -> list[str]:
    # Torsional friction of the soft pads, the planner's soft-contact model.
    torsion = max(f.torsional_friction(params.friction) for f in hand.spec.fingers)
    friction = [params.friction, torsion, ROLLING_FRICTION]
    with_geometry = []
    for link, entries in hand.model.urdf.collision_meshes.items():
        body = spec.body(link)
        if body is None or not entries:
            continue
        for index, entry in enumerate(entries):
            mesh = load_link_mesh([entry])
            if mesh is None:
                continue
            name = f"{link}/collision_{index}"
            spec.add_mesh(name=name, uservert=mesh.convex_hull.vertices.reshape(-1).tolist())
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, contype=HAND_GROUP,
                conaffinity=OBJECT_GROUP, condim=4, friction=friction, density=0.0,
                solref=contact_solref(params), solimp=list(CONTACT_IMPEDANCE),
            )
        with_geometry.append(link)
    return with_geometry


def _add_couplings(spec: mujoco.MjSpec, hand: Hand) -> None:
    model = hand.model
    actuated = list(hand.spec.actuated_joints)
    # MuJoCo's URDF import already writes <mimic> as joint equalities.
    coupled = {e.name1 for e in spec.equalities if e.type == mujoco.mjtEq.mjEQ_JOINT}
    for row, offset, joint in zip(model.coupling, model.coupling_offset, model.moving_joints, strict=True):
        if joint in actuated or joint in coupled:
            continue
        sources = np.flatnonzero(np.abs(row) > 1e-12)
        if sources.size > 1:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"hand {hand.name}: joint {joint!r} follows "
                           "several actuated joints; the simulation couples a joint to one source")
        equality = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT,
                                     name1=joint)
        data = np.zeros(12)
        data[0] = offset
        if sources.size:
            equality.name2 = actuated[sources[0]]
            data[1] = row[sources[0]]
        equality.data = data


def _add_actuators(spec: mujoco.MjSpec, hand: Hand, params: SimulationParams) -> None:
    levers = _pad_levers(hand, hand.spec.posture("closed"))
    force = hand.spec.max_finger_force
    for joint, lever in zip(hand.spec.actuated_joints, levers, strict=True):
        # About `force_error` metres of pad error bring the actuator to its force limit.
        kp = force * lever**2 / params.force_error
        actuator = spec.add_actuator(name=f"{joint}/position", target=joint,
                                     trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=kp, kv=0.02 * kp)
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-force * lever, force * lever]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def _add_object(spec: mujoco.MjSpec, pieces: list[np.ndarray], mesh: trimesh.Trimesh,
                params: SimulationParams) -> np.ndarray:
    """The object as a free body; its centre of mass (object frame)."""
    body = spec.worldbody.add_body(name="object")
    body.add_freejoint(name="object/free")
    friction = [params.friction, 0.0, ROLLING_FRICTION]
    for index, vertices in enumerate(pieces):
        name = f"object/piece_{index}"
        spec.add_mesh(name=name, uservert=np.asarray(vertices).reshape(-1).tolist())
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, contype=OBJECT_GROUP,
                      conaffinity=HAND_GROUP, condim=4, friction=friction, density=0.0,
                      solref=contact_solref(params), solimp=list(CONTACT_IMPEDANCE))
    # Mass and inertia of the exact closed mesh (the pieces overlap and over-cover it).
    mesh.density = params.density
    inertia = mesh.moment_inertia
    body.explicitinertial = True
    body.mass = float(mesh.mass)
    body.ipos = mesh.center_mass.tolist()
    body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
                        inertia[1, 2]]
    return np.asarray(mesh.center_mass, dtype=np.float64)


def _finger_bodies(model: mujoco.MjModel, hand: Hand, root: int) -> dict[int, int]:
    chains = []
    for tip in hand.model.tip_bodies:
        chain, body = [], tip
        while body not in (root, 0):
            chain.append(body)
            body = int(model.body_parentid[body])
        chains.append(chain)
    owners: dict[int, list[int]] = {}
    for finger, chain in enumerate(chains):
        for body in chain:
            owners.setdefault(body, []).append(finger)
    return {body: fingers[0] for body, fingers in owners.items() if len(fingers) == 1}


def build_scene(hand: Hand, vertices: np.ndarray, faces: np.ndarray, pieces: list[np.ndarray],
                params: SimulationParams) -> Scene:
    """Compile the hand and the object (its convex `pieces`) into one MuJoCo model."""
    spec = mujoco.MjSpec.from_string(hand.model.urdf.text)
    spec.option.timestep = params.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0  # stiff friction relative to normal forces: less creep
    spec.option.noslip_iterations = NOSLIP_ITERATIONS
    spec.option.gravity = [0.0, 0.0, 0.0]
    root_spec = spec.worldbody.first_body()
    root_name = root_spec.name
    # The arm: a mocap target the root link is welded to, so the hand moves with real
    # velocities (a mocap hand would teleport, and friction would not carry the object).
    spec.worldbody.add_body(name=WRIST_TARGET, mocap=True)
    root_spec.add_freejoint(name="hand/free")
    weld = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                             name1=root_name, name2=WRIST_TARGET)
    # At the root's origin, the root on the target (MjSpec's default data would anchor the
    # weld 1 m off the body: a soft, wobbling wrist).
    weld.data = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    weld.solref = [WELD_TIME_CONSTANT, 1.0]
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    for joint in spec.joints:
        # URDF <dynamics> damping and friction are simulator-specific guesses (the Allegro's
        # friction would stall its own actuators); the actuators' damping replaces them.
        joint.armature = ARMATURE
        joint.damping = np.zeros(3)
        joint.frictionloss = 0.0
        # The URDF's effort limits are not the grasp forces the YAML states; the actuators
        # carry the YAML's limit (`_add_actuators`).
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    links = _add_hand_geometry(spec, hand, params)
    _add_couplings(spec, hand)
    for equality in spec.equalities:
        if equality.type == mujoco.mjtEq.mjEQ_JOINT:
            # A coupling is a gear or a linkage: as stiff as the integrator allows, else a
            # squeezed single-motor jaw gives way on its coupled side.
            equality.solref = [2.0 * params.timestep, 1.0]
            equality.solimp = list(COUPLING_IMPEDANCE)
    _add_actuators(spec, hand, params)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    com = _add_object(spec, pieces, mesh, params)
    try:
        model = spec.compile()
    except ValueError as error:
        raise GbcError(ErrorCode.INTERNAL_ERROR, f"MuJoCo cannot compile hand {hand.name} with the "
                       f"object: {error}") from error
    data = mujoco.MjData(model)
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_name)
    object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object")

    def addresses(joints) -> np.ndarray:
        return np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                         for j in joints])

    root_in_wrist = hand.model.link_poses_of(hand.spec.posture("open"), [root_name])[root_name]
    return Scene(
        hand=hand, model=model, data=data, object_body=object_body, root_body=root,
        root_qpos=int(addresses(["hand/free"])[0]),
        root_in_wrist=root_in_wrist, actuator_joints=addresses(hand.spec.actuated_joints),
        moving_joints=addresses(hand.model.moving_joints),
        finger_of_body=_finger_bodies(model, hand, root),
        link_bodies={link: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link) for link in links},
        object_com=com, params=params,
    )
