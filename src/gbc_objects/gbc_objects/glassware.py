"""Stemmed glasses (bowl, stem, foot: the paper's Fig. 4) and a bottle; axis z, z = 0 down."""

from __future__ import annotations

import numpy as np

from gbc_objects.assemble import NamedParts
from gbc_objects.parts import (
    Resolution,
    arc_points,
    cylinder,
    revolve_profile,
    vessel,
    vessel_cavity,
)
from gbc_objects.registry import Proportions, family


def bowl_curve(
    widest: float, rim: float, height: float, widest_at: float, bottom: float
) -> np.ndarray:
    """Outside of a glass bowl from its bottom on the axis (z = 0) up to the rim.

    Elliptic up to the widest radius at `widest_at` * height, then closing in to `rim`.
    `bottom` in (0, 1] flattens the ellipse's bottom (1: round, smaller: pointed, V-like).
    """
    low = np.linspace(0.0, 1.0, 10)
    radius_low = widest * np.sin(0.5 * np.pi * low) ** bottom
    z_low = widest_at * height * (1.0 - np.cos(0.5 * np.pi * low))
    high = np.linspace(0.0, 1.0, 8)[1:]
    radius_high = widest + (rim - widest) * high**2
    z_high = widest_at * height + (1.0 - widest_at) * height * high
    return np.column_stack([np.r_[radius_low, radius_high], np.r_[z_low, z_high]])


def _glass(
    p: Proportions, res: Resolution, widest: float, rim: float, bowl_height: float,
    widest_at: float, bottom: float, stem_length: float, stem_radius: float, foot: float,
) -> NamedParts:
    wall, foot_thickness = p(0.0015, 0.0022), p(0.003, 0.0045)
    bowl_z = foot_thickness + stem_length
    curve = bowl_curve(widest, rim, bowl_height, widest_at, bottom)
    bowl = vessel(curve, wall, res).translate((0.0, 0.0, bowl_z))
    # The stem runs up into the bowl's bottom and stops inside the glass wall.
    stem = cylinder(stem_radius, stem_length + 0.02, res, top_radius=stem_radius * p(0.8, 1.0))
    stem = stem.translate((0.0, 0.0, foot_thickness / 2))
    stem = stem - vessel_cavity(curve, wall * 0.5, res).translate((0.0, 0.0, bowl_z))
    foot_profile = np.vstack([
        [[0.0, 0.0]],
        arc_points((foot - foot_thickness / 2, foot_thickness / 2), foot_thickness / 2,
                   -90.0, 90.0, 7),
        [[stem_radius * 2.0, foot_thickness * 1.4], [0.0, foot_thickness * 1.4]],
    ])
    return [("bowl", bowl), ("stem", stem), ("foot", revolve_profile(foot_profile, res))]


@family("wine_glass", ("stem",), "the stem, so the hand does not warm the wine (Fig. 4a)")
def wine_glass(p: Proportions, res: Resolution) -> NamedParts:
    widest = p(0.036, 0.046)
    return _glass(
        p, res, widest, widest * p(0.72, 0.85), p(0.09, 0.115), p(0.4, 0.5), p(0.7, 0.9),
        stem_length=p(0.065, 0.09), stem_radius=p(0.0035, 0.0048), foot=p(0.032, 0.04),
    )


@family("champagne_flute", ("stem",), "the stem, as for a wine glass (Fig. 4b)")
def champagne_flute(p: Proportions, res: Resolution) -> NamedParts:
    widest = p(0.023, 0.028)
    return _glass(
        p, res, widest, widest * p(0.85, 0.98), p(0.15, 0.18), p(0.55, 0.7), p(0.5, 0.7),
        stem_length=p(0.08, 0.1), stem_radius=p(0.0032, 0.0042), foot=p(0.03, 0.036),
    )


@family("brandy_glass", ("bowl",), "the wide bowl, which the hand cups and warms (Fig. 4c)")
def brandy_glass(p: Proportions, res: Resolution) -> NamedParts:
    widest = p(0.05, 0.06)
    return _glass(
        p, res, widest, widest * p(0.55, 0.68), p(0.1, 0.12), p(0.38, 0.46), p(0.9, 1.0),
        stem_length=p(0.018, 0.028), stem_radius=p(0.005, 0.007), foot=p(0.034, 0.042),
    )


@family("bottle", ("body",), "its long body, the elongated part a hand closes around")
def bottle(p: Proportions, res: Resolution) -> NamedParts:
    radius, body_height = p(0.03, 0.04), p(0.15, 0.2)
    neck, shoulder, neck_length = p(0.0105, 0.0135), p(0.035, 0.06), p(0.05, 0.08)
    corner = 0.006
    body_profile = np.vstack([
        [[0.0, 0.0]],
        arc_points((radius - corner, corner), corner, -90.0, 0.0, 6),
        [[radius, body_height], [0.0, body_height]],
    ])
    body = revolve_profile(body_profile, res)
    # The neck starts just inside the body's top edge, so the junction is a real crease.
    start = body_height - 0.004
    bend = np.linspace(0.0, 1.0, 9)
    shoulder_r = neck + (radius * 0.96 - neck) * np.cos(0.5 * np.pi * bend)
    shoulder_z = start + shoulder * bend
    top = start + shoulder + neck_length
    neck_profile = np.vstack([
        [[0.0, start]], np.column_stack([shoulder_r, shoulder_z]), [[neck, top], [0.0, top]],
    ])
    neck_solid = revolve_profile(neck_profile, res)
    cap_height = p(0.012, 0.018)
    cap = cylinder(neck + 0.0025, cap_height, res).translate((0.0, 0.0, top - cap_height * 0.6))
    return [("body", body), ("neck", neck_solid), ("cap", cap)]
