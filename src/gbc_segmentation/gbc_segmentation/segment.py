"""`segment`: the section 4.1 pipeline from an object mesh to labelled parts."""

from __future__ import annotations

import numpy as np

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_areas, face_normals
from gbc_common.model import ObjectMesh, Part, SegmentedObject
from gbc_segmentation.cleanup import clean_mesh
from gbc_segmentation.features import surface_features
from gbc_segmentation.params import SegmentationParams
from gbc_segmentation.regions import (
    STAGE,
    build_dual_graph,
    erode_plateaus,
    find_minima,
    merge_regions,
    order_labels,
)

DEFAULT_PARAMS = SegmentationParams()


def check_size(mesh: ObjectMesh, params: SegmentationParams) -> None:
    """GbcError(INVALID_INPUT) for a mesh above the size limits, before any work."""
    for count, limit, what in ((mesh.vertex_count, params.max_vertices, "vertices"),
                               (mesh.face_count, params.max_faces, "faces")):
        if count > limit:
            raise GbcError(ErrorCode.INVALID_INPUT, f"mesh has {count} {what}, more than "
                           f"segmentation.max_{what} = {limit}: decimate it, or raise the limit")


def segment(
    mesh: ObjectMesh, params: SegmentationParams = DEFAULT_PARAMS, deadline: Deadline | None = None
) -> SegmentedObject:
    """Split `mesh` into parts at deep concavities.

    Returns a SegmentedObject whose `.mesh` is the input mesh, with one label per input face
    (input order), labels 0..P-1 by decreasing part area (ties: smallest face index), and
    `parts[k]` describing label k. Every connected component is at least one part. Raises
    GbcError for unusable input (NaN, no faces, every face degenerate, bad parameters), and
    GbcError(TIMEOUT, stage="segmentation") once `deadline` has passed (checked between
    steps and every merge round).
    """
    params.validate()
    check_size(mesh, params)
    deadline = as_deadline(deadline)
    deadline.check(STAGE)
    clean = clean_mesh(mesh)
    deadline.check(STAGE)
    clean_object = ObjectMesh(clean.vertices, clean.faces)
    areas = face_areas(clean_object)
    normals = face_normals(clean_object)
    features = surface_features(
        clean.vertices,
        clean.faces,
        params.radius_fraction,
        params.samples_per_neighbourhood,
        params.max_samples,
        params.seed,
        params.max_samples_per_vertex,
    )
    deadline.check(STAGE)
    graph = build_dual_graph(
        clean.vertices, clean.faces, clean.face_pairs, clean.pair_edges, normals
    )
    boundary = (features.curvature < -params.hyperbolic_threshold) | (
        features.concaveness > params.concave_threshold
    )
    seeds = find_minima(
        graph, boundary, areas, clean.face_component, params.min_seed_fraction, params.crease_angle
    )
    labels = erode_plateaus(
        graph, seeds, clean.face_component, features.radius, params.crease_penalty
    )
    deadline.check(STAGE)
    labels = merge_regions(
        graph,
        labels,
        areas,
        clean.vertices[clean.faces].mean(axis=1),
        normals,
        clean.face_component, params, deadline
    )
    deadline.check(STAGE)
    input_areas = face_areas(mesh)
    face_labels = order_labels(clean.labels_for_input(labels, mesh), input_areas)
    parts = describe_parts(face_labels, input_areas)
    return SegmentedObject(mesh=mesh, face_labels=face_labels, parts=parts)


def describe_parts(face_labels: np.ndarray, areas: np.ndarray) -> list[Part]:
    count = int(face_labels.max()) + 1
    face_count = np.bincount(face_labels, minlength=count)
    part_area = np.bincount(face_labels, areas, count)
    return [
        Part(label=label, face_count=int(face_count[label]), area=float(part_area[label]))
        for label in range(count)
    ]


def vertex_labels(segmented: SegmentedObject) -> np.ndarray:
    """A label per vertex: that of its incident face with the largest area (-1 if unused)."""
    mesh = segmented.mesh
    areas = np.repeat(face_areas(mesh), 3)
    corners = mesh.faces.reshape(-1)
    labels = np.repeat(segmented.face_labels, 3)
    order = np.lexsort((-areas, corners))
    result = np.full(mesh.vertex_count, -1, dtype=np.int64)
    first = np.ones(order.shape[0], dtype=bool)
    first[1:] = corners[order][1:] != corners[order][:-1]
    result[corners[order][first]] = labels[order][first]
    return result
