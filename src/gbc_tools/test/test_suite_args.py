"""`gbc suite --ros-args ...`: namespace and remappings for every node."""

from pathlib import Path

from gbc_tools.suite import build_parser, node_command, ros_namespace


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
