"""The training set file: its arrays and metadata round-trip."""

import numpy as np

from gbc_handle.dataset import TrainingSet, load_training_set


def test_training_set_file_round_trips(tmp_path):
    rng = np.random.default_rng(0)
    data = TrainingSet(
        pairs=rng.random((4, 2, 8)), first_is_handle=np.array([1.0, 0, 1, 0]),
        archetype=np.arange(4), variation=np.zeros(4, int), segmented_parts=np.full(4, 2),
        ground_truth_fallback=np.array([False, True, False, False]),
        model_classes=np.ones((4, 2), int), metadata={"data_seed": 0, "data_version": "x"},
    )
    loaded = load_training_set(data.save(tmp_path / "f.npz"))
    np.testing.assert_array_equal(loaded.pairs, data.pairs)
    np.testing.assert_array_equal(loaded.ground_truth_fallback, data.ground_truth_fallback)
    assert loaded.metadata == data.metadata and len(loaded) == 4
