"""Size limits: a mesh or cloud above segmentation.max_vertices / max_faces or
cloud_to_mesh.max_points is refused with INVALID_INPUT naming the limit, before any work
(an input of any size is then answered at the cost of reading it)."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh
from gbc_objects import make_object
from gbc_segmentation import CloudToMeshParams, SegmentationParams, cloud_to_mesh, segment


def test_a_mesh_above_the_limits_is_refused_naming_them():
    mug = make_object("mug", seed=0, target_vertices=900).mesh
    refused = r"mesh has \d+ vertices, more than segmentation\.max_vertices = 500"
    with pytest.raises(GbcError, match=refused) as error:
        segment(mug, SegmentationParams(max_vertices=500))
    assert error.value.code == ErrorCode.INVALID_INPUT
    with pytest.raises(GbcError, match=r"more than segmentation\.max_faces = 1000"):
        segment(mug, SegmentationParams(max_faces=1000))
    assert segment(mug, SegmentationParams(max_vertices=mug.vertex_count, max_faces=mug.face_count)).parts


def test_a_huge_soup_is_refused_before_any_work():
    # 400,000 unconnected triangles: cleaning alone would take seconds; the limit answers first.
    rng = np.random.default_rng(0)
    soup = ObjectMesh(rng.uniform(0.0, 0.1, (1_200_000, 3)), np.arange(1_200_000).reshape(-1, 3))
    with pytest.raises(GbcError, match=r"more than segmentation\.max_vertices = 1000000"):
        segment(soup)


def test_a_cloud_above_the_limit_is_refused_naming_it():
    points = np.random.default_rng(1).normal(size=(5000, 3))
    refused = r"point cloud has 5000 points, more than cloud_to_mesh\.max_points = 1000"
    with pytest.raises(GbcError, match=refused):
        cloud_to_mesh(points, None, CloudToMeshParams(max_points=1000))
