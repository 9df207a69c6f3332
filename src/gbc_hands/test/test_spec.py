"""Hand descriptions: bad YAML is refused with a message naming the problem."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from gbc_common.errors import ErrorCode, GbcError
from gbc_hands import hand_names, load_hand, resolve_hand
from gbc_hands.kinematics import HandModel
from gbc_hands.spec import load_hand_spec


def _copy(tmp_path: Path, name: str = "franka_hand") -> tuple[Path, dict]:
    source = resolve_hand(name).parent
    target = tmp_path / name
    shutil.copytree(source, target)
    path = target / "hand.yaml"
    return path, yaml.safe_load(path.read_text())


def _refused(path: Path, data: dict) -> str:
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(GbcError) as raised:
        HandModel(load_hand_spec(path))
    assert raised.value.code == ErrorCode.INVALID_PARAMETER
    return str(raised.value)


def test_the_four_real_hands_are_shipped() -> None:
    assert {"franka_hand", "robotiq_2f85", "barrett_bh282", "allegro_right"} <= set(hand_names())
    kinds = {name: load_hand(name).spec.kind for name in hand_names()}
    assert kinds["franka_hand"] == "parallel_jaw" and kinds["allegro_right"] == "multi_finger"
    for name in hand_names():
        folder = resolve_hand(name).parent
        spec = load_hand(name).spec
        assert (folder / spec.licence).is_file() and (folder / spec.provenance).is_file()


def test_a_wrong_link_name_is_refused_naming_it(tmp_path: Path) -> None:
    path, data = _copy(tmp_path)
    data["fingers"][0]["tip_link"] = "no_such_link"
    assert "no_such_link" in _refused(path, data)


def test_a_posture_outside_the_joint_limits_is_refused(tmp_path: Path) -> None:
    path, data = _copy(tmp_path)
    joint = data["actuated_joints"][0]
    data["postures"]["open"][joint] = 5.0
    message = _refused(path, data)
    assert "open" in message and "limits" in message


def test_a_wrong_joint_name_and_a_missing_key_are_refused(tmp_path: Path) -> None:
    path, data = _copy(tmp_path)
    data["actuated_joints"] = ["no_such_joint"]
    data["postures"] = {"open": {"no_such_joint": 0.0}, "closed": {"no_such_joint": 0.0}}
    assert "no_such_joint" in _refused(path, data)
    del data["wrist_link"]
    assert "wrist_link" in _refused(path, data)


def test_an_unknown_hand_name_lists_the_known_ones() -> None:
    with pytest.raises(GbcError) as raised:
        load_hand("no_such_hand")
    assert raised.value.code == ErrorCode.INVALID_PARAMETER
    assert "franka_hand" in str(raised.value) and "none" in str(raised.value)


def test_a_least_grip_above_the_force_limit_is_refused(tmp_path: Path) -> None:
    path, data = _copy(tmp_path, "robotiq_2f85")
    data["min_finger_force"] = data["max_finger_force"] + 1.0
    assert "min_finger_force" in _refused(path, data)
