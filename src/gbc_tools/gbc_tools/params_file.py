"""Check a ROS parameter file against what the GBC nodes declare, before any node starts.

A node given a value it rejects (out of range, wrong type) dies at start-up, and a
supervisor that restarts it only loops. So the suite reads the file as rcl does (node-name
patterns such as `/**` and `grasp`, nested namespaces, nested parameter names, the same
scalar typing) and checks every value here: unknown sections and names, types (a ROS
parameter keeps the type of its default: `5` is no value for a double), ranges.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gbc_common.errors import ErrorCode, GbcError

# Declared by rclpy itself on every node.
ROS_PARAMETERS = {"use_sim_time": False, "start_type_description_service": True}


class ParamsFileError(GbcError):
    def __init__(self, message: str) -> None:
        super().__init__(ErrorCode.INVALID_PARAMETER, message)


@dataclass(frozen=True)
class Declared:
    """One declared parameter: its default, and the StageParams class and field behind it."""

    default: Any
    params_type: type | None = None
    field: str = ""
    prefix: str = ""


def parameter_types() -> dict[str, type]:
    """Parameter namespace -> the StageParams class declared under it."""
    from gbc_ros.node_params import NodeParams
    from gbc_tools.batch.lookup import BatchLookupParams
    from gbc_tools.loss_tracker import WatchdogParams
    from gbc_tools.pipeline import stage_params_types

    return {**stage_params_types(), "node": NodeParams, "batch": BatchLookupParams,
            "watchdog": WatchdogParams}


def node_declarations() -> dict[str, dict[str, type]]:
    """Node name -> {parameter prefix: StageParams class} of what each GBC node declares,
    from the node table."""
    from gbc_tools.node_table import NODES

    types = parameter_types()
    return {name: {prefix: types[prefix] for prefix in node.parameters} for name, node in NODES.items()}


# Fields a node does not declare (it sets them per request): the service's stage seeds.
UNDECLARED = {"plan_grasp_service": frozenset({"seed"})}


def declared_parameters(prefixes: dict[str, type], exclude: frozenset[str] = frozenset()
                        ) -> dict[str, Declared]:
    """Full parameter name -> Declared, for one node's {prefix: StageParams class}, less
    the fields in `exclude`."""
    declared = {name: Declared(default) for name, default in ROS_PARAMETERS.items()}
    for prefix, params_type in prefixes.items():
        for spec in dataclasses.fields(params_type):
            if spec.name in exclude:
                continue
            declared[f"{prefix}.{spec.name}"] = Declared(spec.default, params_type, spec.name, prefix)
    return declared


def node_pattern_matches(pattern: str, fqn: str) -> bool:
    """rcl's rule: "/*" is one name token, "/**" any number, the rest matched literally."""
    pieces = ("/" + pattern.lstrip("/")).split("/*")
    regex = re.escape(pieces[0])
    for piece in pieces[1:]:
        regex += r"(/\w+)"
        if piece.startswith("*"):
            regex, piece = regex + "*", piece[1:]
        regex += re.escape(piece)
    return re.fullmatch(regex, fqn) is not None


_INT = re.compile(r"[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)")
_FLOAT = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|inf|infinity|nan)", re.IGNORECASE)
_YAML_SPECIALS = {".nan": "nan", ".inf": "inf", "+.inf": "inf", "-.inf": "-inf"}
_TRUE = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}


def ros_scalar(text: str, quoted: bool) -> Any:
    """A YAML scalar typed as rcl_yaml_param_parser types it (bool, int64, double, string)."""
    if quoted:
        return text
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    if _INT.fullmatch(text):
        value = int(text, 8) if re.fullmatch(r"[+-]?0[0-7]+", text) else int(text, 0)
        if -(2**63) <= value < 2**63:
            return value
    if text.lower() in _YAML_SPECIALS:
        return float(_YAML_SPECIALS[text.lower()])
    if _FLOAT.fullmatch(text):
        return float(text)
    return text


def _ros_type(value: Any) -> str:
    if isinstance(value, list):
        return f"{_ros_type(value[0]) if value else 'empty'} array"
    return {bool: "bool", int: "integer", float: "double", str: "string"}[type(value)]


def _load(path: Path) -> Any:
    import yaml

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ParamsFileError(f"cannot read parameter file {path}: {error}") from None
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as error:
        raise ParamsFileError(f"parameter file {path} is not valid YAML: {error}") from None


def _sections(path: Path, root: Any) -> list[tuple[str, Any, int]]:
    """(node-name pattern, `ros__parameters` mapping node, line of the name) in file order."""
    import yaml

    if not isinstance(root, yaml.MappingNode):
        raise ParamsFileError(f"{path}: not a ROS parameter file (no `<node>: ros__parameters:` mapping)")
    found: list[tuple[str, Any, int]] = []

    def walk(node: Any, names: list[str], line: int) -> None:
        for key, value in node.value:
            if not isinstance(key, yaml.ScalarNode):
                raise ParamsFileError(f"{path}:{key.start_mark.line + 1}: a section key must be a name")
            if key.value == "ros__parameters":
                if not names:
                    raise ParamsFileError(f"{path}: ros__parameters needs a node name above it")
                if not isinstance(value, yaml.MappingNode):
                    line = value.start_mark.line + 1
                    raise ParamsFileError(f"{path}:{line}: ros__parameters must be a mapping")
                found.append(("/" + "/".join(n.strip("/") for n in names), value, line))
            elif isinstance(value, yaml.MappingNode):
                walk(value, [*names, key.value], key.start_mark.line + 1)
            else:
                raise ParamsFileError(
                    f"{path}:{key.start_mark.line + 1}: {key.value!r} holds no ros__parameters section"
                )

    walk(root, [], 0)
    if not found:
        raise ParamsFileError(f"{path}: no ros__parameters section")
    return found


def _parameters(path: Path, mapping: Any, prefix: str = "") -> list[tuple[str, Any, int]]:
    """(dotted name, typed value, line) of every parameter in a ros__parameters mapping."""
    import yaml

    found = []
    for key, value in mapping.value:
        name, line = prefix + str(key.value), key.start_mark.line + 1
        if isinstance(value, yaml.MappingNode):
            found += _parameters(path, value, name + ".")
            continue
        if isinstance(value, yaml.SequenceNode):
            if not all(isinstance(item, yaml.ScalarNode) for item in value.value):
                raise ParamsFileError(f"{path}:{line}: {name}: an array may hold only plain values")
            typed = [ros_scalar(item.value, item.style in ("'", '"')) for item in value.value]
            if len({type(item) for item in typed}) > 1:
                raise ParamsFileError(f"{path}:{line}: {name}: an array's values must all have one type")
            found.append((name, typed, line))
            continue
        if value.style not in ("'", '"') and value.value == "":
            raise ParamsFileError(f"{path}:{line}: {name} has no value")
        found.append((name, ros_scalar(value.value, value.style in ("'", '"')), line))
    return found


def _check_value(name: str, value: Any, declared: Declared) -> str | None:
    expected = _ros_type(declared.default)
    if _ros_type(value) != expected:
        hint = f" (write {float(value)!r})" if expected == "double" and _ros_type(value) == "integer" else ""
        return f"{name} is a {expected} parameter, got {_ros_type(value)} {value!r}{hint}"
    if declared.params_type is None:
        return None
    try:
        dataclasses.replace(declared.params_type(), **{declared.field: value}).validate()
        if declared.field == "hand":  # a name the nodes would accept but could never load
            from gbc_grasp.params import check_hand

            check_hand(value, load=False)
    except GbcError as error:
        return _named(declared.params_type, declared.prefix, str(error))
    return None


# rclpy's QoS overrides of a stage node's input subscription (QoSOverridingOptions with
# the default policies): qos_overrides.<fully qualified topic>.subscription.<policy>.
QOS_OVERRIDE = re.compile(r"qos_overrides\.(/[\w/]+)\.subscription\.(reliability|history|depth)")
QOS_VALUES = {
    "reliability": ("reliable", "best_effort", "system_default"),
    "history": ("keep_last", "keep_all", "system_default"),
}


def _check_qos_override(name: str, value: Any) -> str | None:
    policy = QOS_OVERRIDE.fullmatch(name).group(2)
    if policy == "depth":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            return f"{name} must be a non-negative integer, got {value!r}"
        return None
    if value not in QOS_VALUES[policy]:
        return f"{name} must be one of {', '.join(QOS_VALUES[policy])}, got {value!r}"
    return None


def _named(params_type: type, prefix: str, message: str) -> str:
    """A StageParams message ("fingers = 50 is outside ...") with the namespaced name."""
    first = message.split(" ", 1)[0]
    if first in {spec.name for spec in dataclasses.fields(params_type)}:
        return f"{prefix}.{message}"
    return f"{prefix}: {message}"


def check_params_file(path: str | Path) -> None:
    """Raise ParamsFileError naming the file, section, parameter and allowed values of
    every problem a GBC node would have with this parameter file."""
    from gbc_tools.node_table import NODES

    path = Path(path)
    tables = node_declarations()
    per_node = {name: declared_parameters(tables[name], UNDECLARED.get(name, frozenset()))
                for name in NODES}
    problems = []
    for pattern, mapping, line in _sections(path, _load(path)):
        nodes = [name for name in NODES if node_pattern_matches(pattern, "/" + name)]
        if not nodes:
            problems.append(f"{pattern} (line {line}): names no GBC node (nodes: {', '.join(NODES)})")
            continue
        for_nodes = "any GBC node" if len(nodes) == len(NODES) else ", ".join(nodes)
        allowed: dict[str, Declared] = {}
        for name in nodes:
            allowed.update(per_node[name])
        by_type: dict[tuple[type, str], dict[str, Any]] = {}
        before = len(problems)
        for name, value, line in _parameters(path, mapping):
            where = f"{pattern} (line {line})"
            if QOS_OVERRIDE.fullmatch(name):
                problem = _check_qos_override(name, value)
                if problem:
                    problems.append(f"{where}: {problem}")
                continue
            if name not in allowed:
                close = difflib.get_close_matches(name, allowed, n=1)
                owners = [n for n in NODES if name in per_node[n]]
                hint = f"; did you mean {close[0]!r}?" if close else ""
                if owners:
                    hint = f"; only {', '.join(owners)} declare{'s' if len(owners) == 1 else ''} it"
                problems.append(f"{where}: unknown parameter {name!r} for {for_nodes}{hint}")
                continue
            problem = _check_value(name, value, allowed[name])
            if problem:
                problems.append(f"{where}: {problem}")
            elif allowed[name].params_type is not None:
                key = (allowed[name].params_type, allowed[name].prefix)
                by_type.setdefault(key, {})[allowed[name].field] = value
        if len(problems) == before:  # each value is fine; now together (checks across fields)
            for (params_type, prefix), values in by_type.items():
                try:
                    dataclasses.replace(params_type(), **values).validate()
                except GbcError as error:
                    problems.append(f"{pattern}: {_named(params_type, prefix, str(error))}")
    if problems:
        raise ParamsFileError(f"bad parameter file {path}:\n  " + "\n  ".join(problems))
