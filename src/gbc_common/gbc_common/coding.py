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
CODE_LENGTH = 8
CODE_NAMES = ("a1", "a2", "a3", "e1", "e2", "kx", "ky", "bend")
SIZE_COLUMNS = slice(0, 3)
ROUND_TOLERANCE = 0.2
FLAT = 1e-6  # deformations below this count as none


def superquadric_code(superquadric: Superquadric | None) -> np.ndarray:
    """The canonical 8-vector of one superquadric, sizes not yet normalised.

    A missing superquadric gives a row of NaN, so callers can tell it from a real code.
    """
    if superquadric is None:
        return np.full(CODE_LENGTH, np.nan)
    code = superquadric.shape_parameters().copy()
    if code[5] + code[6] < 0.0:
        code[5:7] = -code[5:7]
    code[7] = abs(code[7])
    if not np.isfinite(code).all():
        return code
    undeformed = abs(code[5]) < FLAT and abs(code[6]) < FLAT and code[7] < FLAT
    if undeformed and abs(code[3] - 1.0) < ROUND_TOLERANCE and abs(code[4] - 1.0) < ROUND_TOLERANCE:
        small, middle, large = np.sort(code[:3])
        code[:3] = (middle, small, large)
    elif code[7] < FLAT and code[1] > code[0]:
        code[[0, 1]] = code[[1, 0]]
        code[[5, 6]] = code[[6, 5]]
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
