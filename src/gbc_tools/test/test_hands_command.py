"""`gbc hands`: the hands a grasp can be planned for, from their hand.yaml alone."""

from __future__ import annotations

import json
import textwrap

import pytest

from gbc_tools.cli import main

TOY_HAND = """
    name: toy_jaw
    kind: parallel_jaw
    description: a two-pad test jaw
    licence: LICENSE.txt
    urdf: toy_jaw.urdf
    wrist_link: base
    tcp: {xyz: [0, 0, 0.1]}
    approach_axis: [0, 0, 1]
    closing_axis: [0, 1, 0]
    aperture: [0.0, 0.08]
    actuated_joints: [slide]
    fingers:
      - {name: left, tip_link: left, pad_point: [0, 0, 0], pad_normal: [0, 1, 0], pad_radius: 0.01}
      - {name: right, tip_link: right, pad_point: [0, 0, 0], pad_normal: [0, -1, 0], pad_radius: 0.01}
    postures:
      open: {slide: 0.04}
      closed: {slide: 0.0}
    max_finger_force: 70
"""


@pytest.fixture
def toy_hand_path(tmp_path, monkeypatch):
    folder = tmp_path / "hands" / "toy_jaw"
    folder.mkdir(parents=True)
    (folder / "hand.yaml").write_text(textwrap.dedent(TOY_HAND))
    (folder / "toy_jaw.urdf").write_text("<robot name='toy_jaw'/>\n")  # only its existence is read
    (folder / "LICENSE.txt").write_text("test licence\n")
    monkeypatch.setenv("GBC_HAND_PATH", str(tmp_path / "hands"))
    return folder


def _hands(capsys, *arguments):
    code = main(["hands", "--json", *arguments])
    return code, json.loads(capsys.readouterr().out)["hands"]


def test_each_hand_has_kind_fingers_dof_description_and_licence(capsys, toy_hand_path):
    code, rows = _hands(capsys, "none", "toy_jaw")
    assert code == 0
    none, toy = rows
    assert none["name"] == "none" and none["kind"] == "point_contacts" and none["actuated_dof"] == 0
    assert toy == {
        "name": "toy_jaw",
        "kind": "parallel_jaw",
        "fingers": 2,
        "actuated_dof": 1,
        "description": "a two-pad test jaw",
        "licence": str(toy_hand_path / "LICENSE.txt"),
        "directory": str(toy_hand_path),
    }


def test_the_listing_starts_with_none_and_names_the_shipped_hands(capsys):
    code, rows = _hands(capsys)
    names = [row["name"] for row in rows]
    assert names[0] == "none"
    assert {"franka_hand", "robotiq_2f85", "barrett_bh282", "allegro_right"} <= set(names)
    assert code == 0, [row.get("error") for row in rows if "error" in row]
    assert all(row["licence"] for row in rows[1:]), "every shipped hand names its licence file"


def test_a_broken_description_is_listed_and_exits_2(capsys, toy_hand_path):
    (toy_hand_path / "hand.yaml").write_text("name: toy_jaw\n")
    code, rows = _hands(capsys, "toy_jaw")
    assert code == 2 and "missing keys" in rows[0]["error"]


def test_an_unknown_hand_exits_2_naming_the_known_ones(capsys):
    assert main(["hands", "no_such_hand"]) == 2
    error = capsys.readouterr().err
    assert "unknown hand 'no_such_hand'" in error and "franka_hand" in error
