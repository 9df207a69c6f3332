"""The offline pipeline: segmentation -> superquadrics -> handle -> grasp (-> validation),
in one process.

The composition root of the stage libraries: the command line, the full-grasp service and
the benchmarks all run objects through `run_pipeline`, so every path gives the same result
for the same input, parameters and seed. The optional validation step (`validation.enabled`)
simulates the ranked hand grasps in MuJoCo (gbc_physics) and re-ranks them by held share;
its time budget is wall-clock, so how many grasps it reaches depends on the machine.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.deadline import Deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import outward_oriented
from gbc_common.mesh_headers import SizeLimits
from gbc_common.model import Grasp, ObjectMesh, SegmentedObject, Status

# Stage names as they appear in Status timings, JSON `timings` and the docs.
STAGES = ("segmentation", "superquadric", "handle", "grasp")
UNTIL = {"segment": 1, "fit": 2, "handle": 3, "grasp": 4}
VALIDATION = "validation"  # the optional step after "grasp": its Status stage and timings key


def _default(module: str, name: str) -> Any:
    return getattr(__import__(module, fromlist=[name]), name)()


@dataclass
class PipelineConfig:
    """Parameters of every stage, and the seed every random choice derives from."""

    segmentation: Any = field(default_factory=lambda: _default("gbc_segmentation", "SegmentationParams"))
    cloud: Any = field(default_factory=lambda: _default("gbc_segmentation", "CloudToMeshParams"))
    scene: Any = field(default_factory=lambda: _default("gbc_segmentation.params", "SceneParams"))
    fit: Any = field(default_factory=lambda: _default("gbc_superquadric", "FitParams"))
    handle: Any = field(default_factory=lambda: _default("gbc_handle", "HandleParams"))
    grasp: Any = field(default_factory=lambda: _default("gbc_grasp", "GraspParams"))
    validation: Any = field(default_factory=lambda: _default("gbc_physics.params", "ValidationParams"))
    simulation: Any = field(default_factory=lambda: _default("gbc_physics.params", "SimulationParams"))
    seed: int = 0

    def seeded(self, params: Any) -> Any:
        """`params` with its seed field (if any) set from the pipeline seed."""
        if any(f.name == "seed" for f in dataclasses.fields(params)):
            return dataclasses.replace(params, seed=self.seed)
        return params

    def size_limits(self) -> SizeLimits:
        """The segmentation's size limits, for refusing a mesh file on its header before
        it is parsed, as the segmentation would refuse the parsed mesh."""
        return SizeLimits(self.segmentation.max_vertices, self.segmentation.max_faces)

    def validate(self) -> PipelineConfig:
        for params in (self.segmentation, self.cloud, self.scene, self.fit, self.handle, self.grasp,
                       self.validation):
            params.validate()
        return self


# ROS parameter namespace (config/gbc.yaml, node parameters) -> PipelineConfig field.
NAMESPACES = {
    "segmentation": "segmentation",
    "cloud_to_mesh": "cloud",
    "view_to_meshes": "scene",
    "superquadric": "fit",
    "handle": "handle",
    "grasp": "grasp",
    "validation": "validation",
}


def stage_params_types() -> dict[str, type]:
    """ROS parameter namespace -> the StageParams class of that stage."""
    defaults = PipelineConfig()
    return {namespace: type(getattr(defaults, field)) for namespace, field in NAMESPACES.items()}


def load_config(params_file: str | Path, seed: int = 0) -> PipelineConfig:
    """The PipelineConfig a suite started with this parameter YAML uses (its `/**` section)."""
    import yaml

    document = yaml.safe_load(Path(params_file).read_text()) or {}
    sections = document.get("/**", {}).get("ros__parameters", {})
    config = PipelineConfig(seed=seed)
    for namespace, values in sections.items():
        if namespace not in NAMESPACES:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"{params_file}: unknown section {namespace!r}")
        field_name = NAMESPACES[namespace]
        setattr(config, field_name, dataclasses.replace(getattr(config, field_name), **values))
    return config.validate()


@dataclass
class PipelineResult:
    """What a run gave: `grasps` ranked best first, `grasp` = grasps[0] (None on failure)."""

    status: Status
    segmented: SegmentedObject | None = None
    grasp: Grasp | None = None
    mesh: ObjectMesh | None = None
    grasps: list[Grasp] = field(default_factory=list)
    validation: Any = None  # gbc_grasp.validation.Checked when the grasps were simulated
    bug: Exception | None = None  # the exception behind an INTERNAL_ERROR, for callers to classify

    def __post_init__(self) -> None:
        if self.grasp is not None and not self.grasps:
            self.grasps = [self.grasp]

    @property
    def timings(self) -> dict[str, float]:
        return self.status.timings


def run_pipeline(
    mesh: ObjectMesh,
    config: PipelineConfig | None = None,
    until: str = "grasp",
    time_budget: float | None = None,
    deadline: Deadline | None = None,
    on_stage: Callable[[str, PipelineResult], None] | None = None,
    handled: SegmentedObject | None = None,
) -> PipelineResult:
    """Run the stages up to `until` (segment, fit, handle, grasp) on one mesh.

    Never raises for bad input or for a bug inside a stage: failures come back as a Status
    naming the problem and the stage (`status.stage`), with the results of the stages
    that did run and their timings. A GbcError keeps its code; any other exception is
    INTERNAL_ERROR with the message "ExceptionType: message". `time_budget` (s) caps the
    whole run: one Deadline goes to every stage, each checks it between units of work and
    answers TIMEOUT naming itself once it has passed; the grasp search gets what the
    earlier stages left (at most grasp.time_budget).

    With `config.validation.enabled` (and `until` "grasp"), the ranked hand grasps are then
    simulated for `config.validation.budget` s of trials (outside `time_budget`) with
    `config.simulation` seeded from the pipeline seed, and re-ranked by held share
    (grasp_quality); the grasps the budget did not reach are dropped. Validation with hand
    "none" fails INVALID_PARAMETER (stage "validation") before any work.

    A caller's `deadline` replaces the one made from `time_budget`; cancelling it (an
    action goal's cancel) stops the run at the stage's next check, also during validation
    (between trials), with status CANCELED. `on_stage(stage, result)` is called as each
    stage starts, with the results so far (progress feedback). `handled`, the segmented
    object of an earlier run up to "handle" on this mesh, skips those stages (several
    hands on one object: segmentation, fitting and handle once).
    """
    if until not in UNTIL:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"until must be one of {sorted(UNTIL)}, got {until!r}")
    start = time.perf_counter()
    timings: dict[str, float] = {}
    result = PipelineResult(status=Status(timings=timings), mesh=mesh)
    stage = STAGES[0]  # input and parameter checks count as the stage they belong to

    def enter(name: str) -> str:
        if on_stage is not None:
            on_stage(name, result)
        return name

    try:
        deadline = deadline if deadline is not None else Deadline(time_budget)
        config = config or PipelineConfig()
        stage_params = (config.segmentation, config.fit, config.handle, config.grasp, config.cloud)
        for name, params in zip((*STAGES, "cloud_to_mesh"), stage_params, strict=True):
            stage = name  # a bad parameter fails as its stage
            params.validate()
        if UNTIL[until] >= 4:
            from gbc_grasp.params import check_hand

            stage = "grasp"  # an unknown hand fails before any work, not after segmentation
            check_hand(config.grasp.hand)
            stage = VALIDATION
            config.validation.validate()
            if config.validation.enabled:
                from gbc_grasp.validation import require_hand

                require_hand(config.grasp.hand)
        if handled is not None:  # segmented, fitted and given a handle by an earlier run
            result.mesh, result.segmented = handled.mesh, handled
        else:
            stage = enter(STAGES[0])
            mesh.validate()
            mesh, _ = outward_oriented(mesh)  # inside-out input: winding reversed, face order kept
            result.mesh = mesh
            from gbc_segmentation import segment

            result.segmented = _timed(
                timings, stage, segment, mesh, config.seeded(config.segmentation), deadline
            )
            if UNTIL[until] >= 2:
                from gbc_superquadric import fit_parts

                stage = enter("superquadric")
                result.segmented = _timed(
                    timings, stage, fit_parts, result.segmented, config.seeded(config.fit), deadline
                )
            if UNTIL[until] >= 3:
                from gbc_handle import choose_handle

                stage = enter("handle")
                result.segmented = _timed(
                    timings, stage, choose_handle, result.segmented, config.seeded(config.handle),
                    deadline,
                )
        if UNTIL[until] >= 4:
            from gbc_grasp import fallback_note
            from gbc_grasp.hand_planner import hidden_side_note, plan_grasps

            stage = enter("grasp")
            result.grasps = _timed(
                timings, stage, plan_grasps, result.segmented, config.seeded(config.grasp), deadline
            )
            result.grasp = result.grasps[0]
            notes = (fallback_note(result.segmented, result.grasp),
                     hidden_side_note(result.segmented, result.grasp, config.grasp))
            result.status.message = "; ".join(note for note in notes if note)
            if config.validation.enabled:
                from gbc_grasp.validation import validate_ranked

                stage = enter(VALIDATION)
                checked = _timed(  # a hidden side's contacts lie on the completed mesh
                    timings, stage, validate_ranked, result.segmented.completed().mesh, result.grasps,
                    config.validation.budget, config.seeded(config.simulation),
                    lambda: deadline.cancelled,
                )
                result.validation = checked
                if checked.grasps:  # a cancel before the first trial leaves the planned list
                    result.grasps = checked.grasps
                    result.grasp = result.grasps[0]
                result.status.message = "; ".join(m for m in (result.status.message, checked.note()) if m)
    except GbcError as error:
        result.status = Status.failure(error, timings, stage=stage)
    except Exception as error:  # a bug in a stage: an answer, never a raise
        bug = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
        result.status = Status.failure(bug, timings, stage=stage)
        result.bug = error
    if deadline is not None and deadline.cancelled:  # whatever the stage made of its stop
        cancelled = GbcError(ErrorCode.CANCELED, f"cancelled during {stage}")
        result.status = Status.failure(cancelled, timings, stage=stage)
    timings["total"] = time.perf_counter() - start
    result.status.timings = timings
    return result


def mesh_from_cloud(
    points: np.ndarray, normals: np.ndarray | None, config: PipelineConfig, timings: dict[str, float],
    deadline: Deadline | None = None,
) -> ObjectMesh:
    """Scanner front end: a point cloud to a mesh (timed as `cloud_to_mesh`), stopped between
    its steps once `deadline` has expired or been cancelled."""
    from gbc_segmentation import cloud_to_mesh

    return _timed(timings, "cloud_to_mesh", cloud_to_mesh, points, normals, config.seeded(config.cloud),
                  deadline)


def _timed(timings: dict[str, float], stage: str, function: Any, *args: Any) -> Any:
    start = time.perf_counter()
    try:
        return function(*args)
    finally:
        timings[stage] = time.perf_counter() - start
