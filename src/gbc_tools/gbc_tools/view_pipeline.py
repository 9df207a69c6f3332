"""One depth view through the pipeline: the scene split into objects, each meshed and grasped.

The view's points are in the camera's optical frame and every result stays in it (the
input's frame). Each object the split finds (`gbc_segmentation.scene`) is answered on its
own, under the id `<view id>/object_<k>`: meshed from the side the camera saw
(`cloud_to_mesh`, normals towards the camera), then segmented, fitted, its handle chosen
and grasped by `run_pipeline`. A view that cannot be split gets one failed answer for the
view; a view with no object on its table gets none (its summary says so).

Each mesh carries the camera as its viewpoint, so the stages treat it as one seen side
wherever they run (here, the service or the topic pipeline): the fits keep out of the
seen free space and complete the hidden side (`gbc_superquadric`), and the grasp stage
grasps that side only when the seen side gives no grasp, with a friction margin
(`gbc_grasp.plan_grasps`); each contact says whether it is on seen surface.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from gbc_common.deadline import Deadline
from gbc_common.errors import GbcError
from gbc_common.model import ObjectMesh, Status
from gbc_tools.pipeline import PipelineConfig, PipelineResult, run_pipeline

if TYPE_CHECKING:
    from gbc_segmentation.scene import CameraPose


@dataclass
class ViewObject:
    object_id: str
    points: np.ndarray  # (n, 3) the object's seen points, optical frame
    normals: np.ndarray  # (n, 3) their unit normals, towards the camera
    indices: np.ndarray  # its rows of the view's points, flattened (pixels of an organized cloud)
    status: Status
    mesh: ObjectMesh | None = None  # meshed from the seen side
    result: PipelineResult | None = None
    seconds: float = 0.0  # meshing and the pipeline, this object


@dataclass
class ViewResult:
    view_id: str
    status: Status  # the split's: a failure here means no object was answered
    plane: np.ndarray | None = None
    objects: list[ViewObject] = field(default_factory=list)
    split_seconds: float = 0.0
    found: int = 0  # objects the split found (the answered ones are `objects`)


def run_view_pipeline(points: np.ndarray, view_id: str, config: PipelineConfig | None = None,
                      until: str = "grasp", cancel: Deadline | None = None,
                      on_object: Callable[[str, ViewResult], None] | None = None,
                      camera_pose: CameraPose | None = None) -> ViewResult:
    """Split the view (N, 3) or (H, W, 3), optical frame, NaN for no reading) and run every
    object through the pipeline up to `until`. Never raises for bad input.

    `camera_pose` (rotation, translation): the points are in another frame, in which the
    camera's optical frame has this pose. The split runs in the optical frame; each object
    (its mesh, with the camera as its viewpoint, its points and normals) and the table's
    plane are then placed in the points' frame, and every result is in it.

    `cancel` (an action goal's): once cancelled, the view stops at its next check (between
    the split, the meshing and the objects, and inside each object's stages); the view's
    status is then CANCELED and the objects not reached are left out. `on_object(stage,
    view)` is called as the split starts ("scene"), as the meshing starts ("cloud_to_mesh")
    and after each object (its ViewObject last in `view.objects`, stage "object")."""
    from gbc_segmentation.scene import mesh_seen_sides, split_scene

    config = config or PipelineConfig()
    cancel = cancel or Deadline.never()
    started = time.perf_counter()
    view = ViewResult(view_id, Status())
    notify = on_object or (lambda _stage, _view: None)
    try:
        notify("scene", view)
        cancel.check("scene")
        split = split_scene(points, view_id, config.seeded(config.scene), camera_pose)
        view.plane, view.split_seconds = split.view_plane(), time.perf_counter() - started
        view.found = len(split.objects)
        notify("cloud_to_mesh", view)
        cancel.check("cloud_to_mesh")
        for meshed in mesh_seen_sides(split, config.seeded(config.cloud), config.scene):
            cancel.check("view")
            view.objects.append(_run_object(meshed, config, until, cancel))
            cancel.check(view.objects[-1].status.stage or "view")
            notify("object", view)
    except GbcError as error:
        stage = error.stage or "scene"
        view.status = Status.failure(error, stage=stage)
        if view.split_seconds == 0.0:
            view.split_seconds = time.perf_counter() - started
    return view


def _run_object(meshed, config: PipelineConfig, until: str, cancel: Deadline | None = None) -> ViewObject:
    found = meshed.found
    item = ViewObject(found.object_id, found.points, found.normals, found.indices, Status(),
                      seconds=meshed.seconds)
    if meshed.mesh is None:
        item.status = Status.failure(meshed.error, {"cloud_to_mesh": meshed.seconds}, stage="cloud_to_mesh")
        return item
    item.mesh = meshed.mesh
    item.result = run_pipeline(meshed.mesh, config, until=until, deadline=cancel)
    item.result.status.timings = {"cloud_to_mesh": meshed.seconds, **item.result.status.timings}
    item.status = item.result.status
    item.seconds += item.result.status.timings.get("total", 0.0)
    return item
