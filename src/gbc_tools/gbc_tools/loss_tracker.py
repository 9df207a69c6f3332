"""Which inputs of the topic pipeline a dead stage swallowed (the watchdog's bookkeeping).

An input is known by (object id, stamp, frame). The tracker hears where each one is: sent
on an entry topic (gbc/cloud, gbc/mesh), TAKEN or ANSWERED by a stage node instance
(gbc/progress), answered at the end (gbc/grasp). It follows the input to the furthest stage
of the chain that has heard of it:
- taken there by an instance that has since gone silent for `lease` seconds (its process
  died: SIGKILL, a crash, the OOM killer): lost with it;
- sent on (by the stage before, or by the sender) to a stage that has not taken it within
  `take_timeout` seconds, though nodes of that stage have been seen alive: it was published
  while no node of the stage listened (dead, or restarting), and volatile topics keep
  nothing for a node that joins later. The wait counts only while no live node of the stage
  holds an input, and from the stage's last answer: a node that works on one input leaves
  the next one queued, untaken, for as long as that work takes.
`due(now)` returns those, once each; the watchdog answers them with NODE_DIED. An input
the stage itself answers, or drops as a repeat of one it took (DROPPED), is never
returned, and a live instance's input is never judged: a slow stage is not a dead one.
`ViewObjects` keeps the objects each depth view has had published, for the NODE_DIED
summary of a view. No ROS here, so that the rules are tested with a clock.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from gbc_common.params import StageParams, param


@dataclass(frozen=True)
class WatchdogParams(StageParams):
    # Long enough for a stage's work to hold the GIL from its heartbeat thread on a slow
    # machine: open3d's Poisson meshing of a 20,000-point cloud held it for 1.8 s, and the
    # shared machine's speed halves at times.
    lease: float = param(
        6.0,
        "seconds a stage node may be silent on gbc/progress (it says ALIVE every "
        "node.heartbeat_period) before it counts as dead and the inputs it took are answered "
        "NODE_DIED",
        0.2,
        3600.0,
    )
    take_timeout: float = param(
        5.0,
        "seconds an input sent to a stage may wait for a node of that stage to take it; past "
        "it, it was sent while none listened (dead or restarting) and is answered NODE_DIED",
        0.2,
        3600.0,
    )


Key = tuple[str, int, int, str]  # object id, stamp sec, stamp nanosec, frame


@dataclass
class Tracked:
    """One input on its way: the furthest stage that has heard of it, and how."""

    key: Key
    header: Any  # the input's header, copied into the answer
    position: int  # index in the chain of the stage it waits for, or is held by
    holder: str | None  # instance that took it at `position`; None: not taken yet
    since: float  # when it reached `position`


@dataclass
class Lost:
    key: Key
    header: Any
    stage: str
    reason: str


@dataclass
class LossTracker:
    chain: Sequence[str]  # stage names in order, e.g. cloud_to_mesh ... grasp
    entries: dict[str, str]  # entry topic -> the stage that takes it
    take_timeout: float = 5.0
    lease: float = 6.0
    capacity: int = 10_000  # inputs tracked at most, and answered ones remembered (the oldest go)
    tracked: OrderedDict[Key, Tracked] = field(default_factory=OrderedDict)
    # Inputs answered: a stage's event that arrives after the answer (events of different
    # nodes may cross) must not start tracking the input again. Sending it anew does.
    finished: OrderedDict[Key, None] = field(default_factory=OrderedDict)
    last_heard: dict[str, float] = field(default_factory=dict)  # instance -> time
    instance_stage: dict[str, str] = field(default_factory=dict)
    # Stages a node of which has been seen: one runs here (a dead one is awaited back), so an
    # input sent to it and not taken is lost. An input for a stage never seen is not judged.
    stages_seen: set[str] = field(default_factory=set)
    freed: dict[str, float] = field(default_factory=dict)  # stage -> when a node of it last answered

    def sent(self, topic: str, key: Key, header: Any, now: float) -> None:
        """An input on an entry topic."""
        stage = self.entries[topic]
        self.finished.pop(key, None)
        self._reach(key, header, self.chain.index(stage), None, now)

    def taken(self, stage: str, instance: str, key: Key, header: Any, now: float) -> None:
        self.alive(stage, instance, now)
        if key not in self.finished:
            self._reach(key, header, self.chain.index(stage), instance, now)

    def answered(self, stage: str, instance: str, key: Key, header: Any, now: float) -> None:
        self.alive(stage, instance, now)
        self.freed[stage] = now
        position = self.chain.index(stage)
        if position == len(self.chain) - 1:
            self.finish(key)
        elif key not in self.finished:
            self._reach(key, header, position + 1, None, now)

    def dropped(self, stage: str, instance: str, key: Key, now: float) -> None:
        """A stage dropped the input as a repeat of one it took (answered on its own)."""
        self.alive(stage, instance, now)
        self.freed[stage] = now
        item = self.tracked.get(key)
        if item is not None and item.holder is None and item.position == self.chain.index(stage):
            self.finish(key)

    def finish(self, key: Key) -> None:
        """The input has its answer."""
        self.tracked.pop(key, None)
        self.finished[key] = None
        self.finished.move_to_end(key)
        while len(self.finished) > self.capacity:
            self.finished.popitem(last=False)

    def alive(self, stage: str, instance: str, now: float) -> None:
        self.last_heard[instance] = now
        self.instance_stage[instance] = stage
        self.stages_seen.add(stage)

    def _reach(self, key: Key, header: Any, position: int, holder: str | None, now: float) -> None:
        item = self.tracked.get(key)
        if item is None:
            self.tracked[key] = Tracked(key, header, position, holder, now)
            while len(self.tracked) > self.capacity:
                self.tracked.popitem(last=False)
        elif position > item.position or (position == item.position and holder is not None):
            item.position, item.holder, item.since = position, holder, now

    def due(self, now: float) -> list[Lost]:
        """Inputs that no stage will answer, each returned once (then finished)."""
        dead = {i for i, heard in self.last_heard.items() if now - heard > self.lease}
        busy = {self.chain[item.position] for item in self.tracked.values()
                if item.holder is not None and item.holder not in dead}
        lost = []
        for item in list(self.tracked.values()):
            stage = self.chain[item.position]
            if item.holder is not None and item.holder in dead:
                reason = (f"the {stage} node that took it died (no sign of life for "
                          f"{self.lease:g} s)")
            elif (item.holder is None and stage in self.stages_seen and stage not in busy
                  and now - max(item.since, self.freed.get(stage, item.since)) > self.take_timeout):
                reason = (f"no {stage} node took it within {self.take_timeout:g} s of its sending "
                          "(no node of it listened: dead, restarting, or not yet matched)")
            else:
                continue
            lost.append(Lost(item.key, item.header, stage, reason))
            self.finish(item.key)
        for instance in dead:
            del self.last_heard[instance]
            del self.instance_stage[instance]
        return lost


class ViewObjects:
    """The objects each view has had published (view_to_meshes' ids, `<view id>/object_<k>`),
    named in the NODE_DIED summary of a view whose node died. Readers of separate topics
    get a view, its objects and its summary in no set order (a mesh may come before its
    view's cloud, or after its summary), so a view's arrival resets nothing, and a mesh of
    a view already answered is not kept (until the view is sent again). A view sent again
    publishes the same ids, kept once each (a dict as an ordered set)."""

    def __init__(self, capacity: int = 10_000) -> None:
        self.capacity = capacity
        self.views: OrderedDict[str, dict[str, None]] = OrderedDict()
        self.done: OrderedDict[str, None] = OrderedDict()  # answered views, the latest

    def sent(self, view: str) -> None:
        """The view came in (again): its meshes count from now on."""
        self.done.pop(view, None)

    def published(self, object_id: str) -> None:
        view, slash, _ = object_id.partition("/")
        if not (slash and view.startswith("view_")) or view in self.done:
            return  # not an object of a view, or a late one of a view answered
        self.views.setdefault(view, {})[object_id] = None
        while len(self.views) > self.capacity:
            self.views.popitem(last=False)

    def answered(self, view: str) -> list[str]:
        """The view's objects, forgotten."""
        self.done[view] = None
        while len(self.done) > self.capacity:
            self.done.popitem(last=False)
        return list(self.views.pop(view, {}))
