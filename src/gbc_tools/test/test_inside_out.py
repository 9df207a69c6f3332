"""An inside-out mesh (every face's winding reversed) must give the handle and outward
contact normals of the mesh itself: gbc_common.geometry.outward_oriented restores it
before segmentation."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.geometry import face_normals, outward_oriented
from gbc_common.model import ObjectMesh
from gbc_objects import make_object
from gbc_segmentation import segment
from gbc_tools.pipeline import PipelineConfig, run_pipeline


@pytest.fixture(scope="module")
def mug() -> ObjectMesh:
    return make_object("mug", target_vertices=900).mesh


def _inside_out(mesh: ObjectMesh) -> ObjectMesh:
    return ObjectMesh(mesh.vertices, mesh.faces[:, ::-1], f"{mesh.object_id}_inside_out")


def test_the_restored_mesh_segments_exactly_like_the_original(mug):
    restored, flipped = outward_oriented(_inside_out(mug))
    assert flipped
    expected = segment(mug)
    assert len(expected.parts) >= 2
    np.testing.assert_array_equal(segment(restored).face_labels, expected.face_labels)


def test_inside_out_mesh_gets_the_same_handle_and_outward_normals_through_the_pipeline(mug):
    config = PipelineConfig(seed=0)
    expected = run_pipeline(mug, config)
    result = run_pipeline(_inside_out(mug), config)
    assert expected.status.success and result.status.success, result.status.message
    np.testing.assert_array_equal(result.segmented.face_labels, expected.segmented.face_labels)
    assert result.grasp.handle_part == expected.grasp.handle_part
    outward = face_normals(mug)
    for contact in result.grasp.contacts:
        assert np.dot(contact.normal, outward[contact.face]) > 0.0
