"""Parameters every pipeline stage node declares besides its stage's own: the input
queue, the per-input time limit and duplicate suppression (names `node.*`)."""

from __future__ import annotations

from dataclasses import dataclass

from gbc_common.params import StageParams, param


@dataclass(frozen=True)
class NodeParams(StageParams):
    queue_limit: int = param(
        200,
        "inputs a stage node holds waiting for processing; an input arriving while this many "
        "wait is answered at once with OVERLOADED instead of being processed",
        1,
        100_000,
    )
    time_limit: float = param(
        60.0,
        "seconds one input may spend in one stage; a stage past it answers TIMEOUT and "
        "takes the next input",
        0.01,
        3600.0,
    )
    duplicate_window: int = param(
        256,
        "successful inputs remembered by (object id, stamp, frame, content); an input equal "
        "to one of them, within duplicate_seconds, is a duplicate delivery (a second suite or "
        "publisher on the domain) and is dropped with a warning; 0: off",
        0,
        1_000_000,
    )
    duplicate_seconds: float = param(
        30.0,
        "how long after the first copy a repeat counts as a duplicate; later it is a new "
        "request (a bag replayed again)",
        0.0,
        86_400.0,
    )
    heartbeat_period: float = param(
        0.5,
        "seconds between the node's ALIVE messages on gbc/progress; the watchdog takes a node "
        "silent for watchdog.lease seconds as dead and answers for the inputs it held",
        0.05,
        60.0,
    )
