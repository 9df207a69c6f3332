"""One depth view through the pipeline: the scene split into objects, each meshed and grasped.

The view's points are in the camera's optical frame and every result stays in it (the
input's frame). Each object the split finds (`gbc_segmentation.scene`) is answered on its
own, under the id `<view id>/object_<k>`: meshed from the side the camera saw
(`cloud_to_mesh`, normals towards the camera), then segmented, fitted, its handle chosen
and grasped by `run_pipeline`. A view that cannot be split gets one failed answer for the
view; a view with no object on its table gets none (its summary says so).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import ObjectMesh, Status
from gbc_tools.pipeline import PipelineConfig, PipelineResult, mesh_from_cloud, run_pipeline


@dataclass
class ViewObject:
    object_id: str
    points: np.ndarray  # (n, 3) the object's seen points, optical frame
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


def run_view_pipeline(points: np.ndarray, view_id: str, config: PipelineConfig | None = None,
                      scene_params=None, until: str = "grasp") -> ViewResult:
    """Split the view (N, 3) or (H, W, 3), optical frame, NaN for no reading) and run every
    object through the pipeline up to `until`. Never raises for bad input."""
    from gbc_segmentation.params import SceneParams
    from gbc_segmentation.scene import split_scene

    config = config or PipelineConfig()
    scene_params = scene_params or SceneParams(seed=config.seed)
    started = time.perf_counter()
    try:
        split = split_scene(points, view_id, scene_params)
    except GbcError as error:
        return ViewResult(view_id, Status.failure(error, stage="scene"),
                          split_seconds=time.perf_counter() - started)
    view = ViewResult(view_id, Status(), split.plane, split_seconds=time.perf_counter() - started)
    for found in split.objects:
        view.objects.append(_run_object(found, config, until))
    return view


def _run_object(found, config: PipelineConfig, until: str) -> ViewObject:
    started = time.perf_counter()
    item = ViewObject(found.object_id, found.points, found.indices, Status())
    timings: dict[str, float] = {}
    # A seen side is open by nature: its boundary is the silhouette, not a hole in a wall
    # too thin for the noise, so cloud_to_mesh's offset reconstruction has nothing to close.
    seen_side = dataclasses.replace(config, cloud=dataclasses.replace(config.cloud, outward_offset=0.0))
    try:
        mesh = mesh_from_cloud(found.points, found.normals, seen_side, timings)
    except GbcError as error:
        item.status = Status.failure(error, stage="cloud_to_mesh")
        item.seconds = time.perf_counter() - started
        return item
    except Exception as error:  # a bug in one object must not lose the view's others
        item.status = Status.failure(GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}"),
                                     stage="cloud_to_mesh")
        item.seconds = time.perf_counter() - started
        return item
    mesh.object_id = found.object_id
    item.mesh = mesh
    item.result = run_pipeline(mesh, config, until=until)
    item.result.status.timings = {**timings, **item.result.status.timings}
    item.status = item.result.status
    item.seconds = time.perf_counter() - started
    return item
