"""A node's word on gbc/progress (gbc_interfaces/StageProgress): ALIVE every period from a
thread of its own, and what it did with each input (TAKEN, ANSWERED, DROPPED).

The thread, not an executor timer: a service whose executor threads are all busy planning
must still sound alive, or its clients (and the watchdog, for stage nodes) would take it
for dead. Each process has its own instance id, so a restarted node is a new instance.
"""

from __future__ import annotations

import threading
import uuid
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from gbc_interfaces.msg import StageProgress

PROGRESS_TOPIC = "gbc/progress"
SERVER_STAGE = "plan_grasp_service"  # the `stage` of the PlanGrasp server's heartbeats
PERIOD = 0.5  # s between a server's ALIVE messages
LEASE = 3.0  # s of silence after which a client takes its server for dead
# Every event reaches the watchdog (events are small; a lost TAKEN would make it answer
# for an input a stage holds).
PROGRESS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)


class Heartbeat:
    def __init__(self, node: Node, stage: str, period: Callable[[], float]) -> None:
        self.node, self.stage, self.period = node, stage, period
        self.instance = uuid.uuid4().hex
        self.publisher = node.create_publisher(StageProgress, PROGRESS_TOPIC, PROGRESS_QOS)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"{stage}_heartbeat", daemon=True)
        self._thread.start()

    def event(self, event: int, header: Any, object_id: str) -> None:
        self.publisher.publish(StageProgress(header=header, object_id=object_id, stage=self.stage,
                                             instance=self.instance, event=event))

    def _run(self) -> None:
        while not self._stop.wait(self.period()):
            progress = StageProgress(stage=self.stage, instance=self.instance, event=StageProgress.ALIVE)
            try:
                progress.header.stamp = self.node.get_clock().now().to_msg()
                self.publisher.publish(progress)
            except Exception:  # the node or its context is being shut down
                return

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
