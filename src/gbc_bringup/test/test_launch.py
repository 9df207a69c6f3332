"""The launch file: every argument described, every node from gbc_tools' node table.

`launch` is not installable here, so the file runs against recording stand-ins of the
launch modules: the nodes it would start are compared with the table and the installed
console scripts.
"""

import ast
import importlib.util
import sys
import types
from pathlib import Path

import pytest

from gbc_tools.node_table import NODES, PACKAGE, executable

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "gbc.launch.py"


def test_every_launch_argument_is_described_and_nodes_take_the_namespace():
    tree = ast.parse(LAUNCH.read_text())
    calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)]

    def named(call: ast.Call) -> str:
        return getattr(call.func, "id", getattr(call.func, "attr", ""))

    arguments = [call for call in calls if named(call) == "DeclareLaunchArgument"]
    assert {call.args[0].value for call in arguments} >= {"params_file", "namespace"}
    for call in arguments:
        keywords = {keyword.arg: keyword.value for keyword in call.keywords}
        assert isinstance(keywords.get("description"), ast.Constant) and keywords["description"].value
    stage_nodes = [call for call in calls if named(call) == "Node"
                   and any(k.arg == "respawn" for k in call.keywords)]
    assert stage_nodes and all(any(k.arg == "namespace" for k in call.keywords) for call in stage_nodes)


def _stand_ins() -> dict[str, types.ModuleType]:
    """Modules named like launch's whose classes record their arguments."""

    def recorder(kind):
        def make(*args, **kwargs):
            return {"kind": kind, "args": args, **kwargs}
        return make

    modules = {}
    for name, classes in {
        "launch": ["LaunchDescription"], "launch.actions": ["DeclareLaunchArgument"],
        "launch.conditions": ["IfCondition"], "launch.substitutions": ["LaunchConfiguration"],
        "launch_ros": [], "launch_ros.actions": ["Node"],
    }.items():
        module = types.ModuleType(name)
        for cls in classes:
            setattr(module, cls, recorder(cls))
        modules[name] = module
    return modules


def test_launch_file_starts_the_node_table(monkeypatch):
    for name, module in _stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location("gbc_launch", LAUNCH)
    launch_file = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch_file)
    description = launch_file.generate_launch_description()
    actions = description["args"][0]
    nodes = [a for a in actions if a["kind"] == "Node" and a["package"] != "rviz2"]
    assert [(n["package"], n["executable"], n["name"]) for n in nodes] == [
        (PACKAGE, executable(name), name) for name in NODES
    ]
    arguments = {a["args"][0] for a in actions if a["kind"] == "DeclareLaunchArgument"}
    assert arguments == {"params_file", "use_cloud", "rviz", "namespace", "cloud_topic", "mesh_topic"}
    for node in nodes:  # the inputs remapped by launch arguments, for every node alike
        assert [(a, b["args"][0]) for a, b in node["remappings"]] == [
            ("gbc/cloud", "cloud_topic"), ("gbc/mesh", "mesh_topic")]


def test_every_node_has_its_console_script():
    """The built workspace installs `<name>_node` for every node of the table."""
    prefix = Path(__file__).resolve().parents[3] / "install" / PACKAGE / "lib" / PACKAGE
    if not prefix.is_dir():
        pytest.skip("no colcon install tree (run make setup)")
    scripts = {p.name for p in prefix.iterdir()}
    assert {executable(name) for name in NODES} <= scripts
    assert {"gbc", "suite"} <= scripts
