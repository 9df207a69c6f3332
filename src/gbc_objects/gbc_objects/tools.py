"""Hand tools: an elongated handle plus a working head. Long axis z, handle end at z = 0."""

from __future__ import annotations

import numpy as np

from gbc_objects.assemble import NamedParts
from gbc_objects.parts import (
    Manifold,
    Resolution,
    capsule,
    cylinder,
    extrude_outline,
    place,
    rounded_box,
)
from gbc_objects.registry import Proportions, family


def grip(radius: float, length: float, flatten: float, res: Resolution) -> Manifold:
    """An elongated handle: capsule on z in [0, length], flattened in y by `flatten`."""
    return capsule(radius, length, res).scale((1.0, flatten, 1.0))


@family("hammer", ("handle",), "the elongated handle")
def hammer(p: Proportions, res: Resolution) -> NamedParts:
    length, radius = p(0.26, 0.33), p(0.013, 0.017)
    handle = grip(radius, length, p(0.65, 0.8), res)
    head_length, head_size = p(0.1, 0.13), p(0.024, 0.03)
    head = rounded_box((head_length, head_size, head_size * p(1.0, 1.3)), 0.004, res)
    head = head.translate((p(-0.015, 0.015), 0.0, length - head_size * 0.55))
    return [("handle", handle), ("head", head)]


@family("screwdriver", ("handle",), "the thick elongated grip")
def screwdriver(p: Proportions, res: Resolution) -> NamedParts:
    grip_length, grip_radius = p(0.09, 0.12), p(0.012, 0.016)
    handle = capsule(grip_radius, grip_length, res, top_radius=grip_radius * p(0.6, 0.8))
    shaft_radius, shaft_length = p(0.0025, 0.0035), p(0.08, 0.15)
    shaft_start = grip_length - 0.02
    shaft = cylinder(shaft_radius, shaft_length + 0.02, res).translate((0.0, 0.0, shaft_start))
    tip_length = p(0.01, 0.016)
    tip = cylinder(shaft_radius * 0.95, tip_length, res, top_radius=shaft_radius * 0.3)
    tip = tip.scale((1.0, 0.4, 1.0)).translate((0.0, 0.0, grip_length + shaft_length - 0.003))
    return [("handle", handle), ("shaft", shaft), ("tip", tip)]


@family("knife", ("handle",), "the elongated handle; the blade cuts")
def knife(p: Proportions, res: Resolution) -> NamedParts:
    blade_length, width = p(0.12, 0.2), p(0.025, 0.04)
    handle_length, handle_width = p(0.09, 0.12), p(0.018, 0.024)
    thickness = p(0.0018, 0.0025)
    centre = width * 0.6  # handle axis height on the blade
    u = np.linspace(0.0, 1.0, 8)[1:]
    edge_to_tip = np.column_stack([0.6 * blade_length + 0.4 * blade_length * u, 0.8 * width * u**2])
    outline = np.vstack([
        [[-0.015, centre - 0.3 * handle_width], [0.015, 0.0], [0.6 * blade_length, 0.0]],
        edge_to_tip,
        [[0.7 * blade_length, width], [0.015, width], [-0.015, centre + 0.3 * handle_width]],
    ])
    blade = extrude_outline(outline, thickness, res)
    handle = rounded_box((handle_length, handle_width, p(0.012, 0.016)), 0.005, res)
    handle = handle.translate((-handle_length / 2 + 0.004, centre, 0.0))
    # Long axis to z with the handle end at z = 0.
    parts = [("blade", blade), ("handle", handle)]
    return [
        (name, place(solid, (0.0, 0.0, handle_length - 0.004), (0.0, -90.0, 0.0)))
        for name, solid in parts
    ]


@family("axe", ("handle",), "the long handle")
def axe(p: Proportions, res: Resolution) -> NamedParts:
    length, radius = p(0.36, 0.46), p(0.015, 0.019)
    handle = grip(radius, length, p(0.6, 0.75), res)
    reach, half_edge, thickness = p(0.09, 0.13), p(0.045, 0.07), p(0.02, 0.028)
    outline = [
        (-0.035, -0.022), (0.02, -0.024), (reach, -half_edge), (reach + 0.012, 0.0),
        (reach, half_edge), (0.02, 0.024), (-0.035, 0.022),
    ]
    head = extrude_outline(outline, thickness, res)
    head = place(head, (0.0, 0.0, length - 0.035), (90.0, 0.0, 0.0))
    return [("handle", handle), ("head", head)]


@family("wrench", ("handle",), "the flat elongated bar between the jaws")
def wrench(p: Proportions, res: Resolution) -> NamedParts:
    length, width, thickness = p(0.12, 0.18), p(0.013, 0.018), p(0.0045, 0.006)
    handle = rounded_box((width, thickness, length), 0.002, res).translate((0, 0, length / 2))
    parts: list[tuple[str, Manifold]] = [("handle", handle)]
    for end, jaw_radius in ((0.0, p(0.013, 0.017)), (length, p(0.015, 0.02))):
        disc = cylinder(jaw_radius, thickness * 1.2, res).translate((0, 0, -0.6 * thickness))
        slot = Manifold.cube((jaw_radius * 2.2, jaw_radius * 0.95, thickness * 3), True)
        slot = place(slot, (jaw_radius * 0.9, 0.0, 0.0), (0.0, 0.0, 15.0))
        jaw = disc - slot
        outward = 0.0 if end == 0.0 else 180.0
        # The jaw opens along the bar, away from it; its plate lies in the bar's xz plane.
        jaw = place(jaw, rotation_deg=(90.0, 0.0, 0.0))
        jaw = place(jaw, (0.0, 0.0, end + (-1 if end == 0 else 1) * jaw_radius * 0.6),
                    (0.0, 90.0 + outward, 0.0))
        parts.append(("heads", jaw))
    return parts
