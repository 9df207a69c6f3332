"""Superquadric fitting with tapering and bending for every part, and the object coding
(paper sections 4.2, 5.1). A plain library: no rclpy, no other stage package."""

from gbc_common.coding import object_coding  # the one coding, shared with gbc_handle
from gbc_superquadric.fit import fit_parts, fit_superquadric
from gbc_superquadric.mesh import superquadric_mesh, surface_points
from gbc_superquadric.model import inside_outside
from gbc_superquadric.params import FitParams

__all__ = [
    "FitParams",
    "fit_parts",
    "fit_superquadric",
    "inside_outside",
    "object_coding",
    "superquadric_mesh",
    "surface_points",
]
