"""What the physics check simulates and what counts as held (docs/physics.md states the test)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.params import StageParams, param

GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class ValidationParams(StageParams):
    """Whether the pipeline, the service and the grasp node simulate their ranked hand grasps
    (ROS parameters `validation.enabled`, `validation.budget`); what is simulated is
    SimulationParams."""

    enabled: bool = param(
        False,
        "simulate the ranked hand grasps in MuJoCo (gbc_physics: close, squeeze, lift and shake, "
        "six gravity directions) and re-rank them by held share, which becomes grasp_quality; "
        "grasps the budget does not reach are dropped. Needs a hand (grasp.hand not 'none')",
    )
    budget: float = param(
        2.0,
        "wall-clock seconds of trials for one ranked list: grasps are simulated in the "
        "planner's order until it is spent (the first always); an object's first convex "
        "decomposition (seconds, then cached) is not counted",
        1e-3,
        3600.0,
    )


@dataclass(frozen=True)
class SimulationParams:
    friction: float = 0.5  # Coulomb mu between pads and object (the planner's default)
    density: float = 1000.0  # kg/m^3 of the object's closed volume (MuJoCo's default, water)
    timestep: float = 0.002  # s
    approach_time: float = 0.3  # s: wrist from pre-grasp to grasp pose, fingers in the pre-grasp posture
    # Fingers close about as fast as real ones (the Barrett's 1 s, the Franka Hand's
    # 0.05 m/s): a faster ramp than the force-capped servos can track makes them lag, then
    # strike the object and knock it out of the hand.
    close_time: float = 1.0  # s: fingers from the pre-grasp to the grasp posture
    squeeze_time: float = 0.6  # s: the squeeze (trial.squeeze_targets), forces capped by the hand
    squeeze_depth: float = 0.01  # m the pads are driven past the surface
    force_error: float = 0.005  # m of pad error at which a finger reaches its force limit
    lift_height: float = 0.10  # m, along -gravity
    lift_time: float = 0.5  # s
    shake_amplitude: float = 0.02  # m, along a seeded random direction
    shake_frequency: float = 2.0  # Hz
    shake_time: float = 1.0  # s
    settle_time: float = 0.2  # s held still after the shake
    gravity_time: float = 0.6  # s for each of the six gravity directions
    max_displacement: float = 0.02  # m the object's centre of mass may move in the hand
    max_rotation: float = 15.0  # degrees the object may turn in the hand
    min_fingers: int = 2  # fingers (both jaws) that must still touch the object
    seed: int = 0  # picks the shake direction
    record_every: int = 0  # steps between recorded frames (0: none), for pictures

    def __post_init__(self) -> None:
        for spec in fields(self):
            value = getattr(self, spec.name)
            if spec.name in ("seed", "record_every"):
                if not isinstance(value, int) or value < 0:
                    raise GbcError(ErrorCode.INVALID_PARAMETER, f"simulation {spec.name} must be an "
                                   f"integer >= 0, got {value!r}")
                continue
            if spec.name == "min_fingers":
                if not isinstance(value, int) or value < 1:
                    raise GbcError(ErrorCode.INVALID_PARAMETER,
                                   f"simulation min_fingers must be an integer >= 1, got {value!r}")
                continue
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise GbcError(ErrorCode.INVALID_PARAMETER,
                               f"simulation {spec.name} must be a finite number > 0, got {value!r}")
        if self.timestep > 0.01:
            raise GbcError(ErrorCode.INVALID_PARAMETER,
                           f"simulation timestep {self.timestep} s is too coarse for contacts (<= 0.01)")
