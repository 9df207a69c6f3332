"""Training archetypes: two labelled parts each, the handle among them, seeded variations."""

import numpy as np
import pytest

from gbc_tools.archetypes import ARCHETYPES, VARIATIONS, build_variation, variation_sample


@pytest.mark.parametrize("index", range(len(ARCHETYPES)))
def test_every_archetype_builds_two_labelled_parts(index):
    mesh = build_variation(index, 0, seed=0)
    assert len(mesh.part_names) == 2
    assert mesh.handle_parts == [ARCHETYPES[index].handle]
    assert set(np.unique(mesh.face_part)) == {0, 1}  # both parts keep faces after the union
    assert 0 < mesh.handle_face_mask().sum() < mesh.mesh.face_count


def test_variations_are_seeded_and_different():
    assert VARIATIONS == 72 and len(ARCHETYPES) == 12
    first = build_variation(0, 5, seed=3)
    again = build_variation(0, 5, seed=3)
    np.testing.assert_array_equal(first.mesh.vertices, again.mesh.vertices)
    samples = [variation_sample(0, v, seed=3) for v in range(10)]
    assert len({tuple(sorted(s.items())) for s in samples}) == 10
    assert variation_sample(0, 5, seed=3) != variation_sample(0, 5, seed=4)
