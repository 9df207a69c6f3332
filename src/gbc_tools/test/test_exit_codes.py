"""Every command's exit status as documented: 2 for an input or parameter error (the
message names it, one line, no traceback), 1 when the pipeline answered with a failure,
0 on success."""

from __future__ import annotations

import subprocess
import sys

import pytest
import trimesh

from gbc_tools.cli import main

MISSING = "/nonexistent/object.ply"


@pytest.fixture(scope="module")
def flat(tmp_path_factory):
    """A flat square: it segments, but no grasp can be force-closure on it."""
    path = tmp_path_factory.mktemp("flat") / "flat.ply"
    trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], [[0, 1, 2], [0, 2, 3]]).export(path)
    return str(path)


def run(capsys, argv: list[str]) -> tuple[int, str]:
    code = main(argv)
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, str]:
    """Inputs of the wrong kind: a folder that is no bag, a depth file that is no image."""
    root = tmp_path_factory.mktemp("inputs")
    (root / "not_a_bag").mkdir()
    (root / "not_a_bag" / "notes.txt").write_text("no metadata.yaml here\n")
    (root / "depth.npy").write_text("not a numpy array\n")
    return {"notabag": str(root / "not_a_bag"), "depth": str(root / "depth.npy"), "tmp": str(root)}


# Every error here is found from the arguments alone, before ROS, Ray or torch starts.
INPUT_ERRORS = [
    (["segment", MISSING], MISSING), (["fit", MISSING], MISSING), (["handle", MISSING], MISSING),
    (["grasp", MISSING], MISSING), (["simulate", MISSING, "--hand", "franka_hand"], MISSING),
    (["call", MISSING], MISSING), (["hands", "no_such_hand"], "no_such_hand"),
    (["objects", "--name", "no_such_object"], "no_such_object"),
    (["bag", "record", "{tmp}/out", "--topics", "gbc/grasp", "no_such_topic"],
     "not a pipeline topic: no_such_topic; the pipeline topics are gbc/mesh, gbc/cloud"),
    (["bag", "record", "{notabag}"], "{notabag} exists"),
    (["bag", "play", "/nonexistent/bag"], "/nonexistent/bag"),
    (["bag", "play", "{notabag}"], "{notabag} is not a rosbag2 bag"),
    (["bag", "check", "/nonexistent/bag"], "/nonexistent/bag"),
    (["bag", "rebase", "{notabag}"], "{notabag} is not a rosbag2 bag"),
    (["batch", "/nonexistent/objects", "--out", "{tmp}/table"], "/nonexistent/objects"),
    (["train-handle"], "--out FILE"),
    (["view", "{depth}", "--intrinsics", "500", "500", "320", "240"], "{depth}: cannot read a depth image"),
    (["suite", "--params-file", "/nonexistent/gbc.yaml"], "/nonexistent/gbc.yaml"),
]


@pytest.mark.parametrize("argv, words", INPUT_ERRORS, ids=[" ".join(argv[:3]) for argv, _ in INPUT_ERRORS])
def test_input_errors_exit_2_naming_the_problem(capsys, files, argv, words):
    code, err = run(capsys, [a.format(**files) for a in argv])
    assert code == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert words.format(**files) in err, err


def test_a_bad_parameter_file_stops_the_suite_before_any_node_with_exit_2(tmp_path):
    """In a process of its own: the suite installs its stop handlers first."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("grasp:\n  ros__parameters:\n    grasp:\n      fingers: 50\n")
    done = subprocess.run([sys.executable, "-m", "gbc_tools.cli", "suite", "--allow-duplicate",
                           "--params-file", str(bad)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert "grasp.fingers = 50" in done.stderr and "no node started" in done.stderr, done.stderr


@pytest.mark.parametrize("argv, words", [
    (["grasp", "{flat}", "--fingers", "99"], "fingers = 99 is outside its range [3, 10]"),
    (["grasp", "{flat}", "--hand", "no_such_hand"], "unknown hand 'no_such_hand'"),
    (["simulate", "{flat}", "--hand", "none"], "validation needs a hand"),
], ids=["fingers", "hand", "simulate-none"])
def test_parameter_errors_of_the_pipeline_exit_2(capsys, flat, argv, words):
    code, err = run(capsys, [a.format(flat=flat) for a in argv])
    assert code == 2 and words in err, err


@pytest.mark.parametrize("argv, status", [
    (["grasp", "{flat}"], "DEGENERATE_GEOMETRY"),
    (["grasp", "{flat}", "--json"], None),
    (["simulate", "{flat}", "--hand", "franka_hand"], "HAND_APERTURE"),
], ids=["grasp", "grasp-json", "simulate"])
def test_pipeline_failures_exit_1(capsys, flat, argv, status):
    code, err = run(capsys, [a.format(flat=flat) for a in argv])
    assert code == 1, err
    assert status is None or status in err

