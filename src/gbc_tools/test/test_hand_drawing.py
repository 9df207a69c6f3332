"""The hand in pictures and markers: posed where the grasp puts it, and backed off for the
pre-grasp."""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh

from gbc_common.model import SegmentedObject
from gbc_grasp.hand_planner import plan_grasps
from gbc_grasp.params import GraspParams
from gbc_objects import make_object
from gbc_tools.report import hand_drawings


def _franka_grasp():
    labelled = make_object("hammer", seed=101)
    segmented = SegmentedObject(mesh=labelled.mesh, face_labels=labelled.face_part, parts=[],
                                handle_part=labelled.handle_labels[0])
    params = GraspParams(hand="franka_hand", time_budget=30.0, seed=101, hand_grasps=1)
    return plan_grasps(segmented, params)[0]


def test_the_drawn_hand_touches_the_contacts_and_its_pre_grasp_is_backed_off(tmp_path):
    grasp = _franka_grasp()
    (at_grasp, grasp_alpha), (at_pre_grasp, pre_alpha) = hand_drawings(grasp)
    assert grasp_alpha > pre_alpha
    drawn = trimesh.util.concatenate([trimesh.Trimesh(v, f, process=False) for v, f in at_grasp])
    contacts = np.array([c.position for c in grasp.contacts])
    gaps = drawn.nearest.on_surface(contacts)[1]  # a drawn pad passes through each contact
    assert gaps.max() < 1.5e-3
    # The wrist link (the first mesh) only moves by the back-off: open fingers do not move it.
    shift = at_pre_grasp[0][0] - at_grasp[0][0]
    expected = -grasp.pre_grasp_approach.direction * grasp.pre_grasp_approach.desired_distance
    np.testing.assert_allclose(shift, np.broadcast_to(expected, shift.shape), atol=1e-9)


def test_point_contacts_draw_no_hand():
    grasp = dataclasses.replace(_franka_grasp(), hand_name="none")
    assert hand_drawings(grasp) == [] and hand_drawings(None) == []
