"""Pathological inputs for the time-budget tests, built procedurally and seeded.

- `fragmented_mug_mesh`: the library mug plus 500 tiny floating tetrahedra (502 parts: a
  scan full of floaters), from the hostile corpus (gbc_objects.hostile);
- `random_triangle_mesh`: 3,922 independent random triangles with corners uniform in the
  unit box (one part per face).
"""

from __future__ import annotations

import numpy as np
import pytest

from gbc_common.model import ObjectMesh


def random_triangles(count: int = 3922, seed: int = 0) -> ObjectMesh:
    """`count` independent triangles with corners uniform in the unit box."""
    rng = np.random.default_rng(seed)
    vertices = rng.uniform(0.0, 1.0, (3 * count, 3))
    faces = np.arange(3 * count).reshape(count, 3)
    return ObjectMesh(vertices, faces, object_id="random_triangles")


@pytest.fixture(scope="session")
def fragmented_mug_mesh() -> ObjectMesh:
    from gbc_objects.hostile import fragmented_mug

    return fragmented_mug(500, seed=0)


@pytest.fixture(scope="session")
def random_triangle_mesh() -> ObjectMesh:
    return random_triangles()
