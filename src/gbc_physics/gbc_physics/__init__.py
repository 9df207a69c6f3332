"""Does the grasp hold? A hand grasp simulated in MuJoCo, headless, on the CPU.

- `convex`: the object's convex pieces (CoACD), cached by content.
- `scene`: one MuJoCo model per hand and object (hand on a welded mocap wrist, object free).
- `trial`: the protocol (approach, close, squeeze; lift and shake; six gravity directions)
  and what counts as held.
- `validate`: a ranked list simulated within a time budget and re-ranked by held share.

Imports gbc_common and gbc_hands; never rclpy, never a pipeline stage.
"""

from gbc_physics.params import SimulationParams, ValidationParams
from gbc_physics.trial import TEST_NAMES, TrialResult
from gbc_physics.validate import Simulator, Validation, validate_grasps

__all__ = ["TEST_NAMES", "SimulationParams", "Simulator", "TrialResult", "Validation",
           "ValidationParams", "validate_grasps"]
