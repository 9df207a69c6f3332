"""The finger force a grasp needs: the LP's force solution against the object's weight.

Every primitive wrench has unit normal force (`gbc_grasp.wrench`), so weights lambda of
contact i's primitives sum to that contact's normal force. The LP finds the smallest
largest normal force that balances the weight m g at the object's centre of mass along
each of the six axis directions of its frame at once (the planner does not know how the
arm will turn the object): minimise s subject to sum lambda_d w = -w_d for every
direction d, sum_{k in i} lambda_{d,k} <= s, lambda >= 0 (HiGHS). A force-closure grasp
balances every wrench, so the LP is feasible for it.

The weight is the grasp's payload: `grasp.payload_mass` when set, else the object's
volume times `grasp.payload_density` (a closed mesh's enclosed volume; an open one's
convex hull, which bounds it from above).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.optimize import linprog
from scipy.spatial import QhullError

from gbc_common.model import ObjectMesh

GRAVITY = 9.81  # m/s^2
GRAVITY_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3)])  # the physics check's six


@dataclass(frozen=True)
class Payload:
    mass: float  # kg
    center_of_mass: np.ndarray  # (3,) in the mesh's frame


def object_payload(mesh: ObjectMesh, density: float) -> Payload:
    """The object's mass at `density` and its centre of mass (see the module's doc)."""
    solid = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    if not solid.is_watertight:
        try:
            solid = solid.convex_hull
        except QhullError:  # flat or degenerate: no volume to weigh
            return Payload(0.0, mesh.vertices.mean(axis=0))
    volume = abs(float(solid.volume))  # negative: wound inwards, the same solid
    if not volume > 0:
        return Payload(0.0, mesh.vertices.mean(axis=0))
    return Payload(density * volume, np.asarray(solid.center_mass, dtype=np.float64))


def required_normal_force(
    wrenches: np.ndarray, payload: Payload, center: np.ndarray, length: float
) -> float:
    """Smallest max normal force (N) over contacts that holds the payload against gravity
    along any of the six axis directions; inf if none does.

    `wrenches` (n, k, 6): per contact its primitive wrenches (torques about `center`,
    divided by `length`, as `primitive_wrenches` builds them).
    """
    contacts, per_contact, _ = wrenches.shape
    count = contacts * per_contact
    directions = len(GRAVITY_DIRECTIONS)
    lever = (payload.center_of_mass - center) / length
    # Variables: lambda for each direction (count each), then s.
    size = directions * count + 1
    cost = np.zeros(size)
    cost[-1] = 1.0
    a_eq = np.zeros((6 * directions, size))
    b_eq = np.zeros(6 * directions)
    a_ub = np.zeros((contacts * directions, size))
    basis = wrenches.reshape(count, 6).T
    for d, direction in enumerate(GRAVITY_DIRECTIONS):
        force = payload.mass * GRAVITY * direction
        a_eq[6 * d:6 * d + 6, d * count:(d + 1) * count] = basis
        b_eq[6 * d:6 * d + 6] = -np.concatenate([force, np.cross(lever, force)])
        for i in range(contacts):
            a_ub[d * contacts + i, d * count + i * per_contact:d * count + (i + 1) * per_contact] = 1.0
    a_ub[:, -1] = -1.0
    result = linprog(cost, A_ub=a_ub, b_ub=np.zeros(len(a_ub)), A_eq=a_eq, b_eq=b_eq,
                     bounds=[(0.0, None)] * size, method="highs")
    return float(result.x[-1]) if result.status == 0 else float("inf")
