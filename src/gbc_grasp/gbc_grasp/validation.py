"""The physics check after planning, shared by the grasp node and the pipeline: the ranked
hand grasps simulated (gbc_physics) within a budget and re-ranked by held share.

One rule for every entry point: validation needs a hand (point contacts have no fingers to
simulate), refused as INVALID_PARAMETER before any work; a mesh that cannot be simulated
(not closed) is gbc_physics' INVALID_INPUT.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Grasp, ObjectMesh
from gbc_grasp.params import NO_HAND


@dataclass
class Checked:
    """A validated ranked list: `grasps` best first (grasp_quality = held share)."""

    validation: Any  # gbc_physics.Validation: grasps, trials and planner ranks, best first
    planned: list[Grasp]  # the planner's ranked list, as it was given

    @property
    def grasps(self) -> list[Grasp]:
        return self.validation.grasps

    @property
    def planner_ranks(self) -> list[int]:
        """Each of `grasps`' rank in the planner's list."""
        return self.validation.planner_ranks

    @property
    def held(self) -> int:
        return sum(trial.held for trial in self.validation.trials)

    def note(self) -> str:
        v = self.validation
        return f"validated {v.simulated} of {v.offered} grasps in the budget, {self.held} held"


def require_hand(hand: str) -> None:
    """GbcError(INVALID_PARAMETER) when validation is asked of point contacts."""
    if hand in ("", NO_HAND):
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            "validation needs a hand, and the hand is 'none' (point contacts have no fingers to "
            "simulate): choose a hand of `gbc hands`, or switch validation off",
        )


def validate_ranked(mesh: ObjectMesh, grasps: list[Grasp], budget: float, simulation: Any = None,
                    stop: Callable[[], bool] | None = None) -> Checked:
    """`gbc_physics.validate_grasps` on the planner's ranked `grasps` (mesh: the object they
    were planned on), with each returned grasp's planner rank; `stop` ends the trials early."""
    from gbc_physics import validate_grasps

    validation = validate_grasps(mesh, grasps, simulation, budget, stop)
    return Checked(validation, list(grasps))
