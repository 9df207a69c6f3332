"""ROS node of the superquadric stage: SegmentedObject on `gbc/segmented` -> the same with
every part's superquadric on `gbc/fitted`, and a MarkerArray of the fitted surfaces on
`gbc/superquadric/markers`."""

from __future__ import annotations

from visualization_msgs.msg import MarkerArray

from gbc_common.deadline import Deadline
from gbc_common.model import SegmentedObject, Status
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_ros import convert, markers
from gbc_ros.stage_node import PIPELINE_QOS, StageNode, spin_node
from gbc_superquadric.fit import fit_parts
from gbc_superquadric.mesh import superquadric_mesh
from gbc_superquadric.params import FitParams


def superquadric_markers(segmented: SegmentedObject, header) -> list:
    """A translucent surface per fitted part (namespace `superquadrics`, id = label), for
    the markers.MAX_SURFACES largest parts only, at markers.SURFACE_RESOLUTION: a scan of
    thousands of fragments would otherwise cost gigabytes of marker points."""
    fitted = [part for part in segmented.parts if part.superquadric is not None]
    fitted.sort(key=lambda part: (-part.area, part.label))
    out = []
    for part in fitted[: markers.MAX_SURFACES]:
        vertices, faces = superquadric_mesh(part.superquadric, markers.SURFACE_RESOLUTION)
        out.append(markers.surface_marker(vertices, faces, header, "superquadrics", part.label))
    return out


class SuperquadricNode(StageNode):
    stage = "superquadric"

    def __init__(self) -> None:
        super().__init__(
            "superquadric", FitParams, SegmentedObjectMsg, "gbc/segmented", SegmentedObjectMsg, "gbc/fitted"
        )
        self.marker_publisher = self.create_publisher(MarkerArray, "gbc/superquadric/markers", PIPELINE_QOS)

    def process(self, msg: SegmentedObjectMsg, params: FitParams, deadline: Deadline) -> SegmentedObjectMsg:
        fitted = fit_parts(convert.segmented_from_msg(msg), params, deadline)
        if self.marker_publisher.get_subscription_count():
            self.marker_publisher.publish(
                markers.marker_array(superquadric_markers(fitted, msg.header), msg.header)
            )
        return convert.segmented_to_msg(fitted, msg.header, Status())

    def failure(self, msg: SegmentedObjectMsg, status: Status) -> SegmentedObjectMsg:
        return convert.segmented_to_msg(None, msg.header, status, object_id=msg.object_id)


def main(args: list[str] | None = None) -> None:
    spin_node(SuperquadricNode, args)
