"""The suite's restart policy on a simulated clock: back-off between restarts, giving up
on a node that keeps dying, a fresh start for one that ran for a while."""

from __future__ import annotations

import itertools

import pytest

from gbc_tools import suite as suite_module
from gbc_tools.suite import CrashLoopError, RestartPolicy, Suite


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


class FakeProcess:
    """A node process that exits `lifetime` seconds after it started."""

    def __init__(self, clock: Clock, lifetime: float) -> None:
        self.clock, self.started, self.lifetime = clock, clock.now, lifetime
        self.pid = 2**30  # no such process, should a real signal ever be sent

    def poll(self) -> int | None:
        return 1 if self.clock.now >= self.started + self.lifetime else None


@pytest.fixture
def launches(monkeypatch):
    """Start times of every launched node process; lifetimes[name] sets how long each lives."""
    started: list[tuple[str, float]] = []
    clock = Clock()
    lifetimes: dict[str, float] = {}
    suites: list[Suite] = []

    def start_process(module, args, env=None):
        started.append((args[0], clock.now))
        return FakeProcess(clock, lifetimes.get(args[0], 1e9))

    def make_suite(names: list[str], **kwargs) -> Suite:
        suites.append(Suite(names, None, clock=clock, **kwargs))
        return suites[-1]

    monkeypatch.setattr(suite_module, "start_process", start_process)
    monkeypatch.setattr(suite_module, "stop_processes", lambda processes: {})
    yield started, clock, lifetimes, make_suite
    for suite in suites:
        suite.stop()  # also drops its atexit hook


def run_until_crash_loop(suite: Suite, clock: Clock, limit: float = 600.0) -> str:
    while clock.now < 1000.0 + limit:
        clock.now += 0.05
        try:
            suite.poll()
        except CrashLoopError as error:
            return str(error)
    raise AssertionError("the suite never gave up")


def test_a_node_that_keeps_dying_is_restarted_with_doubling_delays_then_given_up(launches):
    started, clock, lifetimes, make_suite = launches
    lifetimes["grasp"] = 0.0  # dies at once, every time
    suite = make_suite(["grasp", "handle"])
    suite.start()
    message = run_until_crash_loop(suite, clock)
    times = [t for name, t in started if name == "grasp"]
    assert len(times) == 1 + RestartPolicy().max_restarts == 6
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert gaps == pytest.approx([0.5, 1.0, 2.0, 4.0, 8.0], abs=0.11)
    assert "grasp" in message and "5 restarts within 60 s" in message
    assert [name for name, _ in started].count("handle") == 1, "the healthy node was left alone"


def test_delays_are_capped_and_a_node_that_ran_a_while_starts_afresh(launches):
    started, clock, lifetimes, make_suite = launches
    policy = RestartPolicy(first_delay=0.5, max_delay=3.0, max_restarts=4, window=60.0)
    assert [policy.delay(n) for n in range(5)] == [0.5, 1.0, 2.0, 3.0, 3.0]
    lifetimes["handle"] = 70.0  # longer than the window: each death counts as the first
    suite = make_suite(["handle"], policy=policy)
    suite.start()
    for _ in range(int(400 / 0.05)):
        clock.now += 0.05
        suite.poll()  # never raises: restarts never pile up within 60 s
    times = [t for _, t in started]
    assert len(times) == 6 and suite.restarts["handle"] == 5
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert gaps == pytest.approx([70.5] * 5, abs=0.11), "each restart waited the first delay"


def test_no_respawn_leaves_a_dead_node_down(launches):
    started, clock, lifetimes, make_suite = launches
    lifetimes["handle"] = 0.0
    suite = make_suite(["handle"], respawn=False)
    suite.start()
    for _ in range(100):
        clock.now += 0.05
        suite.poll()
    assert len(started) == 1 and suite.restarts["handle"] == 0
