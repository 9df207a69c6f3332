"""Minima detection, plateau erosion and region merging on the faces' dual graph.

- Minima: connected sets of non-boundary faces (neither hyperbolic nor concave) big enough
  to matter each get a label.
- Plateau erosion: every other face joins the minimum it is closest to, in a metric where
  walking costs distance plus a penalty per degree of concave turning (one multi-source
  Dijkstra). The penalty sums dihedral angles, so a sharp union crease and a rounded scan
  crease cost alike and erosion fronts meet at the crease.
- Region merging: regions whose shared boundary is not concave, regions below a size
  criterion, and pairs whose union is about as convex as its parts fold together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from gbc_common.deadline import Deadline, as_deadline
from gbc_common.geometry import bounding_diagonal, convex_hull, hull_planes
from gbc_segmentation.params import SegmentationParams

STAGE = "segmentation"  # the stage a TIMEOUT of segmentation names
CHECK_EVERY = 64  # per-pair loops check the deadline this often


@dataclass
class DualGraph:
    """Face adjacency with the geometry erosion and merging need."""

    pairs: np.ndarray  # (E, 2) faces sharing an edge
    edge_length: np.ndarray  # (E,)
    step: np.ndarray  # (E,) distance between the two face centroids
    concave_angle: np.ndarray  # (E,) dihedral turning in radians, 0 for convex/flat edges
    face_count: int
    edge_vertices: np.ndarray  # (E, 2) the mesh edge the two faces share


def build_dual_graph(
    vertices: np.ndarray,
    faces: np.ndarray,
    pairs: np.ndarray,
    edges: np.ndarray,
    normals: np.ndarray,
) -> DualGraph:
    centres = vertices[faces].mean(axis=1)
    a, b = pairs[:, 0], pairs[:, 1]
    offset = centres[b] - centres[a]
    cosine = np.clip(np.einsum("ij,ij->i", normals[a], normals[b]), -1.0, 1.0)
    # Concave when the normals turn towards each other along the step between faces.
    concave = np.einsum("ij,ij->i", offset, normals[a] - normals[b]) > 0.0
    return DualGraph(
        pairs=pairs,
        edge_length=np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1),
        step=np.linalg.norm(offset, axis=1),
        concave_angle=np.where(concave, np.arccos(cosine), 0.0),
        face_count=faces.shape[0],
        edge_vertices=np.asarray(edges),
    )


def _symmetric(graph: DualGraph, values: np.ndarray, mask: np.ndarray | None = None):
    a, b = graph.pairs[:, 0], graph.pairs[:, 1]
    if mask is not None:
        a, b, values = a[mask], b[mask], values[mask]
    n = graph.face_count
    return coo_matrix(
        (np.concatenate([values, values]), (np.concatenate([a, b]), np.concatenate([b, a]))),
        shape=(n, n),
    ).tocsr()


def find_minima(
    graph: DualGraph,
    boundary: np.ndarray,
    areas: np.ndarray,
    face_component: np.ndarray,
    min_seed_fraction: float,
    crease_angle: float,
) -> np.ndarray:
    """Seed label per face (-1 for boundary faces and for too-small regions).

    Sharp concave creases (dihedral turning >= crease_angle degrees) also separate minima:
    on boolean unions they are exactly where parts meet.
    """
    # Both faces of a crease edge are boundary too, so that one shallow edge in a crease
    # loop does not join the parts on either side.
    crease = graph.concave_angle >= math.radians(crease_angle)
    boundary = boundary.copy()
    boundary[graph.pairs[crease].reshape(-1)] = True
    inner = ~boundary[graph.pairs[:, 0]] & ~boundary[graph.pairs[:, 1]]
    _, region = connected_components(
        _symmetric(graph, np.ones(graph.pairs.shape[0]), inner), directed=False
    )
    region = np.where(boundary, -1, region)
    component_area = np.bincount(face_component, areas)
    valid = region >= 0
    region_area = np.bincount(region[valid], areas[valid])
    # Each region lies in one component: read it from any of its faces.
    region_component = np.zeros(region_area.shape[0], dtype=np.int64)
    region_component[region[valid]] = face_component[valid]
    big = region_area >= min_seed_fraction * component_area[region_component]
    seeds = np.where(valid, region, -1)
    seeds[valid & ~big[np.maximum(region, 0)]] = -1
    _, relabelled = np.unique(seeds, return_inverse=True)
    relabelled = relabelled.reshape(-1) - (1 if (seeds < 0).any() else 0)
    return np.where(seeds < 0, -1, relabelled)


def erode_plateaus(
    graph: DualGraph,
    seeds: np.ndarray,
    face_component: np.ndarray,
    radius: float,
    crease_penalty: float,
) -> np.ndarray:
    """Every face gets the label of its nearest seed; seedless components get new labels."""
    cost = graph.step + crease_penalty * radius * graph.concave_angle / (0.5 * math.pi)
    cost = np.maximum(cost, 1e-12 * max(radius, 1e-300))  # csgraph drops zero weights
    labels = np.full(graph.face_count, -1, dtype=np.int64)
    seed_faces = np.flatnonzero(seeds >= 0)
    if seed_faces.size:
        _, _, sources = dijkstra(
            _symmetric(graph, cost),
            directed=False,
            indices=seed_faces,
            min_only=True,
            return_predecessors=True,
        )
        reached = sources >= 0
        labels[reached] = seeds[sources[reached]]
    next_label = int(labels.max()) + 1
    orphans = labels < 0
    if orphans.any():
        _, component_label = np.unique(face_component[orphans], return_inverse=True)
        labels[orphans] = next_label + component_label.reshape(-1)
    return labels


@dataclass
class RegionPairs:
    """Statistics of every pair of adjacent regions (keys[k] = (low, high) labels)."""

    keys: np.ndarray  # (K, 2)
    length: np.ndarray  # (K,) shared boundary length
    protrusion: np.ndarray  # (K,) how far the two sides stand apart across the cut


def _cuts(graph: DualGraph, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cuts between adjacent regions: (keys (K, 2) as (low, high) labels, the dual
    edges that cross a cut, and for each of those the index of its key)."""
    a, b = graph.pairs[:, 0], graph.pairs[:, 1]
    across = np.flatnonzero(labels[a] != labels[b])
    la, lb = labels[a[across]], labels[b[across]]
    # One integer per (low, high) pair sorts as the pairs do (a 1-D unique is much faster
    # than a row-wise one); labels are never negative (regions are bincount indices).
    span = np.int64(labels.max()) + 1 if labels.size else np.int64(1)
    low, high = np.minimum(la, lb).astype(np.int64), np.maximum(la, lb).astype(np.int64)
    codes, inverse = np.unique(low * span + high, return_inverse=True)
    keys = np.stack([codes // span, codes % span], axis=1).astype(labels.dtype, copy=False)
    return keys, across, inverse.reshape(-1)


def region_pairs(
    graph: DualGraph,
    labels: np.ndarray,
    areas: np.ndarray,
    centres: np.ndarray,
    deadline: Deadline | None = None,
    protrusions: dict[tuple[int, int], float] | None = None,
) -> RegionPairs:
    """Statistics of every adjacent pair. `protrusions`, when given, caches each pair's
    protrusion across merge rounds: it only changes when one of the two regions does, so
    the caller drops the entries of the regions it merges (`merge_into`)."""
    deadline = as_deadline(deadline)
    a, b = graph.pairs[:, 0], graph.pairs[:, 1]
    keys, across, inverse = _cuts(graph, labels)
    pair_count = keys.shape[0]
    edge_length = graph.edge_length[across]
    length = np.bincount(inverse, edge_length, pair_count)
    edge_vertices = graph.edge_vertices[across]
    midpoints = 0.5 * (centres[a[across]] + centres[b[across]])
    label_count = int(labels.max()) + 1
    region_area = np.bincount(labels, areas, label_count)
    centroids = np.stack(
        [np.bincount(labels, areas * centres[:, axis], label_count) for axis in range(3)], axis=1
    ) / np.maximum(region_area, 1e-300)[:, None]
    cached = [(int(low), int(high)) for low, high in keys]
    todo = np.array([protrusions is None or key not in protrusions for key in cached], bool)
    protrusion = np.empty(pair_count)
    if protrusions is not None:
        protrusion[~todo] = [protrusions[key] for key, new in zip(cached, todo, strict=True) if not new]
    if todo.any():
        deadline.check(STAGE)
        on_todo = todo[inverse]
        loops = _loop_counts(edge_vertices[on_todo], edge_length[on_todo], inverse[on_todo],
                             pair_count)
        rows = np.flatnonzero(todo)
        renumber = np.full(pair_count, -1)
        renumber[rows] = np.arange(rows.size)
        separation = _protrusions(centroids[keys[rows]], midpoints[on_todo], edge_length[on_todo],
                                  renumber[inverse[on_todo]])
        protrusion[rows] = np.where(loops[rows] > 1, math.inf, separation)
        if protrusions is not None:
            protrusions.update((cached[k], float(protrusion[k])) for k in rows)
    return RegionPairs(keys, length, protrusion)


def without_regions(cache: dict, *regions: int) -> dict:
    """`cache` (keyed by tuples of region labels) less the entries naming any of `regions`."""
    return {key: value for key, value in cache.items() if not any(r in key for r in regions)}


def merge_into(labels: np.ndarray, keep: int, drop: int, cache: dict) -> dict:
    """Relabel region `drop` as `keep` (in place); `cache` without the entries of either."""
    labels[labels == drop] = keep
    return without_regions(cache, keep, drop)


def _loop_counts(
    edge_vertices: np.ndarray, edge_length: np.ndarray, cut: np.ndarray, cut_count: int,
    min_share: float = 0.2,
) -> np.ndarray:
    """Per cut (0..cut_count-1): the separate loops it is made of, counting those with
    >= `min_share` of its length; `cut` names each edge's cut. One connected-components
    pass over every cut's edges (a vertex of two cuts is two graph nodes).

    A part attached at two or more places (a mug's or a bucket's handle) meets its
    neighbour along several loops; a cavity floor, which the protrusion test guards
    against, meets its walls along one.
    """
    counts = np.zeros(cut_count, dtype=np.int64)
    if edge_length.size == 0:
        return counts
    span = int(edge_vertices.max()) + 1
    node = cut[:, None].astype(np.int64) * span + edge_vertices
    _, flat = np.unique(node.reshape(-1), return_inverse=True)
    ends = flat.reshape(-1, 2)
    n = int(flat.max()) + 1
    adjacency = coo_matrix((np.ones(ends.shape[0]), (ends[:, 0], ends[:, 1])), shape=(n, n))
    loop_count, vertex_loop = connected_components(adjacency, directed=False)
    loop = vertex_loop[ends[:, 0]]
    loop_length = np.bincount(loop, edge_length, loop_count)
    loop_cut = np.zeros(loop_count, dtype=np.int64)
    loop_cut[loop] = cut
    cut_length = np.bincount(cut, edge_length, cut_count)
    big = loop_length >= min_share * cut_length[loop_cut]
    return np.bincount(loop_cut[big], minlength=cut_count)


def _protrusions(centroids: np.ndarray, midpoint: np.ndarray, weight: np.ndarray,
                 cut: np.ndarray) -> np.ndarray:
    """Separation of two regions across the plane of their cut, over the cut's size, for
    every cut at once (`cut` numbers each edge's cut, 0..C-1; `centroids` (C, 2, 3)).

    The plane is fitted (length-weighted PCA) to the cut's edges (`midpoint`: the middle
    of each crossing dual edge, `weight` its mesh edge's length). Two parts that meet at a
    junction lie on opposite sides of it; a cavity floor lies in it (the floor inside a
    cup), so its mean offset is about zero. A region's area-weighted mean offset from the
    plane is that of its area centroid (`centroids`, one row per region). Returns
    min(|offset|) / cut radius, or 0 when both regions lie on the same side.
    """
    count = centroids.shape[0]
    total = np.bincount(cut, weight, count)
    centre = np.stack([np.bincount(cut, weight * midpoint[:, i], count) for i in range(3)], axis=1)
    centre /= total[:, None]
    spread = midpoint - centre[cut]
    covariance = np.empty((count, 3, 3))
    for i in range(3):
        for j in range(i, 3):
            covariance[:, i, j] = covariance[:, j, i] = np.bincount(
                cut, weight * spread[:, i] * spread[:, j], count)
    eigenvalues, eigenvectors = np.linalg.eigh(covariance / total[:, None, None])
    cut_radius = np.sqrt(np.maximum(eigenvalues[:, 1] + eigenvalues[:, 2], 1e-300))
    # A flat cut (round a knife's blade) is nearly a line, so its plane's normal is either of
    # the two smallest axes: take the one that separates the regions better.
    offsets = np.einsum("crj,cja->cra", centroids - centre[:, None, :], eigenvectors[:, :, :2])
    opposite = offsets[:, 0] * offsets[:, 1] < 0.0
    separation = np.abs(offsets).min(axis=1) / cut_radius[:, None]
    return np.where(opposite, separation, 0.0).max(axis=1)


LINING_SHARE = 0.95  # of a region's area inside its neighbour's hull: it lines a cavity
LINING_MARGIN = 0.01  # of the bounding-box diagonal: how far inside the hull counts as inside
LINING_POINTS = 1500  # faces per region the lining test looks at
CONVEXITY_POINTS = 400  # faces per union the convexity test looks at
# A face of a plate is on its rim (its outline seen along the normal) when its normal
# turns at least 45 degrees away from the plate's.
RIM_COSINE = math.cos(math.radians(45.0))


def _spread_subset(faces: np.ndarray, count: int) -> np.ndarray:
    """An even subset of about `count` of `faces`: keeps hulls and tests small on big meshes."""
    return faces[:: max(1, faces.size // count)]


def hull_depth(points: np.ndarray) -> float:
    """How deep the deepest of `points` lies inside their convex hull (0 when flat or
    fewer than four; points may be 2-D, then the hull is a polygon). The hull's own
    vertices lie on it (depth 0), so only the others are measured against its facets:
    on a nearly convex region that is few of them."""
    hull = convex_hull(points)
    if hull is None:
        return 0.0
    inside = np.ones(points.shape[0], dtype=bool)
    inside[hull.vertices] = False
    if not inside.any():
        return 0.0
    planes = hull.equations
    depth = -(points[inside] @ planes[:, :-1].T + planes[:, -1]).max(axis=1)
    return float(max(depth.max(), 0.0))


def flat_plane(points: np.ndarray, flat_ratio: float) -> np.ndarray | None:
    """Principal axes (3, 3), rows: the two in-plane ones, then the normal, when the
    points' thinnest principal spread is below `flat_ratio` times the middle one (a plate:
    pliers, a spatula); else None."""
    if flat_ratio <= 0.0 or points.shape[0] < 4:
        return None
    _, spreads, axes = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    return axes if spreads[2] < flat_ratio * spreads[1] else None


def _lining_pair(
    labels: np.ndarray, areas: np.ndarray, centres: np.ndarray, keys: np.ndarray,
    deadline: Deadline | None = None,
) -> tuple[int, int] | None:
    """(host, lining) for the first adjacent pair where one region lies inside the convex
    hull of the other (the inside of a bowl or cup, cut off at a concave kink)."""
    deadline = as_deadline(deadline)
    margin = LINING_MARGIN * bounding_diagonal(centres)
    hulls: dict[int, np.ndarray | None] = {}

    def subset(label: int) -> np.ndarray:
        return _spread_subset(np.flatnonzero(labels == label), LINING_POINTS)

    def planes(label: int) -> np.ndarray | None:
        if label not in hulls:
            hulls[label] = hull_planes(centres[subset(label)])
        return hulls[label]

    # Bounding boxes of all regions in one sorted pass.
    order = np.argsort(labels, kind="stable")
    region_ids, starts = np.unique(labels[order], return_index=True)
    box_low = np.minimum.reduceat(centres[order], starts, axis=0)
    box_high = np.maximum.reduceat(centres[order], starts, axis=0)
    row = {int(k): i for i, k in enumerate(region_ids)}
    ordered = [(int(x), int(y)) for x, y in keys] + [(int(y), int(x)) for x, y in keys]
    for index, (host, lining) in enumerate(ordered):
        if index % CHECK_EVERY == CHECK_EVERY - 1:
            deadline.check(STAGE)
        h, g = row[host], row[lining]
        if (box_low[g] < box_low[h] - margin).any() or (box_high[g] > box_high[h] + margin).any():
            continue  # sticks out of the host's box, so out of its hull (cheap test first)
        equations = planes(host)
        if equations is None:
            continue
        inside = subset(lining)
        depth = centres[inside] @ equations[:, :3].T + equations[:, 3]
        share = areas[inside][depth.max(axis=1) < -margin].sum() / areas[inside].sum()
        if share >= LINING_SHARE:
            return host, lining
    return None


def merge_convex_unions(
    graph: DualGraph,
    labels: np.ndarray,
    centres: np.ndarray,
    normals: np.ndarray,
    crease: np.ndarray,
    params: SegmentationParams,
    deadline: Deadline | None = None,
) -> np.ndarray:
    """Fold together adjacent regions whose union is about as convex as its parts.

    Scan noise leaves bumps whose small concavities split one part into several; two parts
    that meet at a real junction (a handle on a body) make a union whose convex hull
    spans empty space, so some of their surface lies deep inside it. A pair merges when
    the union reaches at most `convex_merge_depth` (of the object's diagonal) deeper
    inside its hull than the deeper of the two alone, unless `sharp_cut_share` of the
    cut runs along sharp creases: a sharp junction (a shallow ladle's bowl on its
    handle) is a part boundary even where the union is nearly convex. Shallowest union
    first. Checks `deadline` every round and every CHECK_EVERY hulls.

    A flat union (thinnest spread below `flat_union_ratio` of the middle one: pliers, a
    spatula) is judged by its outline in its own plane, where its notches are: the faces
    of its rim (normals RIM_COSINE away from the plate's) projected on the plane. In 3-D
    nothing of a plate lies deeper inside its hull than its thickness.
    """
    if params.convex_merge_depth <= 0.0:
        return labels
    deadline = as_deadline(deadline)
    labels = labels.copy()
    limit = params.convex_merge_depth * bounding_diagonal(centres)
    depths: dict[tuple[int, ...], float] = {}
    planes: dict[tuple[int, int], np.ndarray | None] = {}  # a flat union's axes, None if not flat

    def depth(regions: tuple[int, ...], union: tuple[int, int] | None = None) -> float:
        """Hull depth of `regions`; in the plane of `union` when that union is flat."""
        plane = planes.get(union) if union is not None else None
        key = regions if plane is None else (*regions, -1, *union)
        if key not in depths:
            if len(depths) % CHECK_EVERY == CHECK_EVERY - 1:
                deadline.check(STAGE)
            faces = np.flatnonzero(np.isin(labels, regions))
            if plane is None:
                points = centres[_spread_subset(faces, CONVEXITY_POINTS)]
            else:
                rim = faces[np.abs(normals[faces] @ plane[2]) < RIM_COSINE]
                points = centres[_spread_subset(rim, CONVEXITY_POINTS)] @ plane[:2].T
            depths[key] = hull_depth(points) if points.shape[0] >= 3 else 0.0
        return depths[key]

    def union_gain(low: int, high: int) -> float:
        """How much deeper the union reaches inside its hull than its deeper part."""
        union = (low, high)
        if union not in planes:
            faces = _spread_subset(np.flatnonzero(np.isin(labels, union)), CONVEXITY_POINTS)
            planes[union] = flat_plane(centres[faces], params.flat_union_ratio)
        return depth(union, union) - max(depth((low,), union), depth((high,), union))

    while True:
        deadline.check(STAGE)
        keys, across, inverse = _cuts(graph, labels)
        if keys.shape[0] == 0:
            break
        edge_length = graph.edge_length[across]
        sharp_share = np.bincount(inverse, edge_length * crease[across], keys.shape[0]) / (
            np.maximum(np.bincount(inverse, edge_length, keys.shape[0]), 1e-300)
        )
        gain = np.array(
            [
                math.inf
                if share >= params.sharp_cut_share
                else union_gain(int(low), int(high))
                for (low, high), share in zip(keys, sharp_share, strict=True)
            ]
        )
        best = int(np.argmin(gain))
        if gain[best] > limit:
            break
        keep, drop = (int(k) for k in keys[best])
        depths = merge_into(labels, keep, drop, depths)
        planes = without_regions(planes, keep, drop)
    return labels


def merge_regions(
    graph: DualGraph,
    labels: np.ndarray,
    areas: np.ndarray,
    centres: np.ndarray,
    normals: np.ndarray,
    face_component: np.ndarray,
    params: SegmentationParams,
    deadline: Deadline | None = None,
) -> np.ndarray:
    """Fold regions into neighbours until every cut is a real part boundary.

    Two regions merge when they do not lie on opposite sides of their cut (a cavity floor,
    such as the bottom inside a cup, lies in the plane of its cut); then regions below the
    size criterion join the neighbour with the longest shared boundary; last, pairs whose
    union is about as convex as its parts fold together (merge_convex_unions). Raises
    GbcError(TIMEOUT) once `deadline` has passed (checked every merge round, and every
    CHECK_EVERY pairs of the lining test and hulls of the convex unions).
    """
    deadline = as_deadline(deadline)
    labels = labels.copy()
    component_area = np.bincount(face_component, areas)
    crease = graph.concave_angle >= math.radians(params.crease_angle)
    protrusions: dict[tuple[int, int], float] = {}
    while True:
        deadline.check(STAGE)
        stats = region_pairs(graph, labels, areas, centres, deadline, protrusions)
        if stats.keys.shape[0] == 0:
            break
        weakness = params.min_protrusion - stats.protrusion
        worst = int(np.argmax(weakness))
        if weakness[worst] > 0:
            protrusions = merge_into(labels, *(int(k) for k in stats.keys[worst]), protrusions)
            continue
        lining = _lining_pair(labels, areas, centres, stats.keys, deadline)
        if lining is not None:
            protrusions = merge_into(labels, *lining, protrusions)
            continue
        label_count = int(labels.max()) + 1
        region_area = np.bincount(labels, areas, label_count)
        region_component_area = np.zeros(label_count)
        region_component_area[labels] = component_area[face_component]
        fraction = region_area / np.maximum(region_component_area, 1e-300)
        touching = np.unique(stats.keys.reshape(-1))
        small = touching[fraction[touching] < params.min_part_fraction]
        if small.size == 0:
            break
        drop = int(small[np.argmin(region_area[small])])
        involved = np.flatnonzero((stats.keys[:, 0] == drop) | (stats.keys[:, 1] == drop))
        best = involved[np.argmax(stats.length[involved])]
        keep = stats.keys[best, 0] if stats.keys[best, 1] == drop else stats.keys[best, 1]
        protrusions = merge_into(labels, int(keep), drop, protrusions)
    return merge_convex_unions(graph, labels, centres, normals, crease, params, deadline)


def order_labels(labels: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """Relabel 0..P-1 by decreasing area, ties by smallest face index."""
    unique, first_face, inverse = np.unique(labels, return_index=True, return_inverse=True)
    region_area = np.bincount(inverse.reshape(-1), areas, unique.shape[0])
    order = np.lexsort((first_face, -region_area))
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    return rank[inverse.reshape(-1)]
