"""The handle feature driver's matching and the `gbc handle` command on a real mesh."""

import argparse
import json

import numpy as np
import pytest

from gbc_common.meshio import load_labelled
from gbc_common.metrics import face_iou
from gbc_objects.catalog import default_shared_directory
from gbc_tools.archetypes import build_variation
from gbc_tools.commands import handle as handle_command
from gbc_tools.handle_data import ground_truth_segmentation, match_two_parts

MUG = default_shared_directory() / "metaworld_mug.npz"


def test_face_iou():
    a = np.array([True, True, False, False])
    assert face_iou(a, np.array([True, False, True, False])) == pytest.approx(1 / 3)
    assert face_iou(a, a) == 1.0 and face_iou(~a & a, ~a & a) == 0.0


def test_ground_truth_split_matches_itself_and_a_swapped_split_still_finds_the_handle():
    labelled = build_variation(0, 0, seed=0)  # mug: body 0, handle 1
    truth = ground_truth_segmentation(labelled)
    assert match_two_parts(truth, labelled) == 1
    swapped = ground_truth_segmentation(labelled)
    swapped.face_labels = 1 - swapped.face_labels
    assert match_two_parts(swapped, labelled) == 0
    half = ground_truth_segmentation(labelled)
    half.face_labels = (np.arange(len(half.face_labels)) % 2).astype(np.int64)
    assert match_two_parts(half, labelled) is None


@pytest.mark.skipif(not MUG.is_file(), reason="shared meshes not present")
def test_handle_command_json(capsys, tmp_path):
    png = tmp_path / "mug.png"
    parser = argparse.ArgumentParser()
    handle_command.register(parser.add_subparsers())
    args = parser.parse_args(["handle", str(MUG), "--json", "--png", str(png)])
    assert args.func(args) == 0
    payload = json.loads(capsys.readouterr().out)
    labels = np.array(payload["face_labels"])
    assert labels.shape == (load_labelled(MUG).mesh.face_count,)
    assert payload["handle_part"] in set(labels.tolist())
    scores = {part["label"]: part["score"] for part in payload["parts"]}
    assert scores[payload["handle_part"]] == max(scores.values())
    assert all(0.0 <= s <= 1.0 for s in scores.values()) and payload["time_s"] > 0
    assert png.stat().st_size > 0


def test_train_handle_is_deterministic_and_check_tells_other_weights_apart(tmp_path, capsys):
    from gbc_handle.dataset import SHIPPED_FEATURES
    from gbc_handle.model import load_model
    from gbc_tools.cli import main

    if not SHIPPED_FEATURES.is_file():
        pytest.skip("no shipped training features")
    quick = ["train-handle", "--epochs", "20", "--members", "2", "--json"]
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    assert main([*quick, "--out", str(first)]) == 0
    assert main([*quick, "--out", str(second)]) == 0
    assert first.read_bytes() == second.read_bytes()
    model = load_model(first)
    assert model.metadata["train_config"]["members"] == 2
    assert model.hidden_units == 2 * model.metadata["train_config"]["hidden_units"]
    capsys.readouterr()
    assert main([*quick, "--check"]) == 1  # 20 epochs are not the shipped training
    assert json.loads(capsys.readouterr().out)["identical_to_shipped"] is False
