"""The one RViz topic of the suite, `gbc/markers`: parts coloured (handle black), fitted
superquadrics, contacts with friction cones, for each object that reaches `gbc/grasp`.

Pairs each Grasp with the SegmentedObject of the same object id from `gbc/handled`.
"""

from __future__ import annotations

import traceback
from collections import OrderedDict

from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from gbc_common.errors import GbcError
from gbc_common.memory import release_freed_memory
from gbc_common.model import Grasp, SegmentedObject
from gbc_grasp.node import grasp_markers
from gbc_interfaces.msg import Grasp as GraspMsg
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_ros import convert, markers
from gbc_ros.stage_node import PIPELINE_QOS, spin_node
from gbc_superquadric.node import superquadric_markers

KEEP_OBJECTS = 32  # handled objects waiting for their grasp


def object_markers(segmented: SegmentedObject, grasp: Grasp | None, header) -> list:
    drawn = [markers.parts_marker(segmented, header), *superquadric_markers(segmented, header)]
    if grasp is not None:
        drawn += grasp_markers(grasp, segmented, header)
    return drawn


class MarkersNode(Node):
    def __init__(self) -> None:
        super().__init__("markers")
        self.handled: OrderedDict[str, SegmentedObjectMsg] = OrderedDict()
        self.publisher = self.create_publisher(MarkerArray, "gbc/markers", PIPELINE_QOS)
        self.create_subscription(SegmentedObjectMsg, "gbc/handled", self.on_handled, PIPELINE_QOS)
        self.create_subscription(GraspMsg, "gbc/grasp", self.on_grasp, PIPELINE_QOS)

    def on_handled(self, msg: SegmentedObjectMsg) -> None:
        # Nothing is kept or drawn while nobody looks: markers cost memory and time.
        if not self.publisher.get_subscription_count() or msg.status.code != msg.status.OK:
            return
        self.handled[msg.object_id] = msg
        while len(self.handled) > KEEP_OBJECTS:
            self.handled.popitem(last=False)

    def on_grasp(self, msg: GraspMsg) -> None:
        handled = self.handled.pop(msg.object_id, None)
        if handled is None or not self.publisher.get_subscription_count():
            return
        try:
            segmented = convert.segmented_from_msg(handled)
            grasp = convert.grasp_from_msg(msg) if msg.status.code == msg.status.OK else None
            self.publisher.publish(
                markers.marker_array(object_markers(segmented, grasp, msg.header), msg.header)
            )
        except GbcError as error:
            self.get_logger().warning(f"no markers for {msg.object_id!r}: {error}")
        except Exception:  # a bug must not take the node down
            self.get_logger().error(f"markers for {msg.object_id!r} failed:\n{traceback.format_exc()}")
        finally:
            del handled
            release_freed_memory()


def main(args: list[str] | None = None) -> None:
    spin_node(MarkersNode, args)
