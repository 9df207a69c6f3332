"""Object coding of paper section 5.1: one 8-vector per part for the handle classifier.

Row i is part i of `segmented.parts` (in that order): (a1, a2, a3, e1, e2, kx, ky, bend)
of its superquadric, brought to a canonical form so that the same shape always gives the
same code:

- pose is dropped (the code is invariant to translation and rotation of the object);
- the sizes of all parts are divided by the largest size value in the object (a1, a2, a3
  over all parts), so the code is also scale invariant;
- bend >= 0: a half turn about z maps (x, y) to (-x, -y) and flips the bend's sign,
  leaving kx, ky unchanged;
- kx + ky >= 0 (then kx >= 0 on ties): a half turn about x maps (y, z) to (-y, -z) and
  flips both tapers, leaving the bend unchanged (the arc is symmetric in z);
- a1 >= a2 when there is no bend: a quarter turn about z swaps (a1, kx) with (a2, ky).
  With a bend, a1 stays the size in the bending plane (the swap would move the plane).

All three are proper rotations of the part, so the canonical shape is the same surface.
"""

from __future__ import annotations

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import SegmentedObject, Superquadric

CODE_LENGTH = 8


def canonical_shape(sq: Superquadric) -> np.ndarray:
    """The 8 shape parameters in the canonical form above (sizes not yet normalised)."""
    a1, a2, a3, e1, e2, kx, ky, bend = sq.shape_parameters()
    if bend < 0:
        bend = -bend
    if kx + ky < 0 or (kx + ky == 0 and kx < 0):
        kx, ky = -kx, -ky
    if bend == 0 and a2 > a1:
        a1, a2, kx, ky = a2, a1, ky, kx
    return np.array([a1, a2, a3, e1, e2, kx, ky, bend], dtype=np.float64)


def object_coding(segmented: SegmentedObject) -> np.ndarray:
    """(P, 8) code of the object: canonical shapes, sizes over the object's largest size.

    Raises INVALID_INPUT when a part has no superquadric (run fit_parts first).
    """
    rows = []
    for part in segmented.parts:
        if part.superquadric is None:
            raise GbcError(
                ErrorCode.INVALID_INPUT,
                f"part {part.label} has no superquadric; fit the parts before coding the object",
            )
        rows.append(canonical_shape(part.superquadric))
    if not rows:
        return np.zeros((0, CODE_LENGTH))
    code = np.array(rows)
    largest = float(code[:, :3].max())
    if not np.isfinite(largest) or largest <= 0:
        raise GbcError(ErrorCode.DEGENERATE_GEOMETRY, "all superquadric sizes are zero")
    code[:, :3] /= largest
    return np.nan_to_num(code, nan=0.0, posinf=0.0, neginf=0.0)
