"""Soft-finger contacts for pads: friction cone plus torsional friction about the normal.

Two hard point contacts can never be force-closure (nothing resists torque about the
line through them); a parallel jaw's pads can, because a pad pressed with normal force
f resists a torque up to mu_t f about the contact normal. With a uniformly pressed disc
of radius r, mu_t = (2/3) mu r (Howe and Cutkosky; `FingerSpec.torsional_friction`).
The linearisation keeps an INNER approximation of the elliptic limit surface
(f_t / mu)^2 + (tau / mu_t)^2 <= f_n^2: the m cone edges (no torsion) and the pure
normal force with +-mu_t torsion, all on its boundary, so a force-closure verdict on
these wrenches holds for the real contact.
"""

from __future__ import annotations

import numpy as np

from gbc_grasp.wrench import primitive_wrenches


def soft_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    edges: int,
    center: np.ndarray,
    length: float,
    torsion: float,
) -> np.ndarray:
    """Primitive wrenches (K, m + 2, 6) of soft contacts: m edges, then normal +- torsion."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    cone = primitive_wrenches(points, normals, mu, edges, center, length)
    inward = -normals
    arm_torque = np.cross((points - center) / length, inward)
    twist = torsion / length * inward
    plus = np.concatenate([inward, arm_torque + twist], axis=1)
    minus = np.concatenate([inward, arm_torque - twist], axis=1)
    return np.concatenate([cone, plus[:, None], minus[:, None]], axis=1)
