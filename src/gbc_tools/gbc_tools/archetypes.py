"""The 12 two-part training objects of section 5.2 and their 72 variations each.

Each archetype is an everyday object made of exactly two parts, labelled with the part a
person grasps (the paper's Figure 9 kind). Together their parts cover the 7 superquadric
classes: boxes (hammer head, bat handle), cylinders (bottle body, hammer shaft), spheres
and ellipsoids (lollipop, spoon bowl), bent cylinders (mug handle, bucket bail), bent boxes
(bent spoon handles), tapered boxes (knife blade, pan handle), tapered cylinders (bucket,
screwdriver grip, bottle neck).

A variation draws sizes, bending and tapering from ranges that keep the object what it is
(a mug stays a mug), from `numpy.random.default_rng((seed, archetype, variation))`, so any
single example can be rebuilt on its own. Meshes come from the object library's part
builders and `assemble` (boolean union with per-face part provenance).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import LabelledMesh
from gbc_objects import parts as p
from gbc_objects.assemble import NamedParts, assemble

VARIATIONS = 72
# Edge length as a fraction of the object's largest extent: about 1,000-3,000 vertices,
# the paper's smaller sizes, so a whole training set segments and fits in minutes.
EDGE_FRACTION = 1.0 / 28.0

Sample = dict[str, float]


@dataclass(frozen=True)
class Archetype:
    name: str
    handle: str  # name of the part a person grasps
    sample: Callable[[np.random.Generator], Sample]
    build: Callable[[Sample, p.Resolution], NamedParts]
    extent: Callable[[Sample], float]  # largest dimension, sets the mesh resolution


def _u(rng: np.random.Generator, low: float, high: float) -> float:
    return float(rng.uniform(low, high))


def _arc_in_xz(major: float, minor: float, degrees: float, res: p.Resolution,
               minor_z: float | None = None) -> p.Manifold:
    """Bent tube symmetric about +x, in the x-z plane (for mug handles and bails)."""
    tube = p.torus_segment(major, minor, degrees, res, minor_z)
    return tube.rotate((0.0, 0.0, -degrees / 2.0)).rotate((90.0, 0.0, 0.0))


# --- mug: open cylinder body + bent-cylinder handle --------------------------------------
def _mug_sample(rng):
    return {"R": _u(rng, 0.033, 0.05), "H": _u(rng, 0.08, 0.12), "flare": _u(rng, -0.1, 0.15),
            "t": _u(rng, 0.004, 0.006), "loop": _u(rng, 0.25, 0.38), "tube": _u(rng, 0.005, 0.008),
            "deg": _u(rng, 170.0, 220.0), "flat": _u(rng, 0.6, 1.0)}


def _mug_build(s, res):
    R, H, t = s["R"], s["H"], s["t"]
    body = p.vessel([(0.0, 0.0), (R, 0.0), (R * (1 + s["flare"]), H)], t, res)
    major = s["loop"] * H
    handle = _arc_in_xz(major, s["tube"] * s["flat"], s["deg"], res, s["tube"])
    wall = R * (1 + s["flare"] / 2)
    centre_x = wall - t / 2 - major * math.cos(math.radians(s["deg"] / 2))
    return [("body", body), ("handle", handle.translate((centre_x, 0.0, H / 2)))]


# --- bucket: tapered open body + semicircular bail ------------------------------------------
def _bucket_sample(rng):
    return {"R": _u(rng, 0.09, 0.14), "H": _u(rng, 0.18, 0.28), "flare": _u(rng, 0.12, 0.4),
            "t": _u(rng, 0.005, 0.008), "tube": _u(rng, 0.004, 0.007), "drop": _u(rng, 0.03, 0.1)}


def _bucket_build(s, res):
    R, H, t = s["R"], s["H"], s["t"]
    top = R * (1 + s["flare"])
    body = p.vessel([(0.0, 0.0), (R, 0.0), (top, H)], t, res)
    z = H * (1 - s["drop"])
    radius_there = R + (top - R) * z / H - t / 2
    bail = _arc_in_xz(radius_there, s["tube"], 180.0, res).rotate((0.0, -90.0, 0.0))
    return [("body", body), ("bail", bail.translate((0.0, 0.0, z)))]


# --- pan: shallow open body + long (tapered) box handle -----------------------------------
def _pan_sample(rng):
    return {"R": _u(rng, 0.08, 0.13), "H": _u(rng, 0.03, 0.06), "t": _u(rng, 0.004, 0.007),
            "L": _u(rng, 0.14, 0.22), "w": _u(rng, 0.018, 0.03), "h": _u(rng, 0.009, 0.016),
            "k": _u(rng, -0.35, 0.0), "tilt": _u(rng, 0.0, 15.0)}


def _pan_build(s, res):
    R, H, t = s["R"], s["H"], s["t"]
    body = p.vessel([(0.0, 0.0), (R, 0.0), (R * 1.1, H)], t, res)
    bar = p.taper(p.box((s["w"], s["h"], s["L"]), res).translate((0, 0, s["L"] / 2)),
                  s["k"], s["k"] * 0.5, s["L"])
    handle = p.place(bar, (R * 1.05 - t, 0.0, H * 0.75), (0.0, 90.0 - s["tilt"], 0.0))
    return [("body", body), ("handle", handle)]


# --- hammer: cylinder shaft + box head ----------------------------------------------------
def _hammer_sample(rng):
    return {"r": _u(rng, 0.01, 0.016), "L": _u(rng, 0.24, 0.35), "hx": _u(rng, 0.09, 0.14),
            "hy": _u(rng, 0.02, 0.032), "hz": _u(rng, 0.022, 0.035), "k": _u(rng, 0.0, 0.25)}


def _hammer_build(s, res):
    shaft = p.cylinder(s["r"], s["L"], res, top_radius=s["r"] * (1 - s["k"]))
    head = p.box((s["hx"], s["hy"], s["hz"]), res).translate((0.0, 0.0, s["L"] - s["hz"] * 0.3))
    return [("shaft", shaft), ("head", head)]


# --- screwdriver: thick tapered grip + thin long shaft -------------------------------------
def _screwdriver_sample(rng):
    return {"R": _u(rng, 0.012, 0.02), "G": _u(rng, 0.08, 0.12), "k": _u(rng, 0.0, 0.35),
            "r": _u(rng, 0.0025, 0.004), "L": _u(rng, 0.07, 0.16)}


def _screwdriver_build(s, res):
    grip = p.capsule(s["R"], s["G"], res, top_radius=s["R"] * (1 - s["k"]))
    shaft = p.cylinder(s["r"], s["L"], res).translate((0.0, 0.0, s["G"] - 0.01))
    return [("grip", grip), ("shaft", shaft)]


# --- knife: thin tapered plate blade + rounded box handle -------------------------------
def _knife_sample(rng):
    return {"B": _u(rng, 0.1, 0.2), "w": _u(rng, 0.02, 0.035), "t": _u(rng, 0.0025, 0.004),
            "L": _u(rng, 0.08, 0.12), "hw": _u(rng, 0.016, 0.024), "hh": _u(rng, 0.011, 0.017),
            "tip": _u(rng, 0.55, 0.85)}


def _knife_build(s, res):
    B, w = s["B"], s["w"]
    outline = [(-0.01, -w / 2), (B, -w / 2 + 0.15 * w), (B * s["tip"], w / 2), (-0.01, w / 2)]
    blade = p.extrude_outline(outline, s["t"], res)
    handle = p.rounded_box((s["L"], s["hw"], s["hh"]), s["hh"] * 0.3, res)
    return [("blade", blade), ("handle", handle.translate((-s["L"] / 2 + 0.004, 0.0, 0.0)))]


# --- spoon: flat ellipsoid bowl + (bent) plate handle --------------------------------------
def _spoon_sample(rng):
    return {"a": _u(rng, 0.018, 0.03), "b": _u(rng, 0.6, 0.8), "c": _u(rng, 0.25, 0.4),
            "L": _u(rng, 0.11, 0.17), "w": _u(rng, 0.008, 0.014), "t": _u(rng, 0.003, 0.005),
            "bend": _u(rng, 0.0, 0.6)}


def _spoon_build(s, res):
    a = s["a"]
    bowl = p.ellipsoid(a, a * s["b"], a * s["c"], res)
    plate = p.box((s["w"], s["t"], s["L"]), res).translate((0.0, 0.0, s["L"] / 2))
    plate = p.bend(plate, s["bend"], s["L"], res)
    # The plate runs along z and bends towards +x; lay it along +x, bending upwards (+z).
    handle = p.place(plate, (a * 0.75, 0.0, 0.0), (0.0, 90.0, 0.0)).mirror((0.0, 0.0, 1.0))
    return [("bowl", bowl), ("handle", handle)]


# --- bottle: cylinder body + narrow (tapered) neck ----------------------------------------
def _bottle_sample(rng):
    return {"R": _u(rng, 0.028, 0.045), "H": _u(rng, 0.14, 0.22), "n": _u(rng, 0.3, 0.45),
            "N": _u(rng, 0.05, 0.09), "k": _u(rng, 0.0, 0.3)}


def _bottle_build(s, res):
    R, H = s["R"], s["H"]
    body = p.cylinder(R, H, res)
    neck_r = R * s["n"]
    neck = p.cylinder(neck_r, s["N"], res, top_radius=neck_r * (1 - s["k"]))
    return [("body", body), ("neck", neck.translate((0.0, 0.0, H - 0.003)))]


# --- wine glass: thin stem + open bowl on top -----------------------------------------
def _wine_sample(rng):
    return {"r": _u(rng, 0.003, 0.005), "S": _u(rng, 0.07, 0.11), "R": _u(rng, 0.03, 0.045),
            "H": _u(rng, 0.07, 0.1), "t": _u(rng, 0.002, 0.003), "mouth": _u(rng, 0.75, 0.95)}


def _wine_build(s, res):
    R, H = s["R"], s["H"]
    curve = [(0.0, 0.0), (R * 0.55, H * 0.12), (R, H * 0.55), (R * s["mouth"], H)]
    bowl = p.vessel(curve, s["t"], res).translate((0.0, 0.0, s["S"] - 0.003))
    return [("stem", p.cylinder(s["r"], s["S"], res)), ("bowl", bowl)]


# --- brandy glass: big round bowl + short stem ----------------------------------------
def _brandy_sample(rng):
    return {"R": _u(rng, 0.045, 0.06), "h": _u(rng, 1.0, 1.3), "mouth": _u(rng, 0.6, 0.8),
            "r": _u(rng, 0.005, 0.008), "S": _u(rng, 0.02, 0.04), "t": _u(rng, 0.002, 0.003)}


def _brandy_build(s, res):
    R = s["R"]
    H = R * s["h"]
    curve = [(0.0, 0.0), (R * 0.7, H * 0.1), (R, H * 0.45), (R * 0.9, H * 0.8), (R * s["mouth"], H)]
    bowl = p.vessel(curve, s["t"], res).translate((0.0, 0.0, s["S"] - 0.002))
    return [("stem", p.cylinder(s["r"], s["S"], res)), ("bowl", bowl)]


# --- lollipop: sphere + thin stick ---------------------------------------------------
def _lollipop_sample(rng):
    return {"R": _u(rng, 0.012, 0.025), "flat": _u(rng, 0.6, 1.0), "r": _u(rng, 0.002, 0.0035),
            "L": _u(rng, 0.08, 0.13)}


def _lollipop_build(s, res):
    R = s["R"]
    candy = p.ellipsoid(R, R * s["flat"], R, res).translate((0.0, 0.0, s["L"] + R * 0.8))
    return [("stick", p.cylinder(s["r"], s["L"] + R * 0.5, res)), ("candy", candy)]


# --- table-tennis bat: flat disc + box handle ------------------------------------------
def _bat_sample(rng):
    return {"R": _u(rng, 0.065, 0.085), "T": _u(rng, 0.007, 0.012), "L": _u(rng, 0.08, 0.11),
            "w": _u(rng, 0.022, 0.03), "h": _u(rng, 0.02, 0.028), "k": _u(rng, 0.0, 0.3)}


def _bat_build(s, res):
    R = s["R"]
    blade = p.cylinder(R, s["T"], res).translate((0.0, 0.0, -s["T"] / 2))
    bar = p.box((s["w"], s["h"], s["L"]), res).translate((0.0, 0.0, s["L"] / 2))
    bar = p.taper(bar, s["k"], s["k"], s["L"])
    handle = p.place(bar, (R * 0.95, 0.0, 0.0), (0.0, 90.0, 0.0))
    return [("blade", blade), ("handle", handle)]


ARCHETYPES: tuple[Archetype, ...] = (
    Archetype("mug", "handle", _mug_sample, _mug_build, lambda s: max(s["H"], 2.8 * s["R"])),
    Archetype("bucket", "bail", _bucket_sample, _bucket_build,
              lambda s: max(s["H"], 2 * s["R"] * (1 + s["flare"]))),
    Archetype("pan", "handle", _pan_sample, _pan_build, lambda s: 1.1 * s["R"] + s["L"]),
    Archetype("hammer", "shaft", _hammer_sample, _hammer_build, lambda s: s["L"]),
    Archetype("screwdriver", "grip", _screwdriver_sample, _screwdriver_build,
              lambda s: s["G"] + s["L"]),
    Archetype("knife", "handle", _knife_sample, _knife_build, lambda s: s["B"] + s["L"]),
    Archetype("spoon", "handle", _spoon_sample, _spoon_build, lambda s: 1.8 * s["a"] + s["L"]),
    Archetype("bottle", "body", _bottle_sample, _bottle_build, lambda s: s["H"] + s["N"]),
    Archetype("wine_glass", "stem", _wine_sample, _wine_build, lambda s: s["S"] + s["H"]),
    Archetype("brandy_glass", "bowl", _brandy_sample, _brandy_build,
              lambda s: max(2 * s["R"], s["S"] + s["R"] * s["h"])),
    Archetype("lollipop", "stick", _lollipop_sample, _lollipop_build,
              lambda s: s["L"] + 1.8 * s["R"]),
    Archetype("bat", "handle", _bat_sample, _bat_build, lambda s: 2 * s["R"] + s["L"]),
)
ARCHETYPE_NAMES = tuple(archetype.name for archetype in ARCHETYPES)


def archetype(name: str) -> Archetype:
    for candidate in ARCHETYPES:
        if candidate.name == name:
            return candidate
    raise GbcError(ErrorCode.INVALID_PARAMETER, f"unknown archetype {name!r}; use {ARCHETYPE_NAMES}")


def variation_sample(index: int, variation: int, seed: int) -> Sample:
    """Parameters of one variation, drawn from its own seeded stream."""
    rng = np.random.default_rng((seed, index, variation))
    return ARCHETYPES[index].sample(rng)


def build_variation(
    index: int, variation: int, seed: int, edge_fraction: float = EDGE_FRACTION
) -> LabelledMesh:
    """The labelled two-part mesh of variation `variation` of archetype `index`."""
    if not 0 <= index < len(ARCHETYPES):
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"archetype index {index} out of range")
    kind = ARCHETYPES[index]
    sample = variation_sample(index, variation, seed)
    res = p.Resolution(edge=kind.extent(sample) * edge_fraction, min_segments=12)
    named = kind.build(sample, res)
    mesh = assemble(named, [kind.handle], object_id=f"{kind.name}_{variation:02d}")
    if len(mesh.part_names) != 2:
        raise GbcError(ErrorCode.INTERNAL_ERROR, f"{kind.name} built {len(mesh.part_names)} parts")
    return mesh
