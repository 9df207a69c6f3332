"""A stage process killed (SIGKILL) while a burst of objects flows through the topic
pipeline: does every input still get exactly one answer on gbc/grasp? A burst is meshes
(on gbc/mesh) or clouds (on gbc/cloud, through cloud_to_mesh).

Used by the fault test and the reliability benchmark. The suite (a `gbc_tools.suite.Suite`
run by the caller, with the watchdog among its nodes) restarts the stage; the watchdog
answers NODE_DIED for the inputs the dead process swallowed.
"""

from __future__ import annotations

import os
import signal
import time
from collections import Counter
from dataclasses import dataclass, field

from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from gbc_interfaces.msg import Grasp, ObjectMesh, StageProgress, Status
from gbc_ros.heartbeat import PROGRESS_QOS, PROGRESS_TOPIC
from gbc_ros.pointcloud import cloud_object_id
from gbc_ros.stage_node import PIPELINE_QOS
from gbc_tools.ros_harness import Collector, is_probe, probe_mesh, spin_until, wait_for_link
from gbc_tools.suite import Suite


@dataclass
class DrillResult:
    stage: str  # killed stage, "" for none
    sent: int
    answered_once: int
    succeeded: int  # answers that are grasps
    node_died: int  # answers NODE_DIED (the watchdog's), naming the killed stage
    restarted: bool  # the suite started the stage again
    seconds: float  # from the first input to the last answer
    codes: Counter = field(default_factory=Counter)
    repeated: dict[str, list[int]] = field(default_factory=dict)  # id answered twice -> its codes
    missing: list[str] = field(default_factory=list)  # ids never answered, in sending order

    @property
    def lost(self) -> int:
        return len(self.missing)

    @property
    def duplicated(self) -> int:
        return len(self.repeated)


def burst_objects(tag: str, count: int, vertices: int = 1500) -> list[ObjectMesh]:
    """`count` small library objects (mugs, hammers, pans in turn) as messages with
    distinct ids `<tag>_<n>`, in frame "world": of `vertices` enough that every stage
    takes tens of milliseconds on each (segmentation's cost falls with coarser meshes),
    so that a stage killed after its first answers still holds inputs."""
    from gbc_objects import make_object
    from gbc_ros import convert

    objects = []
    for n in range(count):
        msg = convert.mesh_to_msg(make_object(("mug", "hammer", "pan")[n % 3], n, vertices).mesh)
        msg.object_id, msg.header.frame_id = f"{tag}_{n}", "world"
        objects.append(msg)
    return objects


def burst_clouds(first_second: int, count: int, points: int = 1500) -> list[PointCloud2]:
    """`count` clouds of `points` surface samples with their normals (hammers of seeds 0,
    1, ...: about 0.4 s each through cloud_to_mesh), in frame "world", stamped
    `first_second` + n s: a cloud's id is its stamp's (`cloud_<sec>_<nanosec>`)."""
    from std_msgs.msg import Header

    from gbc_common.geometry import sample_surface
    from gbc_objects import make_object
    from gbc_ros.pointcloud import arrays_to_cloud

    clouds = []
    for n in range(count):
        samples = sample_surface(make_object("hammer", n, 400).mesh, points, seed=n)
        header = Header(frame_id="world")
        header.stamp.sec = first_second + n
        clouds.append(arrays_to_cloud(samples.points, samples.normals, header))
    return clouds


# The kill waits half the interval between the stage's last two answers, within these (s).
KILL_GAP_MIN = 0.02
KILL_GAP_MAX = 0.5
PROBE_CLOUD_SECOND = 2_000_000_000  # stamps of the empty clouds that ready_clouds sends


def input_id(msg: ObjectMesh | PointCloud2) -> str:
    """The object id the answer on gbc/grasp carries for a mesh or cloud input."""
    return cloud_object_id(msg) if isinstance(msg, PointCloud2) else msg.object_id


class FaultDrill:
    """One node on the test's side: publishers on gbc/mesh and gbc/cloud and a collector
    on gbc/grasp, in `namespace`, against a running Suite."""

    def __init__(self, node: Node, suite: Suite, namespace: str) -> None:
        self.node, self.suite, self.namespace = node, suite, namespace.rstrip("/")
        self.publisher = node.create_publisher(ObjectMesh, f"{self.namespace}/gbc/mesh", PIPELINE_QOS)
        self.cloud_publisher = node.create_publisher(PointCloud2, f"{self.namespace}/gbc/cloud",
                                                     PIPELINE_QOS)
        self.answers = Collector(node, Grasp, f"{self.namespace}/gbc/grasp")
        # When each stage answered each input (its own ANSWERED events): the kill is timed
        # by the killed stage's answers, which a fast early stage gives long before the
        # pipeline's last answers come back.
        self.stage_answers: list[tuple[str, str, float]] = []  # (stage, object id, arrival)
        self._progress = node.create_subscription(
            StageProgress, f"{self.namespace}/{PROGRESS_TOPIC}", self._on_progress, PROGRESS_QOS)
        self._cloud_probes = 0

    def _on_progress(self, msg: StageProgress) -> None:
        if msg.event == StageProgress.ANSWERED:
            self.stage_answers.append((msg.stage, msg.object_id, time.monotonic()))

    def ready(self, timeout: float = 180.0) -> None:
        """Until a probe has travelled the whole pipeline (every hop matched)."""
        wait_for_link(self.node, self.publisher, self.answers, probe_mesh, timeout, self.suite.poll)

    def ready_clouds(self, timeout: float = 180.0) -> None:
        """Until an empty cloud on gbc/cloud has come back on gbc/grasp answered by the
        stages (its INVALID_INPUT carried along), not by the watchdog."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.suite.poll()
            probe = PointCloud2()
            probe.header.frame_id = "world"
            probe.header.stamp.sec = PROBE_CLOUD_SECOND + self._cloud_probes
            self._cloud_probes += 1
            wanted = cloud_object_id(probe)
            self.cloud_publisher.publish(probe)

            def through(wanted: str = wanted) -> bool:
                return any(m.object_id == wanted and m.status.code != Status.NODE_DIED
                           for m in self.answers.messages)

            if spin_until(self.node, through, timeout=2.0):
                return
        raise TimeoutError(f"no cloud came through within {timeout:g} s")

    def burst(self, objects: list[ObjectMesh | PointCloud2], kill: str = "", kill_after: int = 2,
              timeout: float = 180.0, settle: float = 3.0) -> DrillResult:
        """Publish `objects` (meshes or clouds) at once; SIGKILL stage `kill` once it has
        answered `kill_after` of them (its ANSWERED events on gbc/progress, so that it
        holds the rest), half the interval between its last two answers after the last;
        collect until each has an answer on gbc/grasp or `timeout`, then `settle` seconds
        more for duplicates.

        Halfway between answers keeps the kill out of the instants the stage publishes: a
        process killed between its answer reaching one reader and the next (the watchdog)
        is answered twice, and a kill on (or one answer interval after) an answer would
        land there far more often than a crash does (docs/reliability.md)."""
        if kill and kill_after < 2:
            raise ValueError("kill_after must be at least 2: the kill is timed by the answers' interval")
        ids = [input_id(msg) for msg in objects]
        if len(set(ids)) != len(ids):
            raise ValueError("burst objects need distinct object ids (clouds: distinct stamps)")
        first, first_stage_answer = len(self.answers.messages), len(self.stage_answers)
        start = time.monotonic()
        for msg in objects:
            (self.cloud_publisher if isinstance(msg, PointCloud2) else self.publisher).publish(msg)
        killed_pid, kill_at = None, None
        wanted = set(ids)

        def answers() -> list[Grasp]:
            return [m for m in self.answers.messages[first:] if not is_probe(m)]

        def step() -> bool:
            nonlocal killed_pid, kill_at
            self.suite.poll()
            now = time.monotonic()
            # When the stage to kill answered each input of this burst.
            arrivals = [at for stage, object_id, at in self.stage_answers[first_stage_answer:]
                        if stage == kill and object_id in wanted]
            if kill and kill_at is None and len(arrivals) >= kill_after:
                interval = arrivals[kill_after - 1] - arrivals[kill_after - 2]
                kill_at = arrivals[kill_after - 1] + min(max(interval / 2, KILL_GAP_MIN), KILL_GAP_MAX)
            if kill_at is not None and killed_pid is None and now >= kill_at:
                killed_pid = self.suite.processes[kill].pid
                os.kill(killed_pid, signal.SIGKILL)
            return {m.object_id for m in answers()} >= wanted

        spin_until(self.node, step, timeout=timeout)
        elapsed = time.monotonic() - start
        spin_until(self.node, lambda: (self.suite.poll(), False)[1], timeout=settle)
        got = [m for m in answers() if m.object_id in set(ids)]
        counts = Counter(m.object_id for m in got)
        restarted = bool(kill) and killed_pid is not None and self._restarted(kill, killed_pid)
        return DrillResult(
            stage=kill, sent=len(ids),
            answered_once=sum(1 for i in ids if counts[i] == 1),
            succeeded=sum(1 for m in got if m.status.code == Status.OK),
            node_died=sum(1 for m in got if m.status.code == Status.NODE_DIED and m.status.stage == kill),
            restarted=restarted, seconds=elapsed,
            codes=Counter(int(m.status.code) for m in got),
            repeated={i: [int(m.status.code) for m in got if m.object_id == i] for i in ids if counts[i] > 1},
            missing=[i for i in ids if counts[i] == 0],
        )

    def _restarted(self, stage: str, killed_pid: int, timeout: float = 60.0) -> bool:
        def up() -> bool:
            self.suite.poll()
            process = self.suite.processes[stage]
            return process.pid != killed_pid and process.poll() is None

        return spin_until(self.node, up, timeout=timeout)

    def close(self) -> None:
        self.node.destroy_subscription(self._progress)
        self.node.destroy_publisher(self.publisher)
        self.node.destroy_publisher(self.cloud_publisher)
        self.node.destroy_subscription(self.answers.subscription)


@dataclass
class ServerKillResult:
    code: str  # what the waiting client got (NODE_DIED expected)
    answered_after: float  # s from the kill to the client's answer
    restarted: bool
    next_code: str  # the next request's, once the restarted server is ready


def kill_server_mid_request(node: Node, suite: Suite, request, next_request, after: float = 1.0,
                            timeout: float = 180.0) -> ServerKillResult:
    """Send `request` to the suite's plan_grasp_service, SIGKILL the server `after` s later;
    once it is restarted and ready, send `next_request`."""
    import threading

    from gbc_tools.client import GraspClient

    client = GraspClient(node)
    if not client.wait(120.0):
        raise TimeoutError("no PlanGrasp server")
    pid = suite.processes["plan_grasp_service"].pid
    killer = threading.Timer(after, os.kill, (pid, signal.SIGKILL))
    killer.start()
    start = time.monotonic()
    result = client.call(request, timeout)
    answered_after = time.monotonic() - start - after
    killer.join()

    def restarted() -> bool:
        suite.poll()
        process = suite.processes["plan_grasp_service"]
        return process.pid != pid and process.poll() is None

    back = spin_until(node, restarted, timeout=60.0)
    next_code = "not ready"
    if back and client.wait(120.0):
        next_code = client.call(next_request, timeout).status.code.name
    return ServerKillResult(result.status.code.name, answered_after, back, next_code)
