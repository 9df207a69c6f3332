"""The paper's 7 model classes: how a fitted superquadric is named, and class samples.

A class is a deformation (none, taper, bend) times a shape family read off the exponents,
with one threshold t (FitParams.round_exponent, default 0.6):

- undeformed: box if e1 < t and e2 < t; cylinder if e1 < t <= e2; sphere if e1 >= t
  (a round profile, whatever the section);
- tapered / bent: tapered_box or bent_box if e2 < t, else tapered_cylinder or
  bent_cylinder (the paper has no deformed sphere).

The deformation is chosen by the fitter (residual with a complexity penalty, fit.py);
`class_of` only names the result. `sample_class` draws random shapes of one class with a
margin around t (exponents never in [t - 0.15, t + 0.15]) and clearly visible
deformations, for tests and the benchmark.
"""

from __future__ import annotations

import enum

import numpy as np

from gbc_common.model import ModelClass, Superquadric


class Deformation(enum.IntEnum):
    NONE = 0
    TAPER = 1
    BEND = 2


def class_of(e1: float, e2: float, deformation: Deformation, threshold: float = 0.6) -> ModelClass:
    """The model class of a fit with these exponents and this deformation (rules above)."""
    round_section = e2 >= threshold
    if deformation == Deformation.TAPER:
        return ModelClass.TAPERED_CYLINDER if round_section else ModelClass.TAPERED_BOX
    if deformation == Deformation.BEND:
        return ModelClass.BENT_CYLINDER if round_section else ModelClass.BENT_BOX
    if e1 >= threshold:
        return ModelClass.SPHERE
    return ModelClass.CYLINDER if round_section else ModelClass.BOX


def deformation_of(model_class: ModelClass) -> Deformation:
    if model_class in (ModelClass.TAPERED_BOX, ModelClass.TAPERED_CYLINDER):
        return Deformation.TAPER
    if model_class in (ModelClass.BENT_BOX, ModelClass.BENT_CYLINDER):
        return Deformation.BEND
    return Deformation.NONE


# Exponent ranges of class samples: square below, round above the 0.6 threshold, 0.15 margin.
SQUARE = (0.1, 0.45)
ROUND = (0.75, 1.9)
SECTION_ROUND = (0.75, 1.3)  # cylinders: round-ish sections (1.9 would be a diamond prism)
TAPER_RANGE = (0.3, 0.8)  # the larger |k| of a tapered sample
BEND_RANGE = (np.radians(20.0), np.radians(60.0))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random unit quaternion (x, y, z, w), w >= 0."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def sample_class(
    model_class: ModelClass,
    rng: np.random.Generator,
    size_range: tuple[float, float] = (0.01, 0.30),
) -> Superquadric:
    """A random superquadric of `model_class`: full sizes (2 a) in `size_range`, random pose."""
    model_class = ModelClass(model_class)
    deformation = deformation_of(model_class)
    sizes = 0.5 * rng.uniform(*size_range, size=3)
    if model_class in (ModelClass.BOX, ModelClass.TAPERED_BOX, ModelClass.BENT_BOX):
        e1, e2 = rng.uniform(*SQUARE), rng.uniform(*SQUARE)
    elif model_class == ModelClass.SPHERE:
        e1, e2 = rng.uniform(*ROUND), rng.uniform(SQUARE[0], ROUND[1])
    else:
        e1, e2 = rng.uniform(*SQUARE), rng.uniform(*SECTION_ROUND)
    kx = ky = bend = 0.0
    if deformation == Deformation.TAPER:
        k = rng.uniform(*TAPER_RANGE, size=2) * rng.choice([-1.0, 1.0], size=2)
        k[rng.integers(2)] *= rng.uniform(0.0, 1.0)  # one of the two may be small
        kx, ky = float(k[0]), float(k[1])
        # A taper needs some length to show: sections at most 1.25 times the half-length.
        sizes[:2] = np.maximum(np.minimum(sizes[:2], sizes[2] / 0.8), 0.5 * size_range[0])
    elif deformation == Deformation.BEND:
        bend = float(rng.uniform(*BEND_RANGE) * rng.choice([-1.0, 1.0]))
        # A bend shows on an elongated part: z is the longest axis and the sections at most
        # 2/3 of it, which also keeps the arc radius 2 a3 / bend above the section width.
        sizes = np.sort(sizes)
        sizes[:2] = np.maximum(np.minimum(sizes[:2], sizes[2] / 1.5), 0.5 * size_range[0])
        rng.shuffle(sizes[:2])
    return Superquadric(
        a1=float(sizes[0]), a2=float(sizes[1]), a3=float(sizes[2]), e1=float(e1), e2=float(e2),
        kx=kx, ky=ky, bend=bend,
        position=rng.uniform(-0.5, 0.5, size=3),
        orientation=random_rotation(rng),
        model_class=model_class,
    )
