"""One object of a batch: its mesh through the pipeline once, then each hand's ranked
grasps (optionally simulated), as one table row per hand. Never raises: a failure, a bad
file or a bug is a row with its status code and message."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import os
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.memory import peak_rss_mib
from gbc_common.model import Grasp, Status
from gbc_tools.batch.manifest import BatchItem
from gbc_tools.batch.memory_cap import memory_cap, out_of_memory

# What the pipeline imports lazily, loaded before a task's memory cap (`_preload`).
PRELOADED = ("scipy.linalg", "scipy.sparse.linalg", "scipy.spatial", "trimesh", "open3d", "gbc_segmentation",
             "gbc_superquadric", "gbc_handle", "gbc_grasp.hand_planner")
RECORD_FRAME = "object"  # frame_id of the stored grasps: the mesh's own (posed) frame


@dataclass(frozen=True)
class BatchSettings:
    """What every object of a batch is planned with; its `key` is part of each row's key."""

    hands: tuple[str, ...] = ("none",)
    simulate: bool = False
    validation_budget: float = 2.0  # s of simulated trials per object and hand
    seed: int = 0
    time_budget: float = 2.0  # s of grasp search per object and hand
    fingers: int = 4  # point contacts (hand "none")

    def key(self, hand: str) -> str:
        """Hash of what a row for `hand` depends on besides the input."""
        fields = {k: v for k, v in dataclasses.asdict(self).items() if k != "hands"}
        return hashlib.sha256(json.dumps({**fields, "hand": hand}, sort_keys=True).encode()).hexdigest()[:16]


@dataclass
class ObjectInput:
    """A batch item with its file's bytes, sent to a worker once (Ray's object store)."""

    item: BatchItem
    data: bytes
    content_hash: str = field(default="")


def plan_object(work: ObjectInput, settings: BatchSettings, memory_mib: float | None = None
                ) -> list[dict[str, Any]]:
    """The rows of one object: one per hand of `settings`, in order; with `memory_mib`, its
    pipeline may allocate at most that much (`memory_cap`), else its rows say so."""
    start = time.perf_counter()
    item = work.item
    rows = []
    try:
        mesh = _load(work)  # within the segmentation's size limits, checked on the file's header
        digest = _mesh_digest(mesh)
        # Loaded before the cap (mapping a library under it can fail) and before the
        # stages' budgets start (a fresh worker's first hand search would spend them loading).
        _preload(settings)
        with memory_cap(memory_mib):
            handled = _handled(mesh, settings)
            for hand in settings.hands:
                rows.append({**_hand_row(work, settings, hand, mesh, handled), "mesh_digest": digest})
    except Exception as error:  # the file, or the stages before the grasp: every hand fails alike
        # Rows for the memory cap are built outside it, once the memory is back.
        capped = memory_mib and out_of_memory(error)
        rows = None if capped else [_failure_row(work, settings, hand, error) for hand in settings.hands]
    if rows is None:
        over = GbcError(ErrorCode.INVALID_INPUT, f"the object needs more than the task memory limit "
                        f"of {memory_mib:g} MiB", stage="batch")
        rows = [_failure_row(work, settings, hand, over) for hand in settings.hands]
    peak = peak_rss_mib()
    for row in rows:
        row.update(object_seconds=time.perf_counter() - start, worker_pid=os.getpid(),
                   worker_peak_mib=peak, path=str(item.path))
    return rows


def _preload(settings: BatchSettings) -> None:
    """Load the native libraries and the hands before the memory cap (a shared library
    mapped, or OpenBLAS starting, under the cap can fail or spin rather than raise) and
    before the stages' time budgets start."""
    from gbc_hands import NO_HAND, load_hand

    for module in PRELOADED + (("gbc_grasp.validation",) if settings.simulate else ()):
        importlib.import_module(module)
    for hand in settings.hands:
        if hand != NO_HAND:
            load_hand(hand)
    _grasp_list_cdr([], Status(), "")  # the message type support, a native library


def _load(work: ObjectInput):
    from gbc_common.geometry import placed, placement
    from gbc_common.meshio import load_mesh, scaled, unit_scale
    from gbc_tools.pipeline import PipelineConfig

    item = work.item
    # From the bytes the driver sent, so that workers on other machines need no shared disk.
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / item.path.name
        path.write_bytes(work.data)
        mesh = load_mesh(path, item.object_id, limits=PipelineConfig().size_limits())
    mesh = scaled(mesh, unit_scale(item.units))
    mesh.object_id, mesh.frame_id = item.object_id, RECORD_FRAME
    if item.pose is not None:
        pose = placement(np.array(item.pose[:3]), np.array(item.pose[3:]))
        if pose is not None:
            mesh = placed(mesh, *pose)
    return mesh.validate()


def _mesh_digest(mesh) -> str:
    """The digest the service computes of a request carrying this mesh (gbc_ros.convert)."""
    from gbc_ros import convert

    return convert.mesh_digest(convert.mesh_to_msg(mesh))


def _config(settings: BatchSettings, hand: str):
    from gbc_tools.pipeline import PipelineConfig

    config = PipelineConfig(seed=settings.seed)
    config.grasp = dataclasses.replace(config.grasp, hand=hand, time_budget=settings.time_budget,
                                       fingers=settings.fingers)
    if settings.simulate and hand != "none":
        config.validation = dataclasses.replace(config.validation, enabled=True,
                                                budget=settings.validation_budget)
    return config


def _handled(mesh, settings: BatchSettings):
    """The object segmented, fitted and given a handle once, for every hand."""
    from gbc_tools.pipeline import run_pipeline

    result = run_pipeline(mesh, _config(settings, "none"), until="handle")
    if result.bug is not None and out_of_memory(result.bug):
        raise result.bug  # the memory cap's, recorded as such by plan_object
    if not result.status.success:
        raise GbcError(result.status.code, result.status.message, stage=result.status.stage)
    return result


def _hand_row(work: ObjectInput, settings: BatchSettings, hand: str, mesh, handled) -> dict[str, Any]:
    from gbc_tools.pipeline import run_pipeline

    result = run_pipeline(mesh, _config(settings, hand), handled=handled.segmented)
    if result.bug is not None and out_of_memory(result.bug):
        raise result.bug
    timings = {**handled.status.timings, **result.status.timings}
    timings["total"] = handled.status.timings.get("total", 0.0) + result.status.timings.get("total", 0.0)
    status = result.status
    held = None
    if result.validation is not None:
        held = [t.held for t in result.validation.validation.trials]
    row = _base_row(work, settings, hand, status)
    segmented = result.segmented
    row.update(
        handle_part=int(segmented.handle_part) if segmented is not None else -1,
        part_count=len(segmented.parts) if segmented is not None else 0,
        grasps=[_grasp_cell(g, None if held is None else held[i]) for i, g in enumerate(result.grasps)]
        if status.success else [],
        best_quality=float(result.grasps[0].grasp_quality) if status.success and result.grasps else None,
        held=None if held is None or not status.success else bool(held[0]),
        grasp_list_cdr=_grasp_list_cdr(result.grasps if status.success else [], status, mesh.object_id),
        timings_json=json.dumps(timings),
    )
    return row


def _grasp_cell(grasp: Grasp, held: bool | None) -> dict[str, Any]:
    return {
        "id": grasp.id,
        "hand_name": grasp.hand_name,
        "grasp_quality": float(grasp.grasp_quality),
        "epsilon": float(grasp.epsilon),
        "position": [float(v) for v in grasp.grasp_pose.position],
        "quaternion": [float(v) for v in grasp.grasp_pose.orientation],
        "pre_grasp_joints": [float(v) for v in grasp.pre_grasp_posture.positions],
        "grasp_joints": [float(v) for v in grasp.grasp_posture.positions],
        "held": held,
    }


def _grasp_list_cdr(grasps: list[Grasp], status: Status, object_id: str) -> bytes:
    """The ranked list as a serialised gbc_interfaces/GraspList (frame RECORD_FRAME), which
    the service answers with for a known object."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Header

    from gbc_ros import convert

    return bytes(serialize_message(convert.grasp_list_to_msg(grasps, Header(frame_id=RECORD_FRAME),
                                                             status, object_id)))


def _base_row(work: ObjectInput, settings: BatchSettings, hand: str, status: Status) -> dict[str, Any]:
    return {
        "object_id": work.item.object_id,
        "content_hash": work.content_hash,
        "mesh_digest": "",
        "params_key": settings.key(hand),
        "hand": hand,
        "success": bool(status.success),
        "code": ErrorCode(status.code).name,
        "message": status.message,
        "stage": status.stage,
        "handle_part": -1,
        "part_count": 0,
        "grasps": [],
        "best_quality": None,
        "held": None,
        "grasp_list_cdr": b"",
        "timings_json": json.dumps(status.timings),
    }


def _failure_row(work: ObjectInput, settings: BatchSettings, hand: str, error: Exception) -> dict[str, Any]:
    if isinstance(error, GbcError):
        status = Status.failure(error, {}, stage=error.stage)
    else:  # a bug: recorded with where it happened, never raised into the batch
        where = traceback.extract_tb(error.__traceback__)[-1]
        bug = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error} "
                       f"({Path(where.filename).name}:{where.lineno})")
        status = Status.failure(bug, {})
    return failure_row(work.item, work.content_hash, settings, hand, status)


def failure_row(item: BatchItem, content_hash: str, settings: BatchSettings, hand: str,
                status: Status) -> dict[str, Any]:
    """The row of an object that gave no answer for `hand` (also for a lost or killed task)."""
    row = _base_row(ObjectInput(item, b"", content_hash), settings, hand, status)
    row.update(object_seconds=0.0, worker_pid=-1, worker_peak_mib=0.0, path=str(item.path))
    return row
