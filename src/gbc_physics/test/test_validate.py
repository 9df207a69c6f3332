"""Re-ranking by simulated success, and the convex-piece cache."""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh

from gbc_physics import SimulationParams, Simulator, convex
from gbc_physics.convex import DecompositionSettings, convex_pieces


def test_validation_reranks_by_held_share(box, pinch, half):
    grasps = [pinch(opening=0.04), pinch(sideways=0.045), pinch()]  # air, one face, a pinch
    for rank, grasp in enumerate(grasps):
        grasp.id = f"box/{rank}"
        grasp.grasp_quality = grasp.epsilon = 0.1 * (3 - rank)
    validation = Simulator().validate(box, grasps, SimulationParams())
    assert validation.simulated == validation.offered == 3
    shares = [g.grasp_quality for g in validation.grasps]
    assert shares == sorted(shares, reverse=True)
    assert shares[0] == 1.0 and validation.trials[0].held
    assert validation.grasps[0].grasp_posture.positions == [half[1]]  # the pinch came first
    assert [g.id for g in validation.grasps] == ["box/0", "box/1", "box/2"]
    assert all(0.0 <= s <= 1.0 for s in shares)


def test_the_budget_stops_after_the_first_trial(box, pinch):
    grasps = [pinch(), pinch(opening=0.04)]
    validation = Simulator().validate(box, grasps, SimulationParams(), budget=1e-6)
    assert validation.simulated == 1 and validation.offered == 2
    assert len(validation.grasps) == 1


def test_pieces_are_cached_on_disk_and_read_without_pickle(box, tmp_path, monkeypatch, half):
    monkeypatch.setenv("GBC_CACHE", str(tmp_path))
    monkeypatch.setattr(convex, "_memory", {})
    settings = DecompositionSettings(seed=1)
    pieces = convex_pieces(box.vertices, box.faces, settings)
    files = list((tmp_path / "convex").glob("*.npz"))
    assert len(files) == 1
    with np.load(files[0], allow_pickle=False) as stored:
        assert int(stored["count"]) == len(pieces)
    monkeypatch.setattr(convex, "_memory", {})
    calls = []
    monkeypatch.setattr(convex, "_decompose", lambda *a: calls.append(a) or [])
    again = convex_pieces(box.vertices, box.faces, settings)
    assert not calls
    assert all(np.array_equal(a, b) for a, b in zip(pieces, again, strict=True))
    # Every piece lies on the box: the decomposition of a convex box is the box.
    hull = trimesh.Trimesh(np.concatenate(again)).convex_hull
    assert abs(hull.volume - float(np.prod(2 * half))) < 0.05 * float(np.prod(2 * half))


def test_a_damaged_cache_entry_is_recomputed(box, tmp_path, monkeypatch):
    monkeypatch.setenv("GBC_CACHE", str(tmp_path))
    monkeypatch.setattr(convex, "_memory", {})
    settings = DecompositionSettings(seed=2)
    key = convex.content_key(box.vertices, box.faces, settings)
    (tmp_path / "convex").mkdir(parents=True)
    (tmp_path / "convex" / f"{key}.npz").write_bytes(b"not an npz")
    pieces = convex_pieces(box.vertices, box.faces, settings)
    assert pieces and all(p.shape[1] == 3 for p in pieces)


def test_the_scene_is_reused_for_one_object_and_params(box):
    simulator = Simulator()
    from gbc_hands.catalog import load_hand

    hand = load_hand("franka_hand")
    first = simulator.scene(box, hand, SimulationParams())
    assert simulator.scene(box, hand, SimulationParams(seed=5)) is first
    assert simulator.scene(box, hand, dataclasses.replace(SimulationParams(), friction=0.8)) is not first
