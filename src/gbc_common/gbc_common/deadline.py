"""Time budgets that every stage checks: one Deadline per request or per input.

A stage library takes an optional `deadline` and calls `deadline.check(stage)` between
units of work (a part, a merge round, a restart batch), so a request answers TIMEOUT
soon after its budget instead of running on. A caller may also cancel it (an action
goal's cancel): it then counts as expired everywhere, its sub-deadlines (`within`)
included, and `check` raises CANCELED. No dependencies beyond gbc_common.errors.
"""

from __future__ import annotations

import math
import threading
import time

from gbc_common.errors import ErrorCode, GbcError


class Deadline:
    """A point in time `seconds` from now (None: never); monotonic clock."""

    def __init__(self, seconds: float | None = None) -> None:
        if seconds is not None and not seconds > 0:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"time budget must be > 0 s, got {seconds}")
        self.budget = seconds
        self._end = math.inf if seconds is None else time.monotonic() + seconds
        self._cancel = threading.Event()  # shared with the sub-deadlines

    @classmethod
    def never(cls) -> Deadline:
        return cls(None)

    def remaining(self) -> float:
        """Seconds left (inf when there is no deadline; <= 0 once expired)."""
        return self._end - time.monotonic()

    def expired(self) -> bool:
        return self._cancel.is_set() or self.remaining() <= 0.0

    def cancel(self) -> None:
        """Stop the work: from now on this deadline and its sub-deadlines have expired
        (thread-safe: a cancel arrives on another thread than the work)."""
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def within(self, seconds: float) -> Deadline:
        """A sub-deadline `seconds` from now, or this one's end if sooner, cancelled with it."""
        child = Deadline.never()
        child.budget = seconds
        child._end = min(self._end, time.monotonic() + seconds)
        child._cancel = self._cancel
        return child

    def keep_back(self, seconds: float) -> None:
        """Bring the end `seconds` earlier (time the caller needs after the work, such as
        sending the answer); sub-deadlines made before keep their end."""
        self._end -= max(seconds, 0.0)

    def check(self, stage: str) -> None:
        """Raise GbcError naming `stage` once cancelled (CANCELED) or past (TIMEOUT)."""
        if self._cancel.is_set():
            raise GbcError(ErrorCode.CANCELED, f"{stage}: cancelled", stage=stage)
        if self.expired():
            raise GbcError(
                ErrorCode.TIMEOUT, f"{stage}: time budget of {self.budget:.3g} s used up", stage=stage
            )

    def capped(self, seconds: float) -> float:
        """`seconds`, or the time left if that is shorter (for searches that take a budget)."""
        return min(seconds, max(self.remaining(), 0.0))


def as_deadline(deadline: Deadline | None) -> Deadline:
    """`deadline`, or one that never expires."""
    return deadline if deadline is not None else Deadline.never()
