"""`gbc suite --ros-args ...` and the launch file's arguments."""

import ast
from pathlib import Path

from gbc_bringup.suite import build_parser, node_command, ros_namespace

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "gbc.launch.py"


def test_ros_args_reach_every_node_after_the_params_file():
    args = build_parser().parse_args(
        ["--nodes", "handle", "--ros-args", "-r", "__ns:=/robot1", "-r", "gbc/cloud:=/camera/points"]
    )
    assert args.nodes == ["handle"]
    assert args.ros_args == ["-r", "__ns:=/robot1", "-r", "gbc/cloud:=/camera/points"]
    assert node_command("handle", Path("p.yaml"), args.ros_args) == [
        "handle", "--ros-args", "--params-file", "p.yaml",
        "-r", "__ns:=/robot1", "-r", "gbc/cloud:=/camera/points",
    ]
    assert ros_namespace(args.ros_args) == "/robot1"
    assert ros_namespace(["--remap", "__ns:=robot2/"]) == "/robot2"
    assert ros_namespace([]) == "/" and ros_namespace(["-r", "a:=b"]) == "/"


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
