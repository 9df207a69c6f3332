"""ROS nodes of the segmentation stage: parameters, message conversion, the library call.

- `segmentation`: gbc_interfaces/ObjectMesh on `gbc/mesh` -> SegmentedObject on `gbc/segmented`
- `cloud_to_mesh`: sensor_msgs/PointCloud2 on `gbc/cloud` -> ObjectMesh on `gbc/mesh`
  (object id of a cloud: `cloud_<sec>_<nanosec>` of its header stamp, since PointCloud2
  has no id field)
"""

from __future__ import annotations

from sensor_msgs.msg import PointCloud2

from gbc_common.deadline import Deadline
from gbc_common.geometry import outward_oriented
from gbc_common.model import ObjectMesh, Status
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_ros import convert
from gbc_ros.pointcloud import cloud_object_id, cloud_to_arrays
from gbc_ros.stage_node import StageNode, spin_node
from gbc_segmentation.params import CloudToMeshParams, SegmentationParams
from gbc_segmentation.segment import segment


class SegmentationNode(StageNode):
    stage = "segmentation"

    def __init__(self) -> None:
        super().__init__(
            "segmentation", SegmentationParams, ObjectMeshMsg, "gbc/mesh", SegmentedObjectMsg, "gbc/segmented"
        )

    def process(
        self, msg: ObjectMeshMsg, params: SegmentationParams, deadline: Deadline
    ) -> SegmentedObjectMsg:
        mesh, _ = outward_oriented(convert.mesh_from_msg(msg))  # inside-out input: winding reversed
        segmented = segment(mesh, params, deadline)
        return convert.segmented_to_msg(segmented, msg.header, Status())

    def failure(self, msg: ObjectMeshMsg, status: Status) -> SegmentedObjectMsg:
        return convert.segmented_to_msg(None, msg.header, status, object_id=msg.object_id)


class CloudToMeshNode(StageNode):
    stage = "cloud_to_mesh"

    def __init__(self) -> None:
        super().__init__(
            "cloud_to_mesh", CloudToMeshParams, PointCloud2, "gbc/cloud", ObjectMeshMsg, "gbc/mesh"
        )

    def process(self, msg: PointCloud2, params: CloudToMeshParams, deadline: Deadline) -> ObjectMeshMsg:
        from gbc_segmentation.cloud import cloud_to_mesh  # open3d: loaded by this node only

        points, normals = cloud_to_arrays(msg)
        mesh = cloud_to_mesh(points, normals, params, deadline)
        mesh.object_id, mesh.frame_id = cloud_object_id(msg), msg.header.frame_id
        return convert.mesh_to_msg(mesh, msg.header)

    def input_object_id(self, msg: PointCloud2) -> str:
        return cloud_object_id(msg)

    def failure(self, msg: PointCloud2, status: Status) -> ObjectMeshMsg:
        empty = ObjectMesh(vertices=[], faces=[], object_id=cloud_object_id(msg))
        return convert.mesh_to_msg(empty, msg.header, status)


def main_segmentation(args: list[str] | None = None) -> None:
    spin_node(SegmentationNode, args)


def main_cloud_to_mesh(args: list[str] | None = None) -> None:
    spin_node(CloudToMeshNode, args)
