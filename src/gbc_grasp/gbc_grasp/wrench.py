"""Contact model: hard point contacts with Coulomb friction, linearised friction cones.

A contact at point p with OUTWARD unit surface normal n (the convention of
`gbc_common.model.Contact`) pushes INTO the object, along -n. Its friction cone of
coefficient mu is linearised by m edges

    f_j = -n + mu (cos(2 pi j / m) t1 + sin(2 pi j / m) t2),   j = 0..m-1,

whose normal component is 1 (as in GraspIt!), so a sum of edge weights is a sum of normal
forces and the Ferrari-Canny L1 metric compares grasps at unit total normal force.

The primitive wrench of an edge is (f, (p - c) x f / length): torques are taken about the
area-weighted surface centroid c of the grasped part and divided by its characteristic
length, the largest distance of the part's vertices from c (GraspIt! uses the object's
max radius the same way), so forces and torques are comparable and the result does not
depend on the mesh's units.
"""

from __future__ import annotations

import numpy as np

from gbc_common.errors import ErrorCode, GbcError


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) per normal, (K, 3) each, with t1 x t2 = n.

    Deterministic: t1 is the normal crossed with the coordinate axis it is least aligned
    with, so the cone edges of a contact do not depend on anything but its normal.
    """
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    axis = np.zeros_like(normals)
    axis[np.arange(normals.shape[0]), np.argmin(np.abs(normals), axis=1)] = 1.0
    t1 = np.cross(normals, axis)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normals, t1)
    return t1, t2


def cone_edge_forces(normals: np.ndarray, mu: float, edges: int) -> np.ndarray:
    """Edge forces (K, m, 3) of the linearised friction cones; normal component 1, inward."""
    if edges < 3:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"cone_edges must be >= 3, got {edges}")
    if not mu > 0:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"friction coefficient must be > 0, got {mu}")
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    if not np.all(lengths > 0) or not np.all(np.isfinite(lengths)):
        raise GbcError(ErrorCode.INVALID_INPUT, "contact normals must be finite and non-zero")
    normals = normals / lengths
    t1, t2 = tangent_frames(normals)
    angles = 2.0 * np.pi * np.arange(edges) / edges
    tangential = np.cos(angles)[None, :, None] * t1[:, None, :] + np.sin(angles)[
        None, :, None
    ] * t2[:, None, :]
    return -normals[:, None, :] + mu * tangential


def inside_cone_margin(normals: np.ndarray, directions: np.ndarray, mu: float, edges: int) -> np.ndarray:
    """How far inside each contact's linearised friction cone a unit force direction lies
    (K,): the least signed distance to the cone's facet planes, > 0 strictly inside.

    Two soft contacts are force-closure exactly when the segment between them lies
    strictly inside both friction cones (Nguyen 1988), so this settles a pad pair without
    a 6-D hull; it agrees with qhull on these same linearised cones."""
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    forces = cone_edge_forces(normals, mu, edges)  # (K, m, 3)
    facets = np.cross(forces, np.roll(forces, -1, axis=1))
    facets /= np.linalg.norm(facets, axis=2, keepdims=True)
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    # Orient every facet normal towards the cone's axis (-normal).
    facets *= np.sign(np.einsum("kmj,kj->km", facets, -unit))[:, :, None]
    return np.einsum("kmj,kj->km", facets, directions).min(axis=1)


def friction_cone_edges(normal: np.ndarray, mu: float, edges: int = 8) -> np.ndarray:
    """Unit directions (m, 3) of the friction cone edges of ONE contact, pointing inward.

    For markers and pictures: draw a segment from the contact point along -d * size for
    a cone that opens outside the object, or along +d * size for the force directions.
    """
    forces = cone_edge_forces(np.asarray(normal, dtype=np.float64).reshape(1, 3), mu, edges)[0]
    return forces / np.linalg.norm(forces, axis=1, keepdims=True)


def primitive_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    edges: int,
    center: np.ndarray,
    length: float,
) -> np.ndarray:
    """Primitive contact wrenches (K, m, 6): edge force and torque about `center` / `length`."""
    if not (np.isfinite(length) and length > 0):
        raise GbcError(
            ErrorCode.DEGENERATE_GEOMETRY, f"characteristic length must be > 0, got {length}"
        )
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    forces = cone_edge_forces(normals, mu, edges)
    arms = (points - np.asarray(center, dtype=np.float64)) / length
    torques = np.cross(arms[:, None, :], forces)
    return np.concatenate([forces, torques], axis=2)
