"""RViz markers of an object stay bounded whatever its part count (a scan with hundreds
of floating fragments once cost the markers node gigabytes)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import Header

from gbc_common.model import Part, SegmentedObject, Superquadric
from gbc_objects.hostile import fragmented_mug
from gbc_ros import markers
from gbc_tools.markers_node import object_markers


def test_markers_of_a_502_part_object_are_bounded():
    mesh = fragmented_mug(500)
    labels = np.zeros(mesh.face_count, dtype=np.int64)
    labels[-4 * 500 :] = 1 + np.repeat(np.arange(500), 4)
    parts = [
        Part(
            label=label,
            face_count=int((labels == label).sum()),
            area=1.0 / (1 + label),
            superquadric=Superquadric(a1=0.01, a2=0.01, a3=0.02),
        )
        for label in range(501)
    ]
    segmented = SegmentedObject(mesh=mesh, face_labels=labels, parts=parts, handle_part=0)
    drawn = object_markers(segmented, None, Header(frame_id="world"))
    surfaces = [m for m in drawn if m.ns == "superquadrics"]
    assert len(surfaces) == markers.MAX_SURFACES
    assert {m.id for m in surfaces} == set(range(markers.MAX_SURFACES))  # the largest parts
    points = sum(len(m.points) for m in drawn)
    surface_bound = markers.MAX_SURFACES * 3 * 8 * markers.SURFACE_RESOLUTION**2 * 1.5
    assert points <= 3 * markers.MAX_MARKER_FACES + surface_bound
