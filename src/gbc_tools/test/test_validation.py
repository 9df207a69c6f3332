"""The physics check through the pipeline and `gbc simulate`: re-ranked by held share,
a failure Status or a one-line error for bad input."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from gbc_common.errors import ErrorCode
from gbc_common.meshio import load_mesh
from gbc_common.model import ObjectMesh
from gbc_objects import make_object
from gbc_tools.cli import main
from gbc_tools.pipeline import PipelineConfig, run_pipeline


@pytest.fixture(scope="module")
def hammer_file(tmp_path_factory) -> str:
    """The library's hammer as a PLY file named hammer.ply (ids "hammer/<rank>")."""
    import trimesh

    mesh = make_object("hammer", seed=0).mesh
    path = tmp_path_factory.mktemp("meshes") / "hammer.ply"
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(path)
    return str(path)


def _config(hand: str, budget: float = 0.5) -> PipelineConfig:
    config = PipelineConfig()
    config.grasp = dataclasses.replace(config.grasp, hand=hand, hand_grasps=3, time_budget=5.0)
    config.validation = config.validation.replace(enabled=True, budget=budget)
    return config


def test_validated_grasps_are_ranked_by_held_share(tmp_path, monkeypatch, hammer_file):
    monkeypatch.setenv("GBC_CACHE", str(tmp_path))
    result = run_pipeline(load_mesh(hammer_file), _config("franka_hand"))
    status = result.status
    assert status.success, status.message
    qualities = [g.grasp_quality for g in result.grasps]
    assert qualities and all(0.0 <= q <= 1.0 for q in qualities)
    assert qualities == sorted(qualities, reverse=True)
    assert [g.id for g in result.grasps] == [f"hammer/{rank}" for rank in range(len(qualities))]
    checked = result.validation
    assert checked.validation.simulated == len(qualities) <= checked.validation.offered
    assert sorted(checked.planner_ranks) == list(range(len(qualities)))  # a prefix of the plan
    assert status.timings["validation"] > 0 and "grasp" in status.timings
    offered = checked.validation.offered
    assert f"validated {len(qualities)} of {offered} grasps in the budget" in status.message


def test_validation_with_point_contacts_fails_before_any_work():
    tetrahedron = ObjectMesh(np.eye(4, 3) * 0.05, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    result = run_pipeline(tetrahedron, _config("none"))
    status = result.status
    assert not status.success and status.code is ErrorCode.INVALID_PARAMETER
    assert status.stage == "validation" and "validation needs a hand" in status.message
    assert "segmentation" not in status.timings and result.grasps == []


def test_simulate_reports_every_grasp_and_draws_the_best_trial(capsys, tmp_path, monkeypatch, hammer_file):
    monkeypatch.setenv("GBC_CACHE", str(tmp_path))
    png, gif = tmp_path / "sim.png", tmp_path / "sim.gif"
    code = main(["simulate", hammer_file, "--hand", "franka_hand", "--hand-grasps", "2",
                 "--time-budget", "5", "--json", "--png", str(png), "--gif", str(gif)])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["success"], payload["message"]
    assert payload["simulated"] == payload["offered"] == len(payload["grasps"]) == 2
    assert payload["params"]["friction"] == 0.5 and payload["params"]["density"] == 1000.0
    assert payload["decomposition_time"] >= 0 and payload["hand_name"] == "franka_hand"
    for rank, row in enumerate(payload["grasps"]):
        assert row["rank"] == rank and row["id"] == f"hammer/{rank}"
        assert [t["name"] for t in row["tests"]] == ["lift_shake", "gravity+x", "gravity-x", "gravity+y",
                                                     "gravity-y", "gravity+z", "gravity-z"]
        assert row["held_share"] == sum(t["held"] for t in row["tests"]) / 7
        assert row["simulated_time"] > 3.0 and row["wall_time"] > 0
        assert row["displacement"] >= 0 and row["fingers_after_squeeze"] >= 0
    assert sorted(row["planner_rank"] for row in payload["grasps"]) == [0, 1]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and gif.read_bytes()[:6] == b"GIF89a"


@pytest.mark.parametrize(("arguments", "message"), [
    (["--hand", "none"], "validation needs a hand"),
    (["--hand", "no_such_hand"], "unknown hand 'no_such_hand'"),
    (["--hand", "franka_hand", "--budget", "0"], "budget"),
])
def test_simulate_bad_input_is_one_line_and_exit_2(capsys, arguments, message, hammer_file):
    assert main(["simulate", hammer_file, *arguments]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("gbc simulate: error [INVALID_PARAMETER]") and message in error
    assert len(error.splitlines()) == 1


def test_simulate_a_missing_file_is_one_line_and_exit_2(capsys, tmp_path):
    assert main(["simulate", str(tmp_path / "missing.ply"), "--hand", "franka_hand"]) == 2
    error = capsys.readouterr().err.strip()
    assert "gbc simulate: error [INVALID_INPUT]" in error and "not found" in error
