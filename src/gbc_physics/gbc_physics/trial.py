"""One grasp, simulated: approach, close, squeeze, then lift-and-shake and six gravity tests.

The protocol (docs/physics.md states it too), all in the object's frame, gravity off until
the tests:
1. the hand in its pre-grasp posture (a jaw open, a multi-finger hand pre-shaped) at the
   pre-grasp pose; the wrist moves along the approach to the grasp pose (`approach_time`);
2. the fingers move to the grasp posture (`close_time`), then squeeze (`squeeze_time`):
   a parallel jaw's pads are driven `squeeze_depth` past the contacts along the surface
   normals, a multi-finger hand's pads push with balanced internal forces
   (`squeeze_targets`); each actuator's force capped so no pad pushes harder than
   `finger_force` (for a parallel jaw the grasp's `max_contact_force`, else the hand's
   `max_finger_force`: `gbc_physics.validate.squeeze_force`);
3. reference: the object's pose in the hand's wrist frame (the wrist link where the
   simulated hand is, so the arm's give under the load does not count as a slip), and the
   fingers touching it;
4. test "lift_shake": gravity -z, the wrist lifts `lift_height` and shakes along a seeded
   direction (`shake_amplitude`, `shake_frequency`, `shake_time`), then settles;
5. tests "gravity+x" .. "gravity-z": from the state of step 3, gravity along each axis
   direction for `gravity_time`, the wrist still.
A test holds when the object's centre of mass moved less than `max_displacement` and it
turned less than `max_rotation` degrees in the wrist frame, and at least `min_fingers`
fingers still touch it. The grasp is held when every test holds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from gbc_common.headless import import_mujoco
from gbc_physics.params import GRAVITY
from gbc_physics.scene import Scene
from gbc_physics.squeeze import balanced_forces

mujoco = import_mujoco()

GRAVITY_TESTS = {
    "gravity+x": (1.0, 0.0, 0.0), "gravity-x": (-1.0, 0.0, 0.0),
    "gravity+y": (0.0, 1.0, 0.0), "gravity-y": (0.0, -1.0, 0.0),
    "gravity+z": (0.0, 0.0, 1.0), "gravity-z": (0.0, 0.0, -1.0),
}
TEST_NAMES = ("lift_shake", *GRAVITY_TESTS)
SQUEEZE_DAMPING = 1e-6  # m^2, damped least squares from pad motions to joint targets


@dataclass
class GraspToSimulate:
    """What the simulation needs of a hand grasp, object frame."""

    wrist: np.ndarray  # (4, 4) wrist link pose at the grasp
    pre_grasp_posture: np.ndarray  # (A,)
    grasp_posture: np.ndarray  # (A,)
    approach: np.ndarray  # (3,) unit direction the wrist moves to reach the grasp
    approach_distance: float  # m
    contact_points: np.ndarray  # (n, 3)
    contact_normals: np.ndarray  # (n, 3) outward object normals
    contact_fingers: np.ndarray  # (n,) finger index of each contact
    finger_force: float = float("inf")  # N a pad may push at most (capped by the hand's limit)


@dataclass
class TestOutcome:
    name: str
    held: bool
    displacement: float  # m, centre of mass in the wrist frame
    rotation: float  # degrees
    fingers_in_contact: int


@dataclass
class Frame:
    """A recorded instant, for pictures: poses of the object and the hand's links."""

    time: float
    phase: str
    object_pose: np.ndarray  # (4, 4)
    link_poses: dict[str, np.ndarray]  # link -> (4, 4)


@dataclass
class TrialResult:
    held: bool
    tests: list[TestOutcome]
    fingers_after_squeeze: int
    displacement: float  # m, the largest over the tests
    rotation: float  # degrees, the largest over the tests
    simulated_time: float  # s of simulated time
    wall_time: float  # s
    frames: list[Frame] = field(default_factory=list)

    @property
    def held_share(self) -> float:
        return sum(t.held for t in self.tests) / len(self.tests) if self.tests else 0.0


def _pose(data: mujoco.MjData, body: int) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = data.xmat[body].reshape(3, 3)
    pose[:3, 3] = data.xpos[body]
    return pose


def _set_root(scene: Scene, wrist: np.ndarray, turn: bool = True) -> None:
    """Move the arm's target to put the wrist at `wrist` (translation only unless `turn`)."""
    root = wrist @ scene.root_in_wrist
    scene.data.mocap_pos[0] = root[:3, 3]
    if turn:
        scene.data.mocap_quat[0] = Rotation.from_matrix(root[:3, :3]).as_quat(scalar_first=True)


def _fingers_touching(scene: Scene) -> int:
    data, model = scene.data, scene.model
    touching = set()
    for contact in data.contact[: data.ncon]:
        bodies = (int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2]))
        if scene.object_body not in bodies:
            continue
        other = bodies[0] if bodies[1] == scene.object_body else bodies[1]
        if other in scene.finger_of_body:
            touching.add(scene.finger_of_body[other])
    return len(touching)


def _object_in_hand(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (3,) and rotation (3, 3) of the object in the hand's wrist frame, where
    the hand is, not where the arm was told to put it: the arm's own give under the load is
    not the object slipping in the hand."""
    wrist = _pose(scene.data, scene.root_body) @ np.linalg.inv(scene.root_in_wrist)
    pose = np.linalg.inv(wrist) @ _pose(scene.data, scene.object_body)
    return pose[:3, :3] @ scene.object_com + pose[:3, 3], pose[:3, :3]


def squeeze_targets(scene: Scene, grasp: GraspToSimulate) -> np.ndarray:
    """Joint targets for the squeeze. A multi-finger hand's pads push with balanced forces
    (`gbc_physics.squeeze`) up to the trial's force limit. A parallel jaw, and contacts
    that admit no internal force, drive every pad `squeeze_depth` into the surface under
    the force cap: a force-controlled gripper closes until its force limit, wherever the
    surface really is (a jaw's two pads are balanced by construction, and a target that
    stops just past the planned contacts leaves a grip on a surface seen a few millimetres
    off loose)."""
    rotation_t = grasp.wrist[:3, :3].T
    jacobians = [scene.hand.model.pad_jacobian(grasp.grasp_posture, int(finger))[2]
                 for finger in grasp.contact_fingers]
    forces = None
    if not scene.hand.spec.parallel_jaw:
        limit = min(grasp.finger_force, scene.hand.spec.max_finger_force)
        forces = balanced_forces(grasp.contact_points, grasp.contact_normals, scene.params.friction, limit)
    if forces is not None:
        torques = sum(jac_p.T @ (rotation_t @ force) for jac_p, force in zip(jacobians, forces, strict=True))
        # The trial's gains (`_finger_force` has scaled them): error = torque / gain.
        return grasp.grasp_posture + torques / scene.model.actuator_gainprm[:, 0]
    jac = np.concatenate(jacobians)
    depth = scene.params.squeeze_depth
    goal = np.concatenate([-depth * (rotation_t @ normal) for normal in grasp.contact_normals])
    step = jac.T @ np.linalg.solve(jac @ jac.T + SQUEEZE_DAMPING * np.eye(len(goal)), goal)
    return grasp.grasp_posture + step


class TrialStoppedError(Exception):
    """A trial abandoned because its caller asked to stop (a cancelled request)."""


STOP_CHECK_STEPS = 50  # simulation steps between two looks at the caller's stop


class _Runner:
    def __init__(self, scene: Scene, record_every: int, stop: Callable[[], bool] | None = None) -> None:
        self.scene = scene
        self.record_every = record_every
        self.frames: list[Frame] = []
        self.steps = 0
        self.stop = stop

    def step(self, count: int, phase: str, wrist_at=None, ctrl_at=None) -> None:
        scene = self.scene
        for k in range(count):
            fraction = (k + 1) / count
            if wrist_at is not None:  # the wrist only translates after the pre-grasp
                _set_root(scene, wrist_at(fraction), turn=False)
            if ctrl_at is not None:
                scene.data.ctrl[:] = ctrl_at(fraction)
            mujoco.mj_step(scene.model, scene.data)
            self.steps += 1
            if self.stop is not None and self.steps % STOP_CHECK_STEPS == 0 and self.stop():
                raise TrialStoppedError
            if self.record_every and self.steps % self.record_every == 0:
                self.record(phase)

    def record(self, phase: str) -> None:
        data = self.scene.data
        self.frames.append(Frame(
            time=float(data.time), phase=phase,
            object_pose=_pose(data, self.scene.object_body),
            link_poses={link: _pose(data, body) for link, body in self.scene.link_bodies.items()},
        ))


def _steps(seconds: float, timestep: float) -> int:
    return max(1, round(seconds / timestep))


def _judge(scene: Scene, name: str, reference: tuple[np.ndarray, np.ndarray]) -> TestOutcome:
    params = scene.params
    mujoco.mj_forward(scene.model, scene.data)
    com, rotation = _object_in_hand(scene)
    displacement = float(np.linalg.norm(com - reference[0]))
    turned = float(np.degrees(Rotation.from_matrix(rotation @ reference[1].T).magnitude()))
    fingers = _fingers_touching(scene)
    finite = np.isfinite(displacement) and np.isfinite(turned)
    held = bool(finite and displacement < params.max_displacement and turned < params.max_rotation
                and fingers >= params.min_fingers)
    return TestOutcome(name, held, displacement if finite else float("inf"),
                       turned if finite else 180.0, fingers)


@contextmanager
def _finger_force(scene: Scene, force: float):
    """The scene's actuators, built for the hand's force limit, scaled to `force` (N per
    pad) while the trial runs: forces and gains alike, so the same pad error still
    reaches the cap. The scene is shared by a ranked list's trials: put back after."""
    model = scene.model
    scale = min(force / scene.hand.spec.max_finger_force, 1.0)
    kept = model.actuator_forcerange.copy(), model.actuator_gainprm.copy(), model.actuator_biasprm.copy()
    model.actuator_forcerange[:] *= scale
    model.actuator_gainprm[:, 0] *= scale
    model.actuator_biasprm[:, 1:3] *= scale
    try:
        yield
    finally:
        model.actuator_forcerange[:], model.actuator_gainprm[:], model.actuator_biasprm[:] = kept


def simulate_grasp(scene: Scene, grasp: GraspToSimulate, stop: Callable[[], bool] | None = None
                   ) -> TrialResult:
    """Run the protocol of this module's doc on `scene`; deterministic for the params' seed.
    `stop` is looked at every STOP_CHECK_STEPS steps: TrialStoppedError once it says so."""
    with _finger_force(scene, grasp.finger_force):
        return _simulate(scene, grasp, stop)


def _simulate(scene: Scene, grasp: GraspToSimulate, stop: Callable[[], bool] | None) -> TrialResult:
    started = time.perf_counter()
    params, model, data = scene.params, scene.model, scene.data
    mujoco.mj_resetData(model, data)
    model.opt.gravity[:] = 0.0
    dt = params.timestep
    runner = _Runner(scene, params.record_every, stop)
    pre_wrist = grasp.wrist.copy()
    pre_wrist[:3, 3] -= grasp.approach * grasp.approach_distance
    _set_root(scene, pre_wrist)
    data.qpos[scene.root_qpos: scene.root_qpos + 3] = data.mocap_pos[0]
    data.qpos[scene.root_qpos + 3: scene.root_qpos + 7] = data.mocap_quat[0]
    # Every coupled joint where its coupling puts it: an equality violated at the start
    # would snap the fingers.
    data.qpos[scene.moving_joints] = scene.hand.model.full_positions(grasp.pre_grasp_posture)
    data.ctrl[:] = grasp.pre_grasp_posture
    mujoco.mj_forward(model, data)
    if params.record_every:
        runner.record("pre_grasp")

    def approach_at(f: float) -> np.ndarray:
        wrist = grasp.wrist.copy()
        wrist[:3, 3] -= grasp.approach * grasp.approach_distance * (1.0 - f)
        return wrist

    runner.step(_steps(params.approach_time, dt), "approach", wrist_at=approach_at)
    pre, target = grasp.pre_grasp_posture, grasp.grasp_posture
    runner.step(_steps(params.close_time, dt), "close", ctrl_at=lambda f: pre + f * (target - pre))
    squeeze = squeeze_targets(scene, grasp)
    runner.step(_steps(params.squeeze_time, dt), "squeeze", ctrl_at=lambda f: target + f * (squeeze - target))
    mujoco.mj_forward(model, data)
    reference = _object_in_hand(scene)
    fingers = _fingers_touching(scene)
    signature = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(model, signature))
    mujoco.mj_getState(model, data, state, signature)
    outcomes = []

    # Lift and shake, gravity down.
    model.opt.gravity[:] = (0.0, 0.0, -GRAVITY)
    direction = np.random.default_rng(params.seed).normal(size=3)
    direction /= np.linalg.norm(direction)
    lifted = grasp.wrist.copy()
    lifted[:3, 3] += (0.0, 0.0, params.lift_height)

    def lift_at(f: float) -> np.ndarray:
        wrist = grasp.wrist.copy()
        wrist[:3, 3] += (0.0, 0.0, params.lift_height * (3 * f**2 - 2 * f**3))
        return wrist

    def shake_at(f: float) -> np.ndarray:
        wrist = lifted.copy()
        phase = 2.0 * np.pi * params.shake_frequency * params.shake_time * f
        wrist[:3, 3] += params.shake_amplitude * np.sin(phase) * direction
        return wrist

    runner.step(_steps(params.lift_time, dt), "lift", wrist_at=lift_at)
    runner.step(_steps(params.shake_time, dt), "shake", wrist_at=shake_at)
    runner.step(_steps(params.settle_time, dt), "settle", wrist_at=lambda f: lifted)
    outcomes.append(_judge(scene, "lift_shake", reference))

    for name, axis in GRAVITY_TESTS.items():
        mujoco.mj_setState(model, data, state, signature)
        _set_root(scene, grasp.wrist)
        model.opt.gravity[:] = GRAVITY * np.asarray(axis)
        runner.step(_steps(params.gravity_time, dt), name)
        outcomes.append(_judge(scene, name, reference))
    model.opt.gravity[:] = 0.0

    simulated = runner.steps * dt
    held = fingers >= params.min_fingers and all(o.held for o in outcomes)
    return TrialResult(
        held=bool(held), tests=outcomes, fingers_after_squeeze=fingers,
        displacement=max(o.displacement for o in outcomes),
        rotation=max(o.rotation for o in outcomes),
        simulated_time=simulated, wall_time=time.perf_counter() - started, frames=runner.frames,
    )
