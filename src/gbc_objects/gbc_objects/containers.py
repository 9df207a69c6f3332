"""Containers: vessels of revolution with handles (mug, jug, bucket, pans, kettle, ...).

All stand on z = 0 with their axis on z; handles are on +x and spouts on -x.
"""

from __future__ import annotations

import numpy as np

from gbc_objects.assemble import NamedParts
from gbc_objects.parts import (
    Manifold,
    Resolution,
    arc_points,
    bend,
    cylinder,
    ellipsoid,
    place,
    revolve_profile,
    rounded_box,
    sphere,
    torus_segment,
    vessel,
    vessel_cavity,
)
from gbc_objects.registry import Proportions, family


def cup_curve(bottom_radius: float, top_radius: float, height: float, corner: float) -> np.ndarray:
    """Outside of a flat-bottomed vessel: axis -> rounded bottom corner -> straight wall."""
    corner = min(corner, 0.45 * bottom_radius, 0.45 * height)
    arc = arc_points((bottom_radius - corner, corner), corner, -90.0, 0.0, 7)
    return np.vstack([[[0.0, 0.0]], arc, [[top_radius, height]]])


def c_handle(
    wall_x: float,
    centre_z: float,
    half_span: float,
    reach: float,
    tube: float,
    res: Resolution,
    flatten: float = 1.0,
) -> Manifold:
    """A C-shaped (bent cylinder) side handle in the xz plane on +x.

    Its two ends lie at x = wall_x, z = centre_z +- half_span, pointing into the wall;
    it reaches `reach` out from the wall. `flatten` < 1 makes the section flatter in y.
    """
    arc = torus_segment(half_span, tube, 180.0, res, minor_radius_z=tube * flatten)
    arc = place(arc, rotation_deg=(0.0, 0.0, -90.0))  # from -y through +x to +y
    arc = place(arc, rotation_deg=(90.0, 0.0, 0.0))  # into the xz plane
    return arc.scale((reach / half_span, 1.0, 1.0)).translate((wall_x, 0.0, centre_z))


def side_handle(
    attach: tuple[float, float], length: float, radius: float, tilt_deg: float, res: Resolution,
    tip_radius: float | None = None, flatten: float = 0.6,
) -> Manifold:
    """A straight (tapered) pan handle leaving the point (x, z) along +x, tilted up."""
    bar = cylinder(radius, length, res, top_radius=tip_radius).scale((flatten, 1.0, 1.0))
    # Start 2 cm back so the root passes the wall; the caller trims it at the cavity.
    bar = bar.translate((0.0, 0.0, -0.02))
    return place(bar, (attach[0], 0.0, attach[1]), (0.0, 90.0 - tilt_deg, 0.0))


def _radius_at(curve: np.ndarray, z: float) -> float:
    """Outside radius of a vessel curve at height z (on its wall part)."""
    wall = curve[curve[:, 0] > 0]
    return float(np.interp(z, wall[:, 1], wall[:, 0]))


def _narrowest(curve: np.ndarray, low: float, high: float) -> float:
    """Smallest outside radius between heights low and high: where handle ends may sit."""
    return min(_radius_at(curve, z) for z in np.linspace(low, high, 9))


@family("mug", ("handle",), "the curved part, made to be held (section 3.1, Fig. 3)")
def mug(p: Proportions, res: Resolution) -> NamedParts:
    radius, height = p(0.034, 0.045), p(0.085, 0.115)
    wall, taper = p(0.0035, 0.005), p(0.95, 1.05)
    curve = cup_curve(radius, radius * taper, height, p(0.004, 0.01))
    half_span, reach, tube = height * p(0.28, 0.36), p(0.025, 0.04), p(0.005, 0.007)
    centre_z = height * p(0.48, 0.55)
    body = vessel(curve, wall, res)
    # Ends sit in the wall where it is narrowest; the cavity cut trims them elsewhere.
    wall_x = _narrowest(curve, centre_z - half_span, centre_z + half_span) - wall / 2
    handle = c_handle(wall_x, centre_z, half_span, reach, tube, res, p(0.7, 1.0))
    handle = handle - vessel_cavity(curve, wall * 0.6, res)
    return [("body", body), ("handle", handle)]


@family("jug", ("handle",), "the curved side handle, like a mug's")
def jug(p: Proportions, res: Resolution) -> NamedParts:
    base, belly, rim = p(0.045, 0.06), p(0.06, 0.075), p(0.045, 0.055)
    height, wall = p(0.17, 0.23), p(0.003, 0.0045)
    z = np.linspace(0.0, 1.0, 9)
    radii = base + (belly - base) * np.sin(np.pi * z * 0.8) + (rim - base) * z**2
    curve = np.vstack([[[0.0, 0.0]], np.column_stack([radii, z * height])])
    top, bottom = height * p(0.8, 0.88), height * p(0.3, 0.42)
    body = vessel(curve, wall, res)
    centre_z, half_span = (top + bottom) / 2, (top - bottom) / 2
    wall_x = _narrowest(curve, bottom, top) - wall / 2
    handle = c_handle(wall_x, centre_z, half_span, p(0.04, 0.055), p(0.007, 0.009), res, 0.75)
    handle = handle - vessel_cavity(curve, wall * 0.6, res)
    return [("body", body), ("handle", handle)]


@family("bucket", ("handle",), "the bail: a curved part over the top, like a bag's (Fig. 3)")
def bucket(p: Proportions, res: Resolution) -> NamedParts:
    bottom, height = p(0.09, 0.115), p(0.2, 0.27)
    top, wall = bottom * p(1.15, 1.3), p(0.003, 0.004)
    curve = cup_curve(bottom, top, height, 0.01)
    tube, drop = p(0.0035, 0.005), p(0.02, 0.03)
    lug_z = height - drop
    wall_r = _radius_at(curve, lug_z)
    bail_r = top + tube + 0.004  # clears the rim on the way over
    bail = torus_segment(bail_r, tube, 180.0, res)  # from +x over +y to -x
    bail = place(bail, (0.0, 0.0, lug_z), (90.0, 0.0, 0.0))
    lug_depth = bail_r + 2.5 * tube - (wall_r - wall / 2)
    lugs = []
    for side in (1.0, -1.0):
        lug = rounded_box((lug_depth, 5 * tube, 0.026), 0.003, res)
        centre_x = side * (wall_r - wall / 2 + lug_depth / 2)
        lugs.append(("lugs", lug.translate((centre_x, 0.0, lug_z - 0.005))))
    cavity = vessel_cavity(curve, wall * 0.6, res)
    lugs = [(name, lug - cavity) for name, lug in lugs]
    return [("body", vessel(curve, wall, res)), *lugs, ("handle", bail)]


def _pan(p: Proportions, res: Resolution, deep: bool) -> NamedParts:
    if deep:  # saucepan: straight high wall
        bottom, height = p(0.07, 0.09), p(0.08, 0.11)
        top, corner = bottom * p(1.0, 1.06), 0.012
    else:  # frying pan: shallow flaring wall
        bottom, height = p(0.085, 0.115), p(0.035, 0.05)
        top, corner = bottom + p(0.02, 0.035), 0.015
    wall = p(0.0035, 0.005)
    curve = cup_curve(bottom, top, height, corner)
    attach_z = height - p(0.008, 0.014)
    length, radius = p(0.16, 0.22), p(0.009, 0.012)
    handle = side_handle(
        (_radius_at(curve, attach_z), attach_z), length, radius, p(4.0, 14.0), res,
        tip_radius=radius * p(1.0, 1.3),
    )
    handle = handle - vessel_cavity(curve, wall * 0.6, res)
    return [("body", vessel(curve, wall, res)), ("handle", handle)]


@family("pan", ("handle",), "the long handle; the flat body is not a grip")
def pan(p: Proportions, res: Resolution) -> NamedParts:
    return _pan(p, res, deep=False)


@family("saucepan", ("handle",), "the long handle, as for a pan")
def saucepan(p: Proportions, res: Resolution) -> NamedParts:
    return _pan(p, res, deep=True)


def _pot_body(
    base: float, belly: float, top: float, height: float, belly_at: float, res: Resolution
) -> tuple[Manifold, np.ndarray]:
    """Closed body of revolution: base -> widest at belly_at * height -> top opening."""
    z = np.linspace(0.0, 1.0, 13)
    shape = np.where(
        z < belly_at,
        base + (belly - base) * np.sin(0.5 * np.pi * z / belly_at),
        top + (belly - top) * np.cos(0.5 * np.pi * (z - belly_at) / (1 - belly_at)),
    )
    side = np.column_stack([shape, z * height])
    profile = np.vstack([[[0.0, 0.0]], side, [[0.0, height]]])
    return revolve_profile(profile, res), side


def _spout(
    root: tuple[float, float], radius: float, length: float, tilt_deg: float, curl: float,
    res: Resolution, tip_radius: float,
) -> Manifold:
    """A tapered, slightly curled spout leaving `root` (x, z) towards -x and upwards."""
    tube = bend(cylinder(radius, length, res, top_radius=tip_radius), curl, length, res)
    return place(tube, (root[0], 0.0, root[1]), (0.0, -(90.0 - tilt_deg), 0.0))


def _lid(top: float, height: float, res: Resolution, knob: float) -> list[tuple[str, Manifold]]:
    lid_height = 0.35 * top
    lid = ellipsoid(top * 0.97, top * 0.97, lid_height, res).translate((0, 0, height))
    knob_solid = sphere(knob, res).translate((0.0, 0.0, height + lid_height + 0.6 * knob))
    return [("lid", lid), ("knob", knob_solid)]


@family("kettle", ("handle",), "the curved handle over the top")
def kettle(p: Proportions, res: Resolution) -> NamedParts:
    base, belly, height = p(0.07, 0.085), p(0.085, 0.1), p(0.14, 0.18)
    top = belly * p(0.5, 0.6)
    body, side = _pot_body(base, belly, top, height, p(0.3, 0.4), res)
    parts: list[tuple[str, Manifold]] = [("body", body), *_lid(top, height, res, 0.011)]
    spout_z = height * p(0.3, 0.4)
    spout = _spout(
        (-float(np.interp(spout_z, side[:, 1], side[:, 0])) + 0.015, spout_z),
        p(0.012, 0.016), p(0.09, 0.12), p(35.0, 50.0), p(0.2, 0.5), res, 0.007,
    )
    parts.append(("spout", spout))
    attach_z = height * 0.9
    attach_x = float(np.interp(attach_z, side[:, 1], side[:, 0])) * 0.75
    tube = p(0.008, 0.011)
    arch = torus_segment(attach_x, tube, 180.0, res).scale((1.0, p(1.25, 1.5), 1.0))
    arch = place(arch, (0.0, 0.0, attach_z), (90.0, 0.0, 0.0))
    parts.append(("handle", arch))
    return parts


@family("teapot", ("handle",), "the curved side handle")
def teapot(p: Proportions, res: Resolution) -> NamedParts:
    base, belly, height = p(0.045, 0.055), p(0.075, 0.09), p(0.11, 0.14)
    top = belly * p(0.45, 0.55)
    body, side = _pot_body(base, belly, top, height, p(0.4, 0.5), res)
    parts: list[tuple[str, Manifold]] = [("body", body), *_lid(top, height, res, 0.01)]
    spout_z = height * p(0.25, 0.35)
    spout = _spout(
        (-float(np.interp(spout_z, side[:, 1], side[:, 0])) + 0.015, spout_z),
        p(0.011, 0.014), p(0.08, 0.1), p(40.0, 55.0), p(0.3, 0.6), res, 0.006,
    )
    parts.append(("spout", spout))
    top_z, bottom_z = height * p(0.78, 0.85), height * p(0.22, 0.3)
    centre_z = (top_z + bottom_z) / 2
    wall_x = _narrowest(side, bottom_z, top_z) - 0.01
    handle = c_handle(wall_x, centre_z, (top_z - bottom_z) / 2, p(0.035, 0.05),
                      p(0.007, 0.009), res, 0.8)
    parts.append(("handle", handle))
    return parts


@family("watering_can", ("handle",), "the arched handle on top")
def watering_can(p: Proportions, res: Resolution) -> NamedParts:
    radius, height = p(0.07, 0.09), p(0.18, 0.24)
    profile = [(0.0, 0.0), (radius - 0.01, 0.0), (radius, 0.01), (radius, height - 0.01),
               (radius - 0.01, height), (0.0, height)]
    body = revolve_profile(profile, res)
    spout_length, spout_root = p(0.22, 0.3), height * p(0.15, 0.25)
    spout = cylinder(p(0.011, 0.014), spout_length, res, top_radius=0.007)
    tilt = p(35.0, 50.0)
    spout = place(spout, (-radius + 0.02, 0.0, spout_root), (0.0, -(90.0 - tilt), 0.0))
    direction = np.array([-np.cos(np.radians(tilt)), 0.0, np.sin(np.radians(tilt))])
    tip = np.array([-radius + 0.02, 0.0, spout_root]) + (spout_length - 0.005) * direction
    rose = cylinder(0.008, 0.03, res, top_radius=p(0.018, 0.024))
    rose = place(rose, tuple(tip), (0.0, -(90.0 - tilt), 0.0))
    tube = p(0.008, 0.011)
    arch = torus_segment(radius * p(0.55, 0.7), tube, 180.0, res).scale((1.0, p(0.9, 1.2), 1.0))
    arch = place(arch, (radius * 0.2, 0.0, height - 0.02), (90.0, 0.0, 0.0))
    return [("body", body), ("spout", spout), ("rose", rose), ("handle", arch)]
