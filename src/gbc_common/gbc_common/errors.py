"""One error type for every stage, carrying a code that maps onto Status.msg constants."""

from __future__ import annotations

import enum


class ErrorCode(enum.IntEnum):
    """Values match the constants of gbc_interfaces/msg/Status."""

    OK = 0
    INVALID_INPUT = 1
    DEGENERATE_GEOMETRY = 2
    INVALID_PARAMETER = 3
    NO_HANDLE = 4
    NO_FORCE_CLOSURE = 5
    TIMEOUT = 6
    UPSTREAM_FAILURE = 7
    INTERNAL_ERROR = 8
    OVERLOADED = 9
    HAND_UNREACHABLE = 10
    HAND_COLLISION = 11
    HAND_APERTURE = 12
    CANCELED = 13
    NODE_DIED = 14


class GbcError(Exception):
    """A failure with a clear message naming the problem and an ErrorCode."""

    def __init__(self, code: ErrorCode, message: str, stage: str = "") -> None:
        super().__init__(message)
        self.code = ErrorCode(code)
        self.stage = stage  # the pipeline stage that failed, when known
