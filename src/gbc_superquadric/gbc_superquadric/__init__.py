"""Superquadric fitting with tapering and bending for every part, and the object coding (paper sections 4.2, 5.1)."""
