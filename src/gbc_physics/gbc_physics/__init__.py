"""Does the grasp hold? A hand grasp simulated in MuJoCo, headless, on the CPU.

- `convex`: the object's convex pieces (CoACD), cached by content.
- `scene`: one MuJoCo model per hand and object (hand on a welded mocap wrist, object free).
- `trial`: the protocol (approach, close, squeeze; lift and shake; six gravity directions)
  and what counts as held.
- `validate`: a ranked list simulated within a time budget and re-ranked by held share.

Imports gbc_common and gbc_hands; never rclpy, never a pipeline stage.
"""

from __future__ import annotations

import importlib
from typing import Any

from gbc_physics.params import SimulationParams, ValidationParams

# MuJoCo (and the GLFW it loads, which runs a helper process at import) only when a
# simulation is asked for: the parameters alone, which every pipeline configuration
# holds, must not pull it into `gbc segment`.
_LAZY = {"TEST_NAMES": "gbc_physics.trial", "TrialResult": "gbc_physics.trial",
         "Simulator": "gbc_physics.validate", "Validation": "gbc_physics.validate",
         "validate_grasps": "gbc_physics.validate"}

__all__ = ["TEST_NAMES", "SimulationParams", "Simulator", "TrialResult", "Validation",
           "ValidationParams", "validate_grasps"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gbc_physics' has no attribute {name!r}")
