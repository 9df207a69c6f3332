"""Stage parameters: dataclasses whose fields carry a description and a valid range.

The same declaration drives library validation, the nodes' ROS parameter descriptors and
the parameter tables of docs/parameters.md, so a default or range is written once:

    @dataclass(frozen=True)
    class GraspParams(StageParams):
        fingers: int = param(4, "number of fingers", 3, 10)

`validate()` raises GbcError(INVALID_PARAMETER) naming the field, value and range.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from gbc_common.errors import ErrorCode, GbcError

# Largest seed of every stage: PlanGrasp.seed is a uint32, and one seed feeds all stages.
# Libraries that take smaller seeds (open3d: int32) derive theirs from it.
SEED_MAX = 2**32 - 1


def param(
    default: Any,
    description: str,
    low: float | None = None,
    high: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A dataclass field with its description and inclusive range [low, high]."""
    return dataclasses.field(
        default=default,
        metadata={"description": description, "low": low, "high": high, "choices": choices},
    )


@dataclasses.dataclass(frozen=True)
class StageParams:
    """Base class: every field declared with `param(...)`."""

    def validate(self) -> StageParams:
        for spec in dataclasses.fields(self):
            value = getattr(self, spec.name)
            low, high = spec.metadata.get("low"), spec.metadata.get("high")
            choices = spec.metadata.get("choices")
            if isinstance(value, float) and not math.isfinite(value):
                raise GbcError(ErrorCode.INVALID_PARAMETER, f"{spec.name} must be finite, got {value}")
            if choices is not None and value not in choices:
                raise GbcError(
                    ErrorCode.INVALID_PARAMETER, f"{spec.name} must be one of {choices}, got {value!r}"
                )
            if (low is not None and value < low) or (high is not None and value > high):
                raise GbcError(
                    ErrorCode.INVALID_PARAMETER,
                    f"{spec.name} = {value} is outside its range [{low}, {high}]",
                )
        return self

    def replace(self, **changes: Any) -> StageParams:
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes).validate()

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """name, default, description, low, high of each field (for nodes and docs)."""
        rows = []
        for spec in dataclasses.fields(cls):
            rows.append({"name": spec.name, "default": spec.default, **spec.metadata})
        return rows
