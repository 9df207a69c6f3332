"""One depth view through the pipeline: the scene split into objects, each meshed and grasped.

The view's points are in the camera's optical frame and every result stays in it (the
input's frame). Each object the split finds (`gbc_segmentation.scene`) is answered on its
own, under the id `<view id>/object_<k>`: meshed from the side the camera saw
(`cloud_to_mesh`, normals towards the camera), then segmented, fitted, its handle chosen
and grasped by `run_pipeline`. A view that cannot be split gets one failed answer for the
view; a view with no object on its table gets none (its summary says so).

Grasps go on seen surface where they can: only when the seen side gives no grasp (the
grasp stage fails) is the object grasped again with its hidden side completed by its
parts' superquadrics (`gbc_superquadric.completion`, `config.completion`), planned with
the friction coefficient times `completion.friction_share` (the margin for surface
nobody saw); each contact then says whether it is on seen surface (`Contact.seen`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gbc_common.deadline import Deadline
from gbc_common.errors import GbcError
from gbc_common.model import ObjectMesh, Status
from gbc_tools.pipeline import PipelineConfig, PipelineResult, run_pipeline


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
    seen_faces: int | None = None  # with a completed hidden side: faces below this are the seen mesh's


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
                      on_object: Callable[[str, ViewResult], None] | None = None) -> ViewResult:
    """Split the view (N, 3) or (H, W, 3), optical frame, NaN for no reading) and run every
    object through the pipeline up to `until`. Never raises for bad input.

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
        split = split_scene(points, view_id, config.seeded(config.scene))
        view.plane, view.split_seconds = split.plane, time.perf_counter() - started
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
    if until == "grasp" and config.completion.complete_hidden_side:
        item.result, item.seen_faces = _grasp_seen_or_completed(meshed.mesh, config, cancel)
    else:
        item.result = run_pipeline(meshed.mesh, config, until=until, deadline=cancel)
    item.result.status.timings = {"cloud_to_mesh": meshed.seconds, **item.result.status.timings}
    item.status = item.result.status
    item.seconds += item.result.status.timings.get("total", 0.0)
    return item


def _grasp_seen_or_completed(mesh: ObjectMesh, config: PipelineConfig, cancel: Deadline | None = None,
                             ) -> tuple[PipelineResult, int | None]:
    """The pipeline on the seen mesh; when its grasp stage finds nothing, the grasp again
    on the object completed on its hidden side. Returns the result and, when the grasps are
    the completed object's, its count of seen faces."""
    from gbc_superquadric.completion import complete_hidden_side

    handled = run_pipeline(mesh, config, until="handle", deadline=cancel)
    if not handled.status.success:
        return handled, None
    seen = run_pipeline(mesh, config, "grasp", handled=handled.segmented, deadline=cancel)
    if cancel is not None and cancel.cancelled:
        return seen, None
    seen.status.timings = _summed(handled.status.timings, seen.status.timings)
    if seen.status.success or seen.status.stage != "grasp":
        return seen, None
    started = time.perf_counter()
    settings = config.completion
    try:
        completed = complete_hidden_side(handled.segmented, mesh.viewpoint, settings.free_space_margin,
                                         settings.resolution, settings.max_free_share)
    except GbcError as error:
        seen.status.message += f"; hidden side not completed: {error}"
        return seen, None
    completion_seconds = time.perf_counter() - started
    refuted = (f"; the fits of parts {completed.crossing_parts} cross seen free space: not completed"
               if completed.crossing_parts else "")
    if completed.completed_faces == 0:
        seen.status.message += refuted
        return seen, None
    grasp = dataclasses.replace(
        config.grasp, friction_coefficient=config.grasp.friction_coefficient * settings.friction_share)
    retry = run_pipeline(completed.segmented.mesh, dataclasses.replace(config, grasp=grasp), "grasp",
                         handled=completed.segmented, deadline=cancel)
    before = {**seen.status.timings, "view_completion": completion_seconds,
              "total": seen.status.timings["total"] + completion_seconds}
    timings = _summed(before, retry.status.timings, "grasp_completed")
    if not retry.status.success:
        seen.status.message += (f"; with the hidden side completed ({completed.completed_faces} faces) "
                                f"{retry.status.code.name}: {retry.status.message}{refuted}")
        seen.status.timings = timings
        return seen, None
    for found in retry.grasps:
        for contact in found.contacts:
            contact.seen = completed.seen(contact.face)
    retry.status.timings = timings
    note = (f"grasped with the hidden side completed by the parts' superquadrics "
            f"({completed.completed_faces} faces; friction x {settings.friction_share}){refuted}")
    retry.status.message = "; ".join(m for m in (retry.status.message, note) if m)
    return retry, completed.seen_faces


def _summed(earlier: dict[str, float], later: dict[str, float],
            rename: str | None = None) -> dict[str, float]:
    """Timings of two runs in a row: `later`'s stages added (its grasp as `rename`), totals summed."""
    timings = dict(earlier)
    for name, seconds in later.items():
        if name != "total":
            timings[rename if rename and name == "grasp" else name] = seconds
    timings["total"] = earlier["total"] + later["total"]
    return timings
