"""A hand's grasp description: the small YAML beside its URDF (schema in docs/hands.md).

`load_hand_spec(path)` reads and checks the YAML alone (types, ranges, unit vectors);
`gbc_hands.kinematics.HandModel` then checks every link and joint name against the URDF.
Every problem raises GbcError(INVALID_PARAMETER) naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gbc_common.errors import ErrorCode, GbcError

KINDS = ("parallel_jaw", "multi_finger")
REQUIRED_KEYS = (
    "name", "kind", "urdf", "wrist_link", "tcp", "approach_axis", "actuated_joints",
    "fingers", "postures", "max_finger_force",
)
OPTIONAL_KEYS = (
    "description", "licence", "provenance", "closing_axis", "couplings", "aperture",
    "pre_grasp_approach", "post_grasp_retreat", "min_finger_force",
)
DEFAULT_TRANSLATION = {"desired": 0.10, "min": 0.05}
TORSION_FACTOR = 2.0 / 3.0  # a uniformly pressed disc's torsional friction, per mu r


@dataclass(frozen=True)
class FingerSpec:
    name: str
    tip_link: str
    pad_point: np.ndarray  # (3,) on the pad surface, tip_link frame
    pad_normal: np.ndarray  # (3,) unit, outward from the pad, tip_link frame
    pad_radius: float
    tip_radius: float = 0.0  # > 0: a spherical fingertip, its centre this far behind the pad point

    def torsional_friction(self, mu: float) -> float:
        """mu_t (m) of the pad as a uniformly pressed disc: (2/3) mu r (Howe and Cutkosky),
        the largest torque about the normal per unit of normal force."""
        return TORSION_FACTOR * mu * self.pad_radius

    @property
    def tip_centre(self) -> np.ndarray:
        """The fingertip sphere's centre (the pad point itself for a flat pad), link frame."""
        return self.pad_point - self.tip_radius * self.pad_normal


@dataclass(frozen=True)
class Coupling:
    """joint = ratio * source + offset (a coupling the URDF does not write as <mimic>)."""

    joint: str
    source: str
    ratio: float
    offset: float = 0.0


@dataclass(frozen=True)
class Translation:
    """A straight wrist motion, as moveit_msgs/GripperTranslation (metres)."""

    desired: float
    min: float


@dataclass(frozen=True)
class HandSpec:
    name: str
    kind: str
    urdf: Path
    wrist_link: str
    tcp: np.ndarray  # (3,) wrist_link frame
    approach_axis: np.ndarray  # (3,) unit, wrist_link frame
    actuated_joints: tuple[str, ...]
    fingers: tuple[FingerSpec, ...]
    postures: dict[str, dict[str, float]]
    max_finger_force: float
    directory: Path
    min_finger_force: float = 0.0  # N: the least grip force the hand can hold (its controller's floor)
    description: str = ""
    licence: str = ""
    provenance: str = ""
    closing_axis: np.ndarray | None = None  # parallel_jaw: unit, wrist frame
    couplings: tuple[Coupling, ...] = ()
    aperture: tuple[float, float] | None = None  # parallel_jaw: pad distance range, m
    pre_grasp_approach: Translation = field(default_factory=lambda: Translation(0.10, 0.05))
    post_grasp_retreat: Translation = field(default_factory=lambda: Translation(0.10, 0.05))

    @property
    def parallel_jaw(self) -> bool:
        return self.kind == "parallel_jaw"

    def posture(self, name: str) -> np.ndarray:
        """The named posture as a vector over actuated_joints."""
        values = self.postures[name]
        return np.array([values[j] for j in self.actuated_joints], dtype=np.float64)


def _fail(path: Path, message: str) -> GbcError:
    return GbcError(ErrorCode.INVALID_PARAMETER, f"hand description {path}: {message}")


def _vector(path: Path, key: str, value: Any, unit: bool = False) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.zeros(0)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise _fail(path, f"{key} must be a list of 3 finite numbers, got {value!r}")
    if unit:
        length = float(np.linalg.norm(array))
        if abs(length - 1.0) > 1e-3:
            raise _fail(path, f"{key} must be a unit vector, got length {length:.4g}")
        array = array / length
    return array


def _number(path: Path, key: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise _fail(path, f"{key} must be a number in [{low}, {high}], got {value!r}")
    return float(value)


def _name(path: Path, key: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise _fail(path, f"{key} must be a non-empty string, got {value!r}")
    return value


def _translation(path: Path, key: str, value: Any) -> Translation:
    value = DEFAULT_TRANSLATION if value is None else value
    if not isinstance(value, dict) or set(value) != {"desired", "min"}:
        raise _fail(path, f"{key} must be {{desired: m, min: m}}, got {value!r}")
    desired = _number(path, f"{key}.desired", value["desired"], 0.0, 2.0)
    minimum = _number(path, f"{key}.min", value["min"], 0.0, desired)
    return Translation(desired, minimum)


def _finger(path: Path, index: int, value: Any) -> FingerSpec:
    key = f"fingers[{index}]"
    expected = {"name", "tip_link", "pad_point", "pad_normal", "pad_radius"}
    if not isinstance(value, dict) or not expected <= set(value) <= expected | {"tip_radius"}:
        raise _fail(path, f"{key} must have the keys {sorted(expected)} (and optionally "
                          f"tip_radius), got {value!r}")
    return FingerSpec(
        name=_name(path, f"{key}.name", value["name"]),
        tip_link=_name(path, f"{key}.tip_link", value["tip_link"]),
        pad_point=_vector(path, f"{key}.pad_point", value["pad_point"]),
        pad_normal=_vector(path, f"{key}.pad_normal", value["pad_normal"], unit=True),
        pad_radius=_number(path, f"{key}.pad_radius", value["pad_radius"], 0.0, 0.1),
        tip_radius=_number(path, f"{key}.tip_radius", value.get("tip_radius", 0.0), 0.0, 0.1),
    )


def _coupling(path: Path, index: int, value: Any) -> Coupling:
    key = f"couplings[{index}]"
    if not isinstance(value, dict) or not {"joint", "source", "ratio"} <= set(value) <= {
        "joint", "source", "ratio", "offset"
    }:
        raise _fail(path, f"{key} must be {{joint, source, ratio[, offset]}}, got {value!r}")
    return Coupling(
        joint=_name(path, f"{key}.joint", value["joint"]),
        source=_name(path, f"{key}.source", value["source"]),
        ratio=_number(path, f"{key}.ratio", value["ratio"], -100.0, 100.0),
        offset=_number(path, f"{key}.offset", value.get("offset", 0.0), -10.0, 10.0),
    )


def _postures(path: Path, value: Any, actuated: tuple[str, ...]) -> dict[str, dict[str, float]]:
    if not isinstance(value, dict) or not {"open", "closed"} <= set(value):
        raise _fail(path, "postures must name at least 'open' and 'closed'")
    postures = {}
    for name, joints in value.items():
        if not isinstance(joints, dict) or set(joints) != set(actuated):
            raise _fail(
                path, f"postures.{name} must give a value for each of actuated_joints {list(actuated)}"
            )
        postures[str(name)] = {
            j: _number(path, f"postures.{name}.{j}", v, -10.0, 10.0) for j, v in joints.items()
        }
    return postures


def load_hand_spec(path: str | Path) -> HandSpec:
    """Read and check a hand.yaml (not yet against its URDF)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise _fail(path, f"cannot read it: {error}") from error
    if not isinstance(data, dict):
        raise _fail(path, "must be a YAML mapping")
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise _fail(path, f"missing keys {missing}")
    unknown = sorted(set(data) - set(REQUIRED_KEYS) - set(OPTIONAL_KEYS))
    if unknown:
        raise _fail(path, f"unknown keys {unknown}")
    kind = data["kind"]
    if kind not in KINDS:
        raise _fail(path, f"kind must be one of {list(KINDS)}, got {kind!r}")
    tcp = data["tcp"]
    if not isinstance(tcp, dict) or set(tcp) != {"xyz"}:
        raise _fail(path, f"tcp must be {{xyz: [x, y, z]}}, got {tcp!r}")
    actuated = data["actuated_joints"]
    if not isinstance(actuated, list) or not actuated or len(set(actuated)) != len(actuated):
        raise _fail(path, "actuated_joints must be a non-empty list of distinct joint names")
    actuated = tuple(_name(path, "actuated_joints[]", j) for j in actuated)
    fingers = data["fingers"]
    if not isinstance(fingers, list) or not 2 <= len(fingers) <= 10:
        raise _fail(path, "fingers must be a list of 2 to 10 fingers")
    fingers = tuple(_finger(path, i, f) for i, f in enumerate(fingers))
    couplings = data.get("couplings") or []
    if not isinstance(couplings, list):
        raise _fail(path, "couplings must be a list")
    urdf = path.parent / _name(path, "urdf", data["urdf"])
    if not urdf.is_file():
        raise _fail(path, f"urdf {urdf} does not exist")
    spec = HandSpec(
        name=_name(path, "name", data["name"]),
        kind=kind,
        urdf=urdf,
        wrist_link=_name(path, "wrist_link", data["wrist_link"]),
        tcp=_vector(path, "tcp.xyz", tcp["xyz"]),
        approach_axis=_vector(path, "approach_axis", data["approach_axis"], unit=True),
        actuated_joints=actuated,
        fingers=fingers,
        postures=_postures(path, data["postures"], actuated),
        max_finger_force=_number(path, "max_finger_force", data["max_finger_force"], 1e-3, 1e4),
        min_finger_force=_number(path, "min_finger_force", data.get("min_finger_force", 0.0), 0.0,
                                 float(data["max_finger_force"])),
        directory=path.parent,
        description=str(data.get("description", "")),
        licence=str(data.get("licence", "")),
        provenance=str(data.get("provenance", "")),
        couplings=tuple(_coupling(path, i, c) for i, c in enumerate(couplings)),
        pre_grasp_approach=_translation(path, "pre_grasp_approach", data.get("pre_grasp_approach")),
        post_grasp_retreat=_translation(path, "post_grasp_retreat", data.get("post_grasp_retreat")),
    )
    if kind == "parallel_jaw":
        if len(fingers) != 2:
            raise _fail(path, "a parallel_jaw hand has exactly 2 fingers")
        if "closing_axis" not in data or "aperture" not in data:
            raise _fail(path, "a parallel_jaw hand needs closing_axis and aperture")
        aperture = data["aperture"]
        if not isinstance(aperture, list) or len(aperture) != 2:
            raise _fail(path, f"aperture must be [min, max] in metres, got {aperture!r}")
        low = _number(path, "aperture[0]", aperture[0], 0.0, 1.0)
        high = _number(path, "aperture[1]", aperture[1], low, 1.0)
        object.__setattr__(spec, "closing_axis", _vector(path, "closing_axis", data["closing_axis"], True))
        object.__setattr__(spec, "aperture", (low, high))
    return spec
