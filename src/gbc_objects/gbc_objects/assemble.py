"""Union of named parts into one labelled surface, at a requested vertex count.

Labels come from manifold3d provenance: each part is made an "original" before the union,
and every output triangle run carries the original id of the part it came from
(`run_original_id` of the output mesh), so a face keeps its part's name even where the
union cut it. Refinement (`refine`, `refine_to_length`) keeps that provenance.

Vertex-count control, in order of preference:
1. rebuild the parts at another `Resolution.edge` (only `build_to_vertices`, which gets a
   builder function rather than fixed solids);
2. `refine_to_length`, which only adds vertices, for the last few per cent;
3. `refine(2)` (exactly V -> 4 V - 6 + 6 genus) for very large targets, so that the
   expensive search runs on a quarter-size mesh.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import manifold3d
import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import LabelledMesh
from gbc_common.model import ObjectMesh
from gbc_objects.parts import Manifold, Resolution

NamedParts = Sequence[tuple[str, Manifold]]
PartBuilder = Callable[[Resolution], NamedParts]

VERTEX_TOLERANCE = 0.10  # the "within 10 %"
_AIM = 0.03  # searches stop once this close, leaving margin inside the tolerance
_LARGEST_DIRECT_BUILD = 50_000  # above this, build a quarter and refine(2)
_MAX_SEARCH_STEPS = 10


def _union(named_parts: NamedParts) -> tuple[Manifold, list[str], dict[int, int]]:
    """Union the parts; returns the solid, the part names and original id -> label."""
    if not named_parts:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "an object needs at least one part")
    part_names: list[str] = []
    label_of_id: dict[int, int] = {}
    originals = []
    for name, solid in named_parts:
        if solid.is_empty() or solid.status() != manifold3d.Error.NoError:
            raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, f"part {name!r} is empty or invalid")
        if name not in part_names:
            part_names.append(name)
        original = solid.as_original()
        label_of_id[original.original_id()] = part_names.index(name)
        originals.append(original)
    whole = Manifold.batch_boolean(originals, manifold3d.OpType.Add)
    return whole, part_names, label_of_id


def _labelled(
    whole: Manifold,
    part_names: list[str],
    label_of_id: dict[int, int],
    handle_parts: Sequence[str],
    object_id: str,
) -> LabelledMesh:
    """Convert a unioned solid to a LabelledMesh, checking it is one connected piece."""
    pieces = len(whole.decompose())
    if pieces != 1:
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY,
            f"{object_id or 'object'}: parts form {pieces} separate pieces; they must overlap",
        )
    mesh = whole.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    merge_from = np.asarray(mesh.merge_from_vert, dtype=np.int64)
    if merge_from.size:  # vertices split only by properties: share them again
        target = np.arange(len(vertices))
        target[merge_from] = np.asarray(mesh.merge_to_vert, dtype=np.int64)
        faces = target[faces]
    run_index = np.asarray(mesh.run_index, dtype=np.int64) // 3
    run_ids = np.asarray(mesh.run_original_id, dtype=np.int64)
    face_part = np.full(len(faces), -1, dtype=np.int64)
    for run, original_id in enumerate(run_ids):
        if int(original_id) not in label_of_id:
            raise GbcError(ErrorCode.INTERNAL_ERROR, f"face run from unknown part {original_id}")
        face_part[run_index[run] : run_index[run + 1]] = label_of_id[int(original_id)]
    if np.any(face_part < 0):
        raise GbcError(ErrorCode.INTERNAL_ERROR, "some faces came from no part")
    used, unused_parts = set(np.unique(face_part).tolist()), []
    unused_parts = [name for label, name in enumerate(part_names) if label not in used]
    if unused_parts:
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY,
            f"{object_id or 'object'}: parts {unused_parts} lie inside others (no faces left)",
        )
    unknown = [name for name in handle_parts if name not in part_names]
    if unknown or not handle_parts:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER, f"handle parts {list(handle_parts)} not among {part_names}"
        )
    # Keep vertices only that faces use (the union drops none, but stay safe).
    used_vertices, faces = np.unique(faces, return_inverse=True)
    return LabelledMesh(
        mesh=ObjectMesh(vertices[used_vertices], faces.reshape(-1, 3), object_id=object_id),
        face_part=face_part,
        part_names=part_names,
        handle_parts=list(handle_parts),
    )


def _within(count: int, target: int, tolerance: float) -> bool:
    return abs(count - target) <= tolerance * target


def _refine_up(whole: Manifold, target: int) -> Manifold:
    """Add vertices with refine_to_length until the count is near `target` (never removes)."""
    if whole.num_vert() >= target * (1 - _AIM):
        return whole
    box = np.asarray(whole.bounding_box()).reshape(2, 3)
    high = float(np.max(box[1] - box[0]))  # no edge is longer: nothing changes
    # A uniform mesh of edge L has about 2 A / (sqrt(3) L^2) vertices: half that L gives
    # some 4 x target, a safe lower bracket.
    low = 0.5 * math.sqrt(2.0 * whole.surface_area() / (math.sqrt(3.0) * target))
    best = whole
    for _ in range(_MAX_SEARCH_STEPS + 4):
        length = math.sqrt(high * low)  # bisect log(length)
        refined = whole.refine_to_length(length)
        count = refined.num_vert()
        if abs(count - target) < abs(best.num_vert() - target):
            best = refined
        if _within(count, target, _AIM):
            break
        if count < target:
            high = length
        else:
            low = length
    return best


def _refine_twice_as_fine(whole: Manifold, times: int) -> Manifold:
    for _ in range(times):
        whole = whole.refine(2)
    return whole


def _quartering(target: int) -> tuple[int, int]:
    """(times to refine(2), vertex target of the mesh to build before refining)."""
    times = 0
    while target > _LARGEST_DIRECT_BUILD:
        target = (target + 6) // 4
        times += 1
    return times, target


def assemble(
    named_parts: NamedParts,
    handle_parts: Sequence[str],
    target_vertices: int | None = None,
    object_id: str = "",
) -> LabelledMesh:
    """Union named solids into one labelled surface.

    Parts with the same name share a label; labels follow the first appearance of each name.
    With `target_vertices`, the union is refined up to that count (within 10 %); fixed
    solids cannot be coarsened, so a union that already has more vertices than the target
    allows raises GbcError (build the parts at a coarser Resolution, or use
    `build_to_vertices`).
    """
    whole, part_names, label_of_id = _union(named_parts)
    if target_vertices is not None:
        _check_target(target_vertices)
        times, base_target = _quartering(target_vertices)
        if whole.num_vert() > base_target * (1 + VERTEX_TOLERANCE):
            raise GbcError(
                ErrorCode.INVALID_PARAMETER,
                f"{object_id or 'object'}: the parts already have {whole.num_vert()} vertices, "
                f"more than the {target_vertices} requested; build them coarser",
            )
        whole = _refine_twice_as_fine(_refine_up(whole, base_target), times)
    return _labelled(whole, part_names, label_of_id, handle_parts, object_id)


def _check_target(target_vertices: int) -> None:
    if not isinstance(target_vertices, (int, np.integer)) or target_vertices < 50:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            f"target_vertices must be an integer >= 50, got {target_vertices!r}",
        )


def build_to_vertices(
    build: PartBuilder,
    handle_parts: Sequence[str],
    target_vertices: int,
    object_id: str = "",
    first_edge: float = 0.01,
) -> LabelledMesh:
    """Build the parts at the edge length that gives `target_vertices` (within 10 %).

    Searches `Resolution.edge` (vertex counts go roughly like 1 / edge^2), lowering the
    minimum segment count when even the coarsest build has too many vertices, then tops up
    with refine_to_length and, for very large targets, refine(2).
    """
    _check_target(target_vertices)
    times, base_target = _quartering(target_vertices)
    tried: list[tuple[Manifold, list[str], dict[int, int]]] = []
    for min_segments in (8, 6, 5, 4, 3):
        edge = first_edge
        previous_count = None
        for _ in range(_MAX_SEARCH_STEPS):
            tried.append(_union(build(Resolution(edge, min_segments))))
            count = tried[-1][0].num_vert()
            if _within(count, base_target, _AIM):
                break
            if previous_count is not None and count == previous_count and count > base_target:
                break  # at the floor set by min_segments: only fewer segments help
            previous_count = count
            # Counts go like edge^-2 where the edge rules, slower at the segment floor.
            ratio = min(4.0, max(0.25, count / base_target))
            edge *= math.sqrt(ratio)
        if min(candidate[0].num_vert() for candidate in tried) <= base_target * (1 + _AIM):
            break
    close = [c for c in tried if _within(c[0].num_vert(), base_target, _AIM)]
    below = [c for c in tried if c[0].num_vert() < base_target]
    if close:
        whole, part_names, label_of_id = close[0]
    elif below:  # the nearest count below, topped up by refinement
        whole, part_names, label_of_id = max(below, key=lambda c: c[0].num_vert())
        whole = _refine_up(whole, base_target)
    elif min(c[0].num_vert() for c in tried) <= base_target * (1 + VERTEX_TOLERANCE):
        whole, part_names, label_of_id = min(tried, key=lambda c: c[0].num_vert())
    else:
        coarsest = min(c[0].num_vert() for c in tried)
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            f"{object_id or 'object'} cannot be made with as few as {target_vertices} vertices "
            f"(coarsest: {coarsest})",
        )
    whole = _refine_twice_as_fine(whole, times)
    return _labelled(whole, part_names, label_of_id, handle_parts, object_id)
