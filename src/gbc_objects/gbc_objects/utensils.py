"""Utensils and small household objects: spoon, ladle, spatula, brushes, flashlight.

Long axis z with the handle end at z = 0, except the spoon and ladle, whose bowls open up
(z) with the handle running along +x.
"""

from __future__ import annotations

import numpy as np

from gbc_objects.assemble import NamedParts
from gbc_objects.parts import (
    Manifold,
    Resolution,
    arc_points,
    bend,
    capsule,
    cylinder,
    ellipsoid,
    extrude_outline,
    place,
    revolve_profile,
    rounded_box,
    taper,
)
from gbc_objects.registry import Proportions, family


def scoop(a: float, b: float, depth: float, wall: float, res: Resolution) -> tuple[Manifold, Manifold]:
    """The lower half of a hollow ellipsoid (a spoon's bowl) and its inner space."""
    outer = ellipsoid(a, b, depth, res)
    inner = ellipsoid(a - wall, b - wall, depth - wall, res)
    above = Manifold.cube((4 * a, 4 * b, 2 * depth), True).translate((0.0, 0.0, depth))
    return outer - inner - above, inner


def flat_bar(
    length: float, width: float, thickness: float, res: Resolution,
    widen: float = 0.0, bend_angle: float = 0.0,
) -> Manifold:
    """A flat handle on z in [0, length], width in y, thickness in x.

    It widens towards its free end by `widen` (a taper factor) and bends towards +x.
    """
    bar = rounded_box((thickness, width, length), min(width, thickness) * 0.45, res)
    bar = taper(bar.translate((0.0, 0.0, length / 2)), widen * 0.3, widen, length)
    return bend(bar, bend_angle, length, res)


def _bowl_and_handle(
    p: Proportions, res: Resolution, a: float, b: float, depth: float, wall: float,
    handle_length: float, handle_width: float, rise_deg: float, curl: float,
) -> NamedParts:
    bowl, inner = scoop(a, b, depth, wall, res)
    handle = flat_bar(handle_length, handle_width, p(0.0025, 0.0035), res, p(0.2, 0.5), curl)
    # The bar leaves the rim along +x, rising by rise_deg; its root, back inside the bowl,
    # is cut away by the inner space so the bar ends in the bowl's wall.
    rise = np.radians(rise_deg)
    root = np.array([a - wall / 2, 0.0, -wall]) - 0.012 * np.array([np.cos(rise), 0.0, np.sin(rise)])
    handle = place(handle, tuple(root), (0.0, 90.0 - rise_deg, 0.0))
    handle = handle - inner
    return [("bowl", bowl), ("handle", handle)]


@family("spoon", ("handle",), "the elongated handle (section 3.1)")
def spoon(p: Proportions, res: Resolution) -> NamedParts:
    a, b = p(0.022, 0.03), p(0.014, 0.02)
    return _bowl_and_handle(
        p, res, a, b, p(0.007, 0.011), 0.0018, p(0.11, 0.15), p(0.009, 0.012),
        p(6.0, 14.0), -p(0.0, 0.25),
    )


@family("ladle", ("handle",), "the long handle")
def ladle(p: Proportions, res: Resolution) -> NamedParts:
    radius = p(0.038, 0.05)
    return _bowl_and_handle(
        p, res, radius, radius, radius * p(0.7, 0.9), 0.0025, p(0.24, 0.3), p(0.012, 0.016),
        p(55.0, 70.0), -p(0.5, 0.9),
    )


@family("spatula", ("handle",), "the elongated handle; the blade turns food")
def spatula(p: Proportions, res: Resolution) -> NamedParts:
    handle_length = p(0.12, 0.16)
    handle = capsule(p(0.01, 0.013), handle_length, res).scale((1.0, 0.7, 1.0))
    neck_length, tilt = p(0.05, 0.07), p(15.0, 30.0)
    neck = rounded_box((0.016, 0.003, neck_length + 0.02), 0.0012, res)
    neck = place(neck.translate((0.0, 0.0, neck_length / 2)),
                 (0.0, 0.0, handle_length - 0.015), (0.0, tilt, 0.0))
    neck_end = np.array([np.sin(np.radians(tilt)), 0.0, np.cos(np.radians(tilt))])
    neck_end = neck_end * neck_length + [0.0, 0.0, handle_length - 0.015]
    width, blade_length, corner = p(0.06, 0.08), p(0.08, 0.1), 0.012
    half = width / 2
    corners = [
        arc_points((half - corner, blade_length - corner), corner, 0.0, 90.0, 5),
        arc_points((-half + corner, blade_length - corner), corner, 90.0, 180.0, 5),
    ]
    outline = np.vstack([[[-0.012, 0.0], [0.012, 0.0], [half, 0.3 * blade_length]], *corners,
                         [[-half, 0.3 * blade_length]]])
    blade = extrude_outline(outline, 0.002, res)  # in xy, y along the blade
    blade = place(blade, tuple(neck_end - [0.0, 0.0, 0.004]), (90.0, 0.0, 0.0))
    return [("handle", handle), ("neck", neck), ("blade", blade)]


@family("toothbrush", ("handle",), "the long handle")
def toothbrush(p: Proportions, res: Resolution) -> NamedParts:
    length, width, thickness = p(0.11, 0.13), p(0.011, 0.014), p(0.007, 0.009)
    handle = rounded_box((width, thickness, length), 0.003, res).translate((0, 0, length / 2))
    neck_length = p(0.035, 0.045)
    neck = rounded_box((0.006, 0.005, neck_length + 0.01), 0.002, res)
    neck = neck.translate((0.0, 0.0, length + neck_length / 2 - 0.005))
    head_length = p(0.024, 0.03)
    head = rounded_box((0.011, 0.005, head_length), 0.0022, res)
    head_z = length + neck_length + head_length / 2 - 0.004
    bristles = Manifold.cube((0.009, p(0.009, 0.012), head_length - 0.004), True)
    bristles = bristles.refine_to_length(res.edge)
    return [
        ("handle", handle),
        ("head", neck),
        ("head", head.translate((0.0, 0.0, head_z))),
        ("bristles", bristles.translate((0.0, 0.0015 + bristles.bounding_box()[4], head_z))),
    ]


@family("paintbrush", ("handle",), "the long tapered handle")
def paintbrush(p: Proportions, res: Resolution) -> NamedParts:
    length, thick = p(0.14, 0.2), p(0.0045, 0.006)
    z = np.linspace(0.0, 1.0, 9)
    radii = thick * (0.55 + 0.45 * np.sin(np.pi * (0.2 + 0.7 * z)))
    profile = np.vstack([[[0.0, 0.0]], np.column_stack([radii, z * length]), [[0.0, length]]])
    handle = revolve_profile(profile, res)
    ferrule_radius, ferrule_length = thick * p(1.3, 1.6), p(0.02, 0.03)
    ferrule = cylinder(ferrule_radius, ferrule_length, res).scale((1.0, p(0.5, 0.8), 1.0))
    ferrule = ferrule.translate((0.0, 0.0, length - 0.01))
    bristle_length = p(0.02, 0.035)
    bristles = cylinder(ferrule_radius * 0.95, bristle_length, res, top_radius=ferrule_radius * 0.5)
    bristles = bristles.scale((1.0, 0.45, 1.0))
    bristles = bristles.translate((0.0, 0.0, length - 0.014 + ferrule_length))
    return [("handle", handle), ("ferrule", ferrule), ("bristles", bristles)]


@family("flashlight", ("body",), "its elongated body; the head carries the lamp")
def flashlight(p: Proportions, res: Resolution) -> NamedParts:
    radius, length = p(0.012, 0.017), p(0.11, 0.16)
    body = cylinder(radius, length, res)
    head_length = p(0.035, 0.05)
    head = cylinder(radius * 1.05, head_length, res, top_radius=radius * p(1.45, 1.8))
    head = head.translate((0.0, 0.0, length - 0.005))
    tail = cylinder(radius * 0.55, 0.01, res).translate((0.0, 0.0, -0.006))
    return [("body", body), ("head", head), ("tail", tail)]
