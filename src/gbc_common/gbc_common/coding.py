"""Object coding of the paper's section 5.1: one 8-vector of shape and size per part.

A part is described by its superquadric's a1 a2 a3 e1 e2 kx ky bend. The vector is
invariant to translation and rotation of the object (pose is left out), and to scale:
the sizes a1 a2 a3 of every part are divided by the largest size value in the object.

It lives in gbc_common, not in a stage, because it is a pure function of Superquadric
parameters that both the superquadric stage (which reports it) and the handle stage (which
classifies with it) need, and stages do not import each other.

Some parameters are not properties of the shape but of the frame the fit happened to
pick, so they are made canonical (the same solid must give the same code):
- turning the part upside down (z -> -z) negates kx and ky together: flipped so that
  kx + ky >= 0;
- turning it half a turn about its axis (x -> -x) negates the bending angle: |bend|;
- without bending, x and y can be exchanged (with kx, ky): ordered so that a1 >= a2;
- an undeformed superquadric with round profile and section (e1, e2 within
  ROUND_TOLERANCE of 1: an ellipsoid) has no preferred axis at all: its sizes are sorted
  so that a3 >= a1 >= a2 (the long axis is z, as for a fitted cylinder).
"""

from __future__ import annotations

import numpy as np

from gbc_common.model import SegmentedObject, Superquadric

CODING_VERSION = 2  # bump when the code of a superquadric changes (training caches record it)
# The slots of a code, in the order of Superquadric.shape_parameters.
CODE_NAMES = ("a1", "a2", "a3", "e1", "e2", "kx", "ky", "bend")
CODE_LENGTH = len(CODE_NAMES)
A1, A2, A3, E1, E2, KX, KY, BEND = range(CODE_LENGTH)
SIZE_COLUMNS = slice(A1, A3 + 1)
EXPONENT_COLUMNS = slice(E1, E2 + 1)
TAPER_COLUMNS = slice(KX, KY + 1)
ROUND_TOLERANCE = 0.2
FLAT = 1e-6  # deformations below this count as none


def superquadric_code(superquadric: Superquadric | None) -> np.ndarray:
    """The canonical 8-vector of one superquadric, sizes not yet normalised.

    A missing superquadric gives a row of NaN, so callers can tell it from a real code.
    """
    if superquadric is None:
        return np.full(CODE_LENGTH, np.nan)
    code = superquadric.shape_parameters().copy()
    if code[KX] + code[KY] < 0.0:
        code[TAPER_COLUMNS] = -code[TAPER_COLUMNS]
    code[BEND] = abs(code[BEND])
    if not np.isfinite(code).all():
        return code
    undeformed = abs(code[KX]) < FLAT and abs(code[KY]) < FLAT and code[BEND] < FLAT
    if undeformed and abs(code[E1] - 1.0) < ROUND_TOLERANCE and abs(code[E2] - 1.0) < ROUND_TOLERANCE:
        small, middle, large = np.sort(code[SIZE_COLUMNS])
        code[SIZE_COLUMNS] = (middle, small, large)
    elif code[BEND] < FLAT and code[A2] > code[A1]:
        code[[A1, A2]] = code[[A2, A1]]
        code[[KX, KY]] = code[[KY, KX]]
    return code


def normalise_sizes(codes: np.ndarray) -> np.ndarray:
    """Codes with a1 a2 a3 divided by the largest finite size among the rows.

    Rows with a non-finite or non-positive size keep NaN sizes; when no row has a usable
    size, the sizes are all NaN.
    """
    codes = np.array(codes, dtype=np.float64, copy=True).reshape(-1, CODE_LENGTH)
    sizes = codes[:, SIZE_COLUMNS]
    usable = np.isfinite(codes).all(axis=1) & (sizes > 0.0).all(axis=1)
    codes[~usable, SIZE_COLUMNS] = np.nan
    if usable.any():
        codes[usable, SIZE_COLUMNS] = sizes[usable] / sizes[usable].max()
    return codes


def object_coding(segmented: SegmentedObject) -> np.ndarray:
    """(P, 8) codes in the order of `segmented.parts`; NaN rows for parts without a fit."""
    if not segmented.parts:
        return np.zeros((0, CODE_LENGTH))
    raw = np.stack([superquadric_code(part.superquadric) for part in segmented.parts])
    return normalise_sizes(raw)
