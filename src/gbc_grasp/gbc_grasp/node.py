"""ROS node of the grasp stage: SegmentedObject with a handle on `gbc/handled` -> Grasp on
`gbc/grasp` (or a failure with its reason), and contact + friction-cone markers on
`gbc/grasp/markers`."""

from __future__ import annotations

from visualization_msgs.msg import MarkerArray

from gbc_common import convert, markers
from gbc_common.deadline import Deadline
from gbc_common.model import Grasp, SegmentedObject, Status
from gbc_common.stage_node import PIPELINE_QOS, StageNode, spin_node
from gbc_grasp.params import GraspParams
from gbc_grasp.planner import fallback_note, plan_grasp
from gbc_grasp.wrench import friction_cone_edges
from gbc_interfaces.msg import Grasp as GraspMsg
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg


def grasp_markers(grasp: Grasp, segmented: SegmentedObject, header) -> list:
    """Contacts and their friction cones, sized to the object."""
    size = 0.15 * max(segmented.mesh.bounding_box_diagonal(), 1e-6)
    cones = [
        friction_cone_edges(c.normal, grasp.friction_coefficient, grasp.cone_edges) for c in grasp.contacts
    ]
    return markers.contact_markers(grasp.contacts, cones, header, size)


class GraspNode(StageNode):
    stage = "grasp"

    def __init__(self) -> None:
        super().__init__("grasp", GraspParams, SegmentedObjectMsg, "gbc/handled", GraspMsg, "gbc/grasp")
        self.marker_publisher = self.create_publisher(MarkerArray, "gbc/grasp/markers", PIPELINE_QOS)

    def process(self, msg: SegmentedObjectMsg, params: GraspParams, deadline: Deadline) -> GraspMsg:
        segmented = convert.segmented_from_msg(msg)
        grasp = plan_grasp(segmented, params, deadline)
        if self.marker_publisher.get_subscription_count():
            self.marker_publisher.publish(
                markers.marker_array(grasp_markers(grasp, segmented, msg.header), msg.header)
            )
        note = fallback_note(segmented, grasp)
        if note:
            self.get_logger().warning(f"{msg.object_id}: {note}")
        return convert.grasp_to_msg(grasp, msg.header, Status(message=note), object_id=msg.object_id)

    def failure(self, msg: SegmentedObjectMsg, status: Status) -> GraspMsg:
        return convert.grasp_to_msg(None, msg.header, status, object_id=msg.object_id)


def main(args: list[str] | None = None) -> None:
    spin_node(GraspNode, args)
