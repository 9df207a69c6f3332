"""The squeeze a position-controlled hand applies once its pads touch: balanced forces.

Driving every pad the same depth past its contact saturates every finger at its force
limit, and forces of equal size along the contact normals rarely sum to zero: three
fingers pressing against one thumb push the object toward the thumb until it slides out
(a thin spoon handle, a knife). The squeeze here asks each pad for a share of an internal
force of the grasp instead, found by a linear programme: forces in the friction cones
(`FRICTION_SHARE` of mu, so the grip does not start at the edge of slipping) whose net
force and torque on the object are zero, every normal component between t and the
finger's force limit, t as large as it goes. The joint targets that make those pad
forces are the grasp posture plus the actuators' compliance times J^T f: a position
servo pressed against a surface that stops the pad pushes with its gain times the error.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

CONE_EDGES = 8
FRICTION_SHARE = 0.9  # of mu: the internal force keeps a margin to the cone's edge
MIN_FORCE_SHARE = 0.02  # of the force limit: a smaller t is no squeeze (the contacts cannot oppose)


def _cone_edges(normals: np.ndarray, mu: float) -> np.ndarray:
    """(n, CONE_EDGES, 3) edges of the linearised cones of forces pressing into the object
    (`normals` outward), each with unit normal component."""
    inward = -normals / np.linalg.norm(normals, axis=1, keepdims=True)
    helper = np.where(np.abs(inward[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    first = np.cross(inward, helper)
    first /= np.linalg.norm(first, axis=1, keepdims=True)
    second = np.cross(inward, first)
    angles = 2.0 * np.pi * np.arange(CONE_EDGES) / CONE_EDGES
    tangents = (np.cos(angles)[None, :, None] * first[:, None, :]
                + np.sin(angles)[None, :, None] * second[:, None, :])
    return inward[:, None, :] + mu * tangents


def balanced_forces(points: np.ndarray, normals: np.ndarray, friction: float, limit: float
                    ) -> np.ndarray | None:
    """Forces (n, 3) the pads exert on the object at `points` (outward `normals`), with zero
    net force and torque, inside FRICTION_SHARE * `friction` cones, normal components in
    [t, `limit`] with the largest t; None when t would be below MIN_FORCE_SHARE * limit."""
    count = len(points)
    if count < 2 or not limit > 0:
        return None
    edges = _cone_edges(np.asarray(normals, dtype=np.float64), FRICTION_SHARE * friction)
    offsets = points - points.mean(axis=0)
    scale = max(float(np.linalg.norm(offsets, axis=1).max()), 1e-9)  # torques in force units
    torques = np.cross(offsets[:, None, :] / scale, edges)
    weights = count * CONE_EDGES  # then t
    equalities = np.zeros((6, weights + 1))
    equalities[:3, :-1] = edges.reshape(-1, 3).T
    equalities[3:, :-1] = torques.reshape(-1, 3).T
    bounds_rows = np.zeros((2 * count, weights + 1))
    bounds = np.zeros(2 * count)
    for contact in range(count):
        columns = slice(contact * CONE_EDGES, (contact + 1) * CONE_EDGES)
        bounds_rows[contact, columns] = -1.0  # t - normal <= 0
        bounds_rows[contact, -1] = 1.0
        bounds_rows[count + contact, columns] = 1.0  # normal <= limit
        bounds[count + contact] = limit
    objective = np.zeros(weights + 1)
    objective[-1] = -1.0
    solution = linprog(objective, A_ub=bounds_rows, b_ub=bounds, A_eq=equalities, b_eq=np.zeros(6),
                       bounds=(0.0, None), method="highs")
    if not solution.success or solution.x[-1] < MIN_FORCE_SHARE * limit:
        return None
    lambdas = solution.x[:-1].reshape(count, CONE_EDGES)
    return np.einsum("ck,ckj->cj", lambdas, edges)
