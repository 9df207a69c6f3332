"""`view_to_meshes`: one depth view (sensor_msgs/Image + CameraInfo) to a mesh per object.

- in: `gbc/view/depth` (16UC1 mm or 32FC1 m, the camera's optical frame) with the latest
  `gbc/view/camera_info` of the same frame; or `gbc/view/cloud`, a PointCloud2 (organized
  or not) in the camera's optical frame, the camera at its origin, or in another frame
  (base_link) for which the latest `gbc/view/camera_pose` (geometry_msgs/PoseStamped, its
  header's frame the cloud's) gives the camera's optical frame there: the split runs in the
  optical frame, and the objects' meshes (their viewpoint the camera) and the table's plane
  are placed in the cloud's frame (as the service's `camera_pose`);
- out: each object on the view's table as gbc_interfaces/ObjectMesh on `gbc/mesh`, id
  `view_<sec>_<nanosec>/object_<k>` (left to right), the view's header (frame and stamp),
  answered on `gbc/grasp` by the pipeline like any mesh; then one ViewSummary per view on
  `gbc/view/summary`, naming them, or saying why the view gave none.
"""

from __future__ import annotations

import threading

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image, PointCloud2

from gbc_common.camera import CameraIntrinsics, depth_image_points
from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import placement
from gbc_common.model import ObjectMesh, Status
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
from gbc_interfaces.msg import ViewSummary
from gbc_ros import convert
from gbc_ros.depth_image import depth_from_msg, intrinsics_from_msg, view_id
from gbc_ros.pointcloud import cloud_to_arrays
from gbc_ros.stage_node import INPUT_QOS, PIPELINE_QOS, DeclaredParams, StageNode, spin_node
from gbc_segmentation.params import CloudToMeshParams, SceneParams
from gbc_segmentation.scene import CameraPose, mesh_seen_sides, split_scene


class ViewToMeshesNode(StageNode):
    stage = "view_to_meshes"

    def __init__(self) -> None:
        super().__init__("view_to_meshes", SceneParams, Image, "gbc/view/depth", ViewSummary,
                         "gbc/view/summary")
        # Meshing is cloud_to_mesh's, configured by the same YAML section.
        self._cloud_declared = DeclaredParams(self, CloudToMeshParams, prefix="cloud_to_mesh.")
        self.mesh_publisher = self.create_publisher(ObjectMeshMsg, "gbc/mesh", PIPELINE_QOS)
        self._cameras: dict[str, CameraIntrinsics] = {}
        self._camera_poses: dict[str, PoseStamped] = {}  # a cloud's frame -> the camera's pose there
        self._cameras_lock = threading.Lock()
        self.create_subscription(CameraInfo, "gbc/view/camera_info", self._on_camera_info, INPUT_QOS)
        self.create_subscription(PoseStamped, "gbc/view/camera_pose", self._on_camera_pose, INPUT_QOS)
        self.add_input(PointCloud2, "gbc/view/cloud")  # a view as points, answered alike

    def _on_camera_info(self, msg: CameraInfo) -> None:
        try:
            camera = intrinsics_from_msg(msg)
        except GbcError as error:
            self.get_logger().warning(f"camera_info of {msg.header.frame_id!r} ignored: {error}",
                                      throttle_duration_sec=10.0)
            return
        with self._cameras_lock:
            self._cameras[msg.header.frame_id] = camera

    def _on_camera_pose(self, msg: PoseStamped) -> None:
        with self._cameras_lock:
            self._camera_poses[msg.header.frame_id] = msg

    def input_object_id(self, msg: Image | PointCloud2) -> str:
        return view_id(msg.header)

    def camera_pose(self, msg: Image | PointCloud2) -> CameraPose | None:
        """The camera's optical frame in the view's frame (None: the view is in it)."""
        with self._cameras_lock:
            pose = self._camera_poses.get(msg.header.frame_id)
        if pose is None:
            return None
        found = placement(*convert.pose_from_msg(pose.pose), what=f"camera_pose of {msg.header.frame_id!r}")
        if found is not None and isinstance(msg, Image):
            raise GbcError(ErrorCode.INVALID_INPUT, f"gbc/view/camera_pose gives a camera pose in "
                           f"{msg.header.frame_id!r}, the depth image's frame: a depth image is in its "
                           "camera's optical frame, a camera pose is for a cloud in another frame")
        return found

    def view_points(self, msg: Image | PointCloud2) -> np.ndarray:
        """The view's points in the frame of its header."""
        if isinstance(msg, PointCloud2):
            return cloud_to_arrays(msg)[0]
        with self._cameras_lock:
            camera = self._cameras.get(msg.header.frame_id)
        if camera is None:
            raise GbcError(ErrorCode.INVALID_INPUT,
                           f"no CameraInfo for frame {msg.header.frame_id!r} on gbc/view/camera_info yet")
        return depth_image_points(*depth_from_msg(msg), camera)

    def process(self, msg: Image | PointCloud2, params: SceneParams, deadline: Deadline) -> ViewSummary:
        name = view_id(msg.header)
        camera_pose = self.camera_pose(msg)
        split = split_scene(self.view_points(msg), name, params, camera_pose)
        deadline.check(self.stage)
        published = []
        for meshed in mesh_seen_sides(split, self._cloud_declared.value, params):
            if meshed.mesh is None:
                # The object still gets its one answer: a failed mesh, carried to gbc/grasp.
                empty = ObjectMesh(vertices=[], faces=[], object_id=meshed.found.object_id)
                failed = Status.failure(meshed.error, stage="cloud_to_mesh")
                self.mesh_publisher.publish(convert.mesh_to_msg(empty, msg.header, failed))
            else:
                meshed.mesh.frame_id = msg.header.frame_id
                self.mesh_publisher.publish(convert.mesh_to_msg(meshed.mesh, msg.header))
            published.append(meshed.found.object_id)
        summary = ViewSummary(header=msg.header, view_id=name, object_ids=published,
                              table_points=split.table_points, status=convert.status_to_msg(Status()))
        if split.plane is not None:
            summary.plane = [float(v) for v in split.view_plane()]
        return summary

    def failure(self, msg: Image | PointCloud2, status: Status) -> ViewSummary:
        return ViewSummary(header=msg.header, view_id=view_id(msg.header),
                           status=convert.status_to_msg(status))


def main(args: list[str] | None = None) -> None:
    spin_node(ViewToMeshesNode, args)
