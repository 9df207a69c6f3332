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


@pytest.mark.parametrize("argv", [
    ["segment", MISSING], ["fit", MISSING], ["handle", MISSING], ["grasp", MISSING],
    ["simulate", MISSING, "--hand", "franka_hand"], ["call", MISSING],
    ["hands", "no_such_hand"], ["objects", "--name", "no_such_object"],
    ["bag", "play", "/nonexistent/bag"], ["bag", "check", "/nonexistent/bag"],
], ids=lambda argv: " ".join(argv[:2]))
def test_input_errors_exit_2_naming_the_problem(capsys, argv):
    if argv[0] == "bag":  # it starts rclpy: in a process of its own
        done = subprocess.run([sys.executable, "-m", "gbc_tools.cli", *argv], capture_output=True, text=True,
                              timeout=120)
        code, err = done.returncode, done.stderr
    else:
        code, err = run(capsys, argv)
    assert code == 2, err
    assert "Traceback" not in err and err.count("\n") == 1
    assert any(word in err for word in ("/nonexistent", "no_such")), err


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

