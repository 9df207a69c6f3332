"""Part builders: closed manifold3d solids for the pieces of everyday objects.

Every builder takes a `Resolution`, whose `edge` is the target edge length in metres, so a
whole object can be made coarser or finer with one number (see `assemble`). Solids of
revolution have their axis on z and start at z = 0 unless said otherwise; profiles are
(r, z) points. Builders make no assumption about which object they are for, so sizes,
tapering and bending are all parameters (the handle classifier's training archetypes are
built from the same functions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d
import numpy as np

from gbc_common.errors import ErrorCode, GbcError

Manifold = manifold3d.Manifold
CrossSection = manifold3d.CrossSection


@dataclass(frozen=True)
class Resolution:
    """Target edge length (m) and the fewest segments any circle or arc may get."""

    edge: float = 0.004
    min_segments: int = 8

    def segments(self, radius: float, degrees: float = 360.0) -> int:
        """Segments for an arc of `radius` spanning `degrees`, edges no longer than `edge`."""
        floor = max(3, math.ceil(self.min_segments * degrees / 360.0))
        if degrees < 360.0:
            floor = max(2, math.ceil(self.min_segments * degrees / 360.0))
        length = 2.0 * math.pi * radius * degrees / 360.0
        return max(floor, math.ceil(length / self.edge))


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"{name} must be > 0, got {value}")


def resample_polyline(points: np.ndarray, edge: float, closed: bool = False) -> np.ndarray:
    """Split every segment into equal pieces no longer than `edge` (keeps the corners)."""
    points = np.asarray(points, dtype=np.float64)
    ends = np.roll(points, -1, axis=0) if closed else points[1:]
    starts = points if closed else points[:-1]
    out = []
    for start, end in zip(starts, ends, strict=True):
        pieces = max(1, math.ceil(float(np.linalg.norm(end - start)) / edge))
        steps = np.arange(pieces)[:, None] / pieces
        out.append(start + steps * (end - start))
    if not closed:
        out.append(points[-1:])
    return np.concatenate(out)


def arc_points(
    center: Sequence[float], radius: float, start_deg: float, end_deg: float, count: int
) -> np.ndarray:
    """`count` points on a circular arc in the plane, from start to end angle inclusive."""
    angles = np.radians(np.linspace(start_deg, end_deg, count))
    return np.asarray(center) + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _polygon_ccw(points: np.ndarray) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    signed_area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return points if signed_area > 0 else points[::-1]


def revolve_profile(profile: Sequence[Sequence[float]], res: Resolution) -> Manifold:
    """Solid of revolution about z of a closed (r, z) polygon (r >= 0; r = 0 on the axis).

    Profile edges are split to `res.edge`, except edges lying on the axis.
    """
    points = np.asarray(profile, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "a profile needs at least 3 (r, z) points")
    if np.any(points[:, 0] < -1e-12):
        raise GbcError(ErrorCode.INVALID_PARAMETER, "profile radii must be >= 0")
    points[:, 0] = np.maximum(points[:, 0], 0.0)
    pieces = []
    for start, end in zip(points, np.roll(points, -1, axis=0), strict=True):
        if start[0] == 0.0 and end[0] == 0.0:
            pieces.append(start[None])  # on the axis: a single pole, never subdivided
        else:
            pieces.append(resample_polyline(np.array([start, end]), res.edge)[:-1])
    polygon = _polygon_ccw(np.concatenate(pieces))
    segments = res.segments(float(points[:, 0].max()))
    return Manifold.revolve(CrossSection([polygon.tolist()]), segments)


def cylinder(
    radius: float, length: float, res: Resolution, top_radius: float | None = None
) -> Manifold:
    """Cylinder (or tapered cylinder, or cone when top_radius = 0) on z from 0 to length."""
    top = radius if top_radius is None else top_radius
    _check_positive(radius=radius, length=length)
    if top < 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"top_radius must be >= 0, got {top}")
    profile = [(0.0, 0.0), (radius, 0.0), (top, length), (0.0, length)]
    if top == 0.0:
        profile = [(0.0, 0.0), (radius, 0.0), (0.0, length)]
    return revolve_profile(profile, res)


def capsule(radius: float, length: float, res: Resolution, top_radius: float | None = None) -> Manifold:
    """(Tapered) cylinder with hemispherical ends, z from 0 to length overall."""
    top = radius if top_radius is None else top_radius
    _check_positive(radius=radius, top_radius=top, length=length)
    if length <= radius + top:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "capsule length must exceed both end radii")
    count = max(3, res.segments(max(radius, top), 90.0) + 1)
    bottom = arc_points((0.0, radius), radius, -90.0, 0.0, count)
    upper = arc_points((0.0, length - top), top, 0.0, 90.0, count)
    return revolve_profile(np.vstack([bottom, upper]), res)


def ellipsoid(a: float, b: float, c: float, res: Resolution) -> Manifold:
    """Ellipsoid with semi-axes a (x), b (y), c (z), centred at the origin."""
    _check_positive(a=a, b=b, c=c)
    count = res.segments(max(a, b), 180.0) + 1
    angles = np.radians(np.linspace(-90.0, 90.0, count))
    profile = np.column_stack([a * np.cos(angles), c * np.sin(angles)])
    profile[[0, -1], 0] = 0.0
    return revolve_profile(profile, res).scale((1.0, b / a, 1.0))


def sphere(radius: float, res: Resolution) -> Manifold:
    """Sphere centred at the origin."""
    return ellipsoid(radius, radius, radius, res)


def box(size: Sequence[float], res: Resolution) -> Manifold:
    """Box of the given (x, y, z) size centred at the origin, edges split to res.edge."""
    _check_positive(**{f"size[{i}]": float(s) for i, s in enumerate(size)})
    return Manifold.cube(tuple(float(s) for s in size), True).refine_to_length(res.edge)


def rounded_box(size: Sequence[float], radius: float, res: Resolution) -> Manifold:
    """Box of the given size with edges and corners rounded to `radius`, centred."""
    half = np.asarray(size, dtype=np.float64) / 2.0
    _check_positive(radius=radius, **{f"size[{i}]": float(s) for i, s in enumerate(size)})
    radius = min(radius, 0.999 * float(half.min()))
    corner = Manifold.sphere(radius, max(8, res.segments(radius)))
    corner_points = np.asarray(corner.to_mesh().vert_properties)[:, :3]
    centres = (half - radius) * np.array(
        [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    )
    points = (centres[:, None, :] + corner_points[None]).reshape(-1, 3)
    return Manifold.hull_points(points).refine_to_length(res.edge)


def offset_curve(
    curve: Sequence[Sequence[float]], distance: float, res: Resolution
) -> tuple[np.ndarray, np.ndarray]:
    """The curve resampled to res.edge, and its copy moved `distance` to its left.

    Vertex normals are mitred so the offset keeps its distance at corners; the first point
    stays on the axis (r = 0) when the curve starts there.
    """
    outer = resample_polyline(np.asarray(curve, dtype=np.float64), res.edge)
    segment = np.diff(outer, axis=0)
    segment /= np.linalg.norm(segment, axis=1, keepdims=True)
    left = np.column_stack([-segment[:, 1], segment[:, 0]])
    normals = np.vstack([left[:1], left[:-1] + left[1:], left[-1:]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    before = np.vstack([left[:1], left])
    normals /= np.maximum(np.sum(normals * before, axis=1, keepdims=True), 0.3)
    inner = outer + distance * normals
    inner[:, 0] = np.maximum(inner[:, 0], 0.0)
    if outer[0, 0] == 0.0:
        inner[0, 0] = 0.0
    return outer, inner


def thick_profile(
    curve: Sequence[Sequence[float]], thickness: float, res: Resolution, round_rim: bool = True
) -> np.ndarray:
    """Closed (r, z) polygon of a wall of `thickness` on the inner side of an open curve.

    `curve` is the outside of a vessel, starting on the axis (r = 0) and ending at the rim;
    the wall grows to the left of the direction of travel (into the vessel). The rim is a
    half circle when `round_rim`, else flat.
    """
    _check_positive(thickness=thickness)
    outer, inner = offset_curve(curve, thickness, res)
    rim = np.empty((0, 2))
    if round_rim:
        end_tangent = outer[-1] - outer[-2]
        centre = (outer[-1] + inner[-1]) / 2.0
        start = math.degrees(math.atan2(*(outer[-1] - centre)[::-1]))
        count = max(3, res.segments(thickness / 2.0, 180.0) + 1)
        rim = arc_points(centre, thickness / 2.0, start, start + 180.0, count)[1:-1]
        # The half circle must bulge along the rim's tangent (out of the vessel).
        if np.dot(rim[len(rim) // 2] - centre, end_tangent) < 0:
            rim = arc_points(centre, thickness / 2.0, start, start - 180.0, count)[1:-1]
    return np.vstack([outer, rim, inner[::-1]])


def vessel_cavity(
    curve: Sequence[Sequence[float]], depth: float, res: Resolution, headroom: float = 0.05
) -> Manifold:
    """The space inside a vessel's outside `curve`, `depth` into its wall, plus headroom.

    Subtract it from a part that joins the vessel (handle, stem) so the part ends inside
    the wall instead of poking into the vessel (depth < wall thickness).
    """
    _, inner = offset_curve(curve, depth, res)
    top = inner[-1, 1] + headroom
    polygon = np.vstack([inner, [[inner[-1, 0], top], [0.0, top]]])
    return revolve_profile(polygon, res)


def vessel(
    curve: Sequence[Sequence[float]], thickness: float, res: Resolution, round_rim: bool = True
) -> Manifold:
    """Open container (mug body, bowl, pan) revolved from its outside curve; see thick_profile."""
    return revolve_profile(thick_profile(curve, thickness, res, round_rim), res)


def torus_segment(
    major_radius: float,
    minor_radius: float,
    degrees: float,
    res: Resolution,
    minor_radius_z: float | None = None,
) -> Manifold:
    """Bent cylinder: a tube of (elliptic) section swept along an arc in the xy plane.

    The arc has centre at the origin, starts on +x and turns `degrees` counter-clockwise
    about z. The section has half-width `minor_radius` in the arc plane and
    `minor_radius_z` (default: the same) along z. The ends are flat.
    """
    height = minor_radius if minor_radius_z is None else minor_radius_z
    _check_positive(major_radius=major_radius, minor_radius=minor_radius, height=height)
    if not 0.0 < degrees < 360.0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"degrees must be in (0, 360), got {degrees}")
    if minor_radius >= major_radius:
        raise GbcError(ErrorCode.INVALID_PARAMETER, "minor_radius must be < major_radius")
    section_segments = res.segments(max(minor_radius, height))
    section = CrossSection.circle(1.0, section_segments).scale((minor_radius, height))
    section = section.translate((major_radius, 0.0))
    return Manifold.revolve(section, res.segments(major_radius, degrees), degrees)


def extrude_outline(
    outline: Sequence[Sequence[float]], thickness: float, res: Resolution
) -> Manifold:
    """Plate: a closed xy outline extruded along z by `thickness`, centred on z = 0."""
    _check_positive(thickness=thickness)
    polygon = _polygon_ccw(resample_polyline(np.asarray(outline), res.edge, closed=True))
    divisions = max(0, math.ceil(thickness / res.edge) - 1)
    plate = Manifold.extrude(CrossSection([polygon.tolist()]), thickness, divisions)
    return plate.translate((0.0, 0.0, -thickness / 2.0)).refine_to_length(res.edge)


def bend(part: Manifold, angle: float, length: float, res: Resolution) -> Manifold:
    """Bend a part lying along z in [0, length] into an arc of `angle` radians towards +x.

    Same convention as gbc_common.model.Superquadric: the axis becomes a circular arc of
    the same length; x = 0 maps onto the arc. The part is subdivided first so it bends
    smoothly.
    """
    _check_positive(length=length)
    if abs(angle) < 1e-9:
        return part
    rho = length / angle

    def warp(points: np.ndarray) -> np.ndarray:
        x, y, z = points[:, 0], points[:, 1], points[:, 2]
        theta = z / rho
        out = np.column_stack([rho - (rho - x) * np.cos(theta), y, (rho - x) * np.sin(theta)])
        return out

    return part.refine_to_length(res.edge).warp_batch(warp)


def taper(part: Manifold, kx: float, ky: float, length: float) -> Manifold:
    """Linear tapering along z in [0, length]: x *= 1 + kx (2 z / length - 1), same for y.

    The Solina-Bajcsy form of gbc_common.model.Superquadric, with z measured from the
    part's middle; kx, ky in (-1, 1).
    """
    _check_positive(length=length)
    if not (-1.0 < kx < 1.0 and -1.0 < ky < 1.0):
        raise GbcError(ErrorCode.INVALID_PARAMETER, "taper factors must lie in (-1, 1)")

    def warp(points: np.ndarray) -> np.ndarray:
        t = 2.0 * points[:, 2] / length - 1.0
        return np.column_stack(
            [points[:, 0] * (1 + kx * t), points[:, 1] * (1 + ky * t), points[:, 2]]
        )

    return part.warp_batch(warp)


def place(
    part: Manifold,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    rotation_deg: Sequence[float] = (0.0, 0.0, 0.0),
) -> Manifold:
    """Rotate about x, then y, then z (degrees), then translate."""
    return part.rotate(tuple(float(a) for a in rotation_deg)).translate(
        tuple(float(p) for p in position)
    )
