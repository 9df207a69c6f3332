"""The watchdog at the end of the topic pipeline: every input gets one answer on gbc/grasp,
even when a stage process dies holding it.

It listens to the entry topics (gbc/cloud, gbc/mesh), to what each stage node says it did
(gbc/progress: TAKEN, ANSWERED, DROPPED, ALIVE) and to the answers (gbc/grasp). An input
that a dead stage swallowed (`gbc_tools.loss_tracker`: taken by a node silent for
`watchdog.lease` s, or sent to a stage that took it not within `watchdog.take_timeout` s)
is answered here, on gbc/grasps and gbc/grasp as the grasp node would, with NODE_DIED
naming the stage and why. The suite (or launch's respawn) restarts the dead stage.

Depth views (gbc/view/depth, gbc/view/cloud) are followed alike to their answer, the
view's summary on gbc/view/summary: a view that a dead `view_to_meshes` swallowed gets a
NODE_DIED summary naming the objects it had published on gbc/mesh before it died (each of
them is followed, and answered, as any mesh).
"""

from __future__ import annotations

import time
import traceback

from rclpy.node import Node
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import Image, PointCloud2

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Status
from gbc_grasp.node import best_of
from gbc_interfaces.msg import Grasp as GraspMsg
from gbc_interfaces.msg import GraspList as GraspListMsg
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
from gbc_interfaces.msg import StageProgress, ViewSummary
from gbc_ros import convert
from gbc_ros.depth_image import view_id
from gbc_ros.heartbeat import PROGRESS_QOS, PROGRESS_TOPIC
from gbc_ros.pointcloud import cloud_object_id
from gbc_ros.stage_node import INPUT_QOS, PIPELINE_QOS, DeclaredParams, spin_node
from gbc_tools.loss_tracker import Key, LossTracker, ViewObjects, WatchdogParams
from gbc_tools.node_table import PIPELINE_NODES

# The stages in order (node names are stage names), from the node table.
CHAIN = tuple(name for name in PIPELINE_NODES if name != "watchdog")
ENTRIES = {"gbc/cloud": "cloud_to_mesh", "gbc/mesh": "segmentation"}
# A depth view has a chain of its own: view_to_meshes answers it with its summary.
VIEW_STAGE = "view_to_meshes"
VIEW_ENTRIES = {"gbc/view/depth": VIEW_STAGE, "gbc/view/cloud": VIEW_STAGE}
CHECK_PERIOD = 0.2  # s between looks for lost inputs


def message_key(msg, object_id: str) -> Key:
    """The tracker's key of a message with a header (a cloud's id is derived from it)."""
    stamp = msg.header.stamp
    return (object_id, int(stamp.sec), int(stamp.nanosec), msg.header.frame_id)


class WatchdogNode(Node):
    def __init__(self) -> None:
        super().__init__("watchdog")
        self._declared = DeclaredParams(self, WatchdogParams, prefix="watchdog.")
        self.tracker = LossTracker(CHAIN, ENTRIES)
        self.views = LossTracker((VIEW_STAGE,), VIEW_ENTRIES)
        self.view_objects = ViewObjects()
        self.list_publisher = self.create_publisher(GraspListMsg, "gbc/grasps", PIPELINE_QOS)
        self.best_publisher = self.create_publisher(GraspMsg, "gbc/grasp", PIPELINE_QOS)
        self.summary_publisher = self.create_publisher(ViewSummary, "gbc/view/summary", PIPELINE_QOS)
        overridable = QoSOverridingOptions.with_default_policies()
        # Entry topics as the stages take them (the same qos_overrides let a sensor through).
        self.create_subscription(PointCloud2, "gbc/cloud", self._on_cloud, INPUT_QOS,
                                 qos_overriding_options=overridable)
        self.create_subscription(ObjectMeshMsg, "gbc/mesh", self._on_mesh, INPUT_QOS,
                                 qos_overriding_options=overridable)
        self.create_subscription(Image, "gbc/view/depth", self._on_view, INPUT_QOS,
                                 qos_overriding_options=overridable)
        self.create_subscription(PointCloud2, "gbc/view/cloud", self._on_view, INPUT_QOS,
                                 qos_overriding_options=overridable)
        self.create_subscription(StageProgress, PROGRESS_TOPIC, self._on_progress, PROGRESS_QOS)
        self.create_subscription(GraspMsg, "gbc/grasp", self._on_grasp, INPUT_QOS)
        self.create_subscription(ViewSummary, "gbc/view/summary", self._on_summary, INPUT_QOS)
        self.create_timer(CHECK_PERIOD, self._check)
        self.get_logger().info(f"watchdog: {PROGRESS_TOPIC} -> answers for lost inputs on gbc/grasp, "
                               "for lost views on gbc/view/summary")

    def _configure(self) -> None:
        params = self._declared.value
        for tracker in (self.tracker, self.views):
            tracker.lease, tracker.take_timeout = params.lease, params.take_timeout

    def _on_cloud(self, msg: PointCloud2) -> None:
        self.tracker.sent("gbc/cloud", message_key(msg, cloud_object_id(msg)), msg.header, time.monotonic())

    def _on_mesh(self, msg: ObjectMeshMsg) -> None:
        self.tracker.sent("gbc/mesh", message_key(msg, msg.object_id), msg.header, time.monotonic())
        self.view_objects.published(msg.object_id)

    def _on_view(self, msg: Image | PointCloud2) -> None:
        topic = "gbc/view/depth" if isinstance(msg, Image) else "gbc/view/cloud"
        name = view_id(msg.header)
        self.view_objects.sent(name)
        self.views.sent(topic, message_key(msg, name), msg.header, time.monotonic())

    def _on_progress(self, msg: StageProgress) -> None:
        tracker = self.views if msg.stage == VIEW_STAGE else self.tracker
        if msg.stage not in tracker.chain:
            return
        now, key = time.monotonic(), message_key(msg, msg.object_id)
        if msg.event == StageProgress.ALIVE:
            tracker.alive(msg.stage, msg.instance, now)
        elif msg.event == StageProgress.TAKEN:
            tracker.taken(msg.stage, msg.instance, key, msg.header, now)
        elif msg.event == StageProgress.ANSWERED:
            tracker.answered(msg.stage, msg.instance, key, msg.header, now)
        elif msg.event == StageProgress.DROPPED:
            tracker.dropped(msg.stage, msg.instance, key, now)

    def _on_grasp(self, msg: GraspMsg) -> None:
        self.tracker.finish(message_key(msg, msg.object_id))

    def _on_summary(self, msg: ViewSummary) -> None:
        self.view_objects.answered(msg.view_id)
        self.views.finish(message_key(msg, msg.view_id))

    def _check(self) -> None:
        try:
            self._configure()
            now = time.monotonic()
            for lost in self.views.due(now):
                error = GbcError(ErrorCode.NODE_DIED, f"{lost.stage}: no answer: {lost.reason}")
                summary = ViewSummary(header=lost.header, view_id=lost.key[0],
                                      object_ids=self.view_objects.answered(lost.key[0]),
                                      status=convert.status_to_msg(Status.failure(error, stage=lost.stage)))
                self.summary_publisher.publish(summary)
                self.get_logger().warning(f"answered view {lost.key[0]!r} for the pipeline: {error}")
            for lost in self.tracker.due(now):
                object_id = lost.key[0]
                error = GbcError(ErrorCode.NODE_DIED, f"{lost.stage}: no answer: {lost.reason}")
                answer = convert.grasp_list_to_msg(
                    [], lost.header, Status.failure(error, stage=lost.stage), object_id=object_id
                )
                self.list_publisher.publish(answer)
                self.best_publisher.publish(best_of(answer))
                if not object_id.startswith("__probe"):
                    self.get_logger().warning(f"answered {object_id!r} for the pipeline: {error}")
        except Exception:  # a bug must not take the watchdog down
            self.get_logger().error(f"watchdog check failed:\n{traceback.format_exc()}")


def main(args: list[str] | None = None) -> None:
    spin_node(WatchdogNode, args)
