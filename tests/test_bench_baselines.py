"""The physics benchmark's baselines run on a plain object: a broken baseline would
otherwise only show as a 0 % row after a 25-minute benchmark (its failures are rows)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from gbc_grasp.params import GraspParams
from gbc_hands import load_hand
from gbc_objects import make_object
from gbc_tools.pipeline import run_pipeline

_PATH = Path(__file__).resolve().parents[1] / "bench" / "physics_baselines.py"


@pytest.fixture(scope="module")
def baselines():
    spec = importlib.util.spec_from_file_location("physics_baselines", _PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def mug():
    result = run_pipeline(make_object("mug", seed=0).mesh, until="handle")
    assert result.status.success
    return result.segmented


def test_the_dexnet_baseline_poses_the_jaw_on_a_force_closure_pair(baselines) -> None:
    hand = load_hand("franka_hand")
    params = GraspParams(hand="franka_hand", seed=0)
    hammer = make_object("hammer", seed=0).mesh
    grasp = baselines.dexnet_jaw_grasp(hand, hammer, params, budget=30.0)
    assert len(grasp.contacts) == 2 and grasp.hand_name == "franka_hand" and grasp.epsilon > 0
    assert grasp.force_closure


@pytest.mark.parametrize("name", ["franka_hand", "allegro_right"])
def test_the_ik_only_baseline_puts_its_contacts_on_the_handle(baselines, mug, name: str) -> None:
    grasp = baselines.ik_only_grasp(load_hand(name), mug, GraspParams(hand=name, seed=0))
    faces = np.array([c.face for c in grasp.contacts])
    assert np.all(mug.face_labels[faces] == mug.handle_part)


def test_the_whole_object_baseline_is_one_part(baselines, mug) -> None:
    whole = baselines.whole_object(mug.mesh)
    assert len(whole.parts) == 1 and np.all(whole.face_labels == whole.handle_part)
