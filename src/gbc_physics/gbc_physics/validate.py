"""Ranked hand grasps, simulated and re-ranked by whether they hold.

`simulate_grasps` runs the protocol of `gbc_physics.trial` on each grasp of a ranked list,
in order, while a time budget lasts (the first grasp always). `validate_grasps` returns
the simulated grasps re-ranked by their held share (the share of the seven tests that
held; 1.0: held in all), ties kept in the planner's order, with `grasp_quality` set to
that share; grasps the budget did not reach are left out, so every grasp returned has
been simulated. The first simulation of an object pays for its convex decomposition
(seconds, then cached: `gbc_physics.convex`); the budget counts the trials only.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Grasp, ObjectMesh
from gbc_hands.catalog import NO_HAND, Hand, load_hand
from gbc_hands.posed import wrist_matrix
from gbc_physics.convex import DecompositionSettings, content_key, convex_pieces
from gbc_physics.params import SimulationParams
from gbc_physics.scene import Scene, build_scene
from gbc_physics.trial import GraspToSimulate, TrialResult, TrialStoppedError, simulate_grasp


@dataclass
class Validation:
    grasps: list[Grasp]  # simulated grasps, best first; grasp_quality = held share
    trials: list[TrialResult]  # one per returned grasp, same order
    planner_ranks: list[int]  # each returned grasp's rank in the list given
    simulated: int  # grasps simulated (= len(grasps))
    offered: int  # grasps in the list given
    decomposition_time: float  # s spent on the object's convex pieces (0 when cached)
    trial_time: float  # s spent simulating


def hand_of(grasp: Grasp) -> Hand:
    """The grasp's hand; GbcError(INVALID_INPUT) for point contacts (no hand, no posture)."""
    if grasp.hand_name in ("", NO_HAND) or not grasp.grasp_posture.positions:
        raise GbcError(ErrorCode.INVALID_INPUT, "only hand grasps can be simulated: this grasp has "
                       f"hand {grasp.hand_name or NO_HAND!r} and no grasp posture")
    return load_hand(grasp.hand_name)


def grasp_to_simulate(grasp: Grasp, hand: Hand) -> GraspToSimulate:
    """The simulation's view of a hand grasp; GbcError(INVALID_INPUT) naming what is missing."""
    joints = list(hand.spec.actuated_joints)
    for posture in (grasp.pre_grasp_posture, grasp.grasp_posture):
        if list(posture.joint_names) != joints or len(posture.positions) != len(joints):
            raise GbcError(ErrorCode.INVALID_INPUT, f"grasp {grasp.id!r}: its postures name joints "
                           f"{list(posture.joint_names)}, hand {hand.name} has {joints}")
    direction = np.asarray(grasp.pre_grasp_approach.direction, dtype=np.float64)
    norm = float(np.linalg.norm(direction))
    if not norm > 0:
        raise GbcError(ErrorCode.INVALID_INPUT, f"grasp {grasp.id!r} has no approach direction")
    contacts = grasp.contacts
    if not contacts:
        raise GbcError(ErrorCode.INVALID_INPUT, f"grasp {grasp.id!r} has no contacts")
    return GraspToSimulate(
        wrist=wrist_matrix(grasp.grasp_pose.position, grasp.grasp_pose.orientation),
        pre_grasp_posture=np.asarray(grasp.pre_grasp_posture.positions, dtype=np.float64),
        grasp_posture=np.asarray(grasp.grasp_posture.positions, dtype=np.float64),
        approach=direction / norm,
        approach_distance=float(grasp.pre_grasp_approach.desired_distance),
        contact_points=np.array([c.position for c in contacts]),
        contact_normals=np.array([c.normal for c in contacts]),
        contact_fingers=np.array([c.finger for c in contacts], dtype=np.int64),
        finger_force=squeeze_force(grasp, hand),
    )


def squeeze_force(grasp: Grasp, hand: Hand) -> float:
    """N a pad may push in the trial. A parallel jaw squeezes with the grasp's
    max_contact_force: its one closing force is the pads' force. A multi-finger hand's
    fingers close at the hand's limit: the LP's point-contact forces are not what its
    position-controlled fingers, touching with whole links, need to get there (capped at
    them, the Barrett held none of the development objects it held at its limit). So does
    a grasp that names no force (0)."""
    if hand.spec.parallel_jaw and grasp.max_contact_force > 0:
        return float(grasp.max_contact_force)
    return float(hand.spec.max_finger_force)


class Simulator:
    """Scenes cached per (hand, object, params): a ranked list reuses one compiled model."""

    def __init__(self, decomposition: DecompositionSettings | None = None, cache_size: int = 8) -> None:
        self.decomposition = decomposition or DecompositionSettings()
        self.cache_size = cache_size
        self._scenes: dict[tuple, Scene] = {}
        self.last_decomposition_time = 0.0
        self._lock = threading.RLock()

    def scene(self, mesh: ObjectMesh, hand: Hand, params: SimulationParams) -> Scene:
        started = time.perf_counter()
        key = (hand.name, content_key(mesh.vertices, mesh.faces, self.decomposition),
               dataclasses.replace(params, seed=0, record_every=0))
        self.last_decomposition_time = 0.0
        if key not in self._scenes:
            pieces = convex_pieces(mesh.vertices, mesh.faces, self.decomposition)
            self.last_decomposition_time = time.perf_counter() - started
            if len(self._scenes) >= self.cache_size:
                self._scenes.pop(next(iter(self._scenes)))
            self._scenes[key] = build_scene(hand, mesh.vertices, mesh.faces, pieces, params)
        scene = self._scenes[key]
        scene.params = params  # seed and recording may differ between calls
        return scene

    def simulate(self, mesh: ObjectMesh, grasp: Grasp, params: SimulationParams,
                 stop: Callable[[], bool] | None = None) -> TrialResult:
        hand = hand_of(grasp)
        to_run = grasp_to_simulate(grasp, hand)
        return simulate_grasp(self.scene(mesh, hand, params), to_run, stop)

    def validate(self, mesh: ObjectMesh, grasps: list[Grasp], params: SimulationParams,
                 budget: float = math.inf, stop: Callable[[], bool] | None = None) -> Validation:
        with self._lock:  # one MjData per cached scene: concurrent requests take turns
            return self._validate(mesh, grasps, params, budget, stop)

    def _validate(self, mesh: ObjectMesh, grasps: list[Grasp], params: SimulationParams,
                  budget: float, stop: Callable[[], bool] | None) -> Validation:
        """Simulate `grasps` in order within `budget` seconds of trials; re-rank them.
        `stop` (a cancelled request) ends the trials within a few milliseconds of
        simulation (gbc_physics.trial.STOP_CHECK_STEPS); the trial it interrupts is left out."""
        if not grasps:
            return Validation([], [], [], 0, 0, 0.0, 0.0)
        if not budget > 0:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"validation budget must be > 0 s, got {budget}")
        decomposition = 0.0
        trials: list[tuple[Grasp, TrialResult]] = []
        spent = 0.0
        for index, grasp in enumerate(grasps):
            if (index and spent >= budget) or (stop is not None and stop()):
                break
            try:
                trial = self.simulate(mesh, grasp, params, stop)
            except TrialStoppedError:
                break
            decomposition += self.last_decomposition_time
            spent += trial.wall_time
            trials.append((grasp, trial))
        order = sorted(range(len(trials)), key=lambda i: -trials[i][1].held_share)
        ranked, results = [], []
        for rank, i in enumerate(order):
            grasp, trial = trials[i]
            grasp = dataclasses.replace(grasp, grasp_quality=trial.held_share)
            if grasp.object_id:
                grasp.id = f"{grasp.object_id}/{rank}"
            ranked.append(grasp)
            results.append(trial)
        return Validation(
            grasps=ranked, trials=results, planner_ranks=order, simulated=len(trials), offered=len(grasps),
            decomposition_time=decomposition, trial_time=spent,
        )


_default = Simulator()


def validate_grasps(mesh: ObjectMesh, grasps: list[Grasp], params: SimulationParams | None = None,
                    budget: float = math.inf, stop: Callable[[], bool] | None = None) -> Validation:
    """`Simulator.validate` on a process-wide simulator (its scenes cached)."""
    return _default.validate(mesh, grasps, params or SimulationParams(), budget, stop)

