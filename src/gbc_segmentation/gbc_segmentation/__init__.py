"""Part segmentation of object meshes at deep concavities (paper section 4.1) and point cloud
to mesh reconstruction."""

from gbc_segmentation.params import CloudToMeshParams, SegmentationParams
from gbc_segmentation.segment import segment, vertex_labels

__all__ = ["CloudToMeshParams", "SegmentationParams", "cloud_to_mesh", "segment", "vertex_labels"]


def __getattr__(name: str):
    # open3d is heavy: import the scanner front end only when it is asked for.
    if name == "cloud_to_mesh":
        from gbc_segmentation.cloud import cloud_to_mesh

        return cloud_to_mesh
    raise AttributeError(name)
