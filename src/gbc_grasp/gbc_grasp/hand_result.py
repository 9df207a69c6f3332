"""What both hand searches return, and why a part gave no hand grasp."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode

# Why a wrist pose was rejected, mapped to the status a caller gets when every pose fails.
REASON_CODES = {
    "aperture": ErrorCode.HAND_APERTURE,
    "unreachable": ErrorCode.HAND_UNREACHABLE,
    "collision": ErrorCode.HAND_COLLISION,
    "no_force_closure": ErrorCode.NO_FORCE_CLOSURE,
}


@dataclass
class HandGraspCandidate:
    wrist: np.ndarray  # (4, 4) wrist link pose, object frame
    posture: np.ndarray  # (A,) actuated joints, closed on the contacts
    points: np.ndarray  # (n, 3) contacts on the object
    normals: np.ndarray  # (n, 3) outward surface normals there
    faces: np.ndarray  # (n,) face indices
    pad_points: np.ndarray  # (n, 3) where each fingertip link touches, in that link's frame
    wrenches: np.ndarray  # (n, k, 6) primitive wrenches (hard or soft)
    approach: np.ndarray  # (3,) unit wrist approach direction, object frame
    epsilon: float
    ik_residuals: np.ndarray  # (n,) m, pad point to contact
    clearance: float
    penetration: float
    fingers: np.ndarray | None = None  # (n,) the finger of each contact (None: all, in order)

    def finger_indices(self) -> np.ndarray:
        return np.arange(len(self.points)) if self.fingers is None else self.fingers


@dataclass
class HandSearchResult:
    grasps: list[HandGraspCandidate] = field(default_factory=list)
    poses_tried: int = 0
    rejections: Counter = field(default_factory=Counter)  # reason -> count
    verification_failures: int = 0  # certified, then rejected by the exact LP: must stay 0
    time_to_first: float = float("nan")  # s from the search's start to its first grasp

    def gives_up(self, first_grasp_by: Deadline | None) -> bool:
        """No grasp found by `first_grasp_by` (None: the search never gives up)."""
        return first_grasp_by is not None and not self.grasps and first_grasp_by.expired()

    def failure_reason(self) -> str:
        """The reason that stopped the most wrist poses ("unreachable" when none tried)."""
        if not self.rejections:
            return "unreachable"
        return self.rejections.most_common(1)[0][0]
