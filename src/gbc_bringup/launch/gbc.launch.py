"""Start the GBC suite on a real Jazzy install: `ros2 launch gbc_bringup gbc.launch.py`.

The nodes come from gbc_tools' node table, as for `gbc suite` (which the tests use, since
launch is not available from PyPI), with the same parameter YAML. Arguments: params_file,
use_cloud (start cloud_to_mesh), rviz (start RViz with the saved config), namespace (of
every node and topic), cloud_topic and mesh_topic (remap the inputs, e.g. to a camera's
points).
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from gbc_tools.node_table import NODES, PACKAGE, executable


def generate_launch_description() -> LaunchDescription:
    share = Path(get_package_share_directory("gbc_bringup"))
    params_file = LaunchConfiguration("params_file")
    actions = [
        DeclareLaunchArgument(
            "params_file", default_value=str(share / "config" / "gbc.yaml"),
            description="parameter YAML of every node (stage parameters, QoS overrides)",
        ),
        DeclareLaunchArgument(
            "use_cloud", default_value="true",
            description="start cloud_to_mesh, so PointCloud2 on gbc/cloud is an input",
        ),
        DeclareLaunchArgument("rviz", default_value="false", description="start RViz with gbc.rviz"),
        DeclareLaunchArgument(
            "namespace", default_value="",
            description="namespace of every node and topic (gbc/mesh becomes <ns>/gbc/mesh)",
        ),
        DeclareLaunchArgument(
            "cloud_topic", default_value="gbc/cloud",
            description="topic the PointCloud2 input comes on (remaps gbc/cloud, e.g. /camera/points)",
        ),
        DeclareLaunchArgument(
            "mesh_topic", default_value="gbc/mesh",
            description="topic the ObjectMesh input comes on (remaps gbc/mesh for every node)",
        ),
    ]
    remappings = [("gbc/cloud", LaunchConfiguration("cloud_topic")),
                  ("gbc/mesh", LaunchConfiguration("mesh_topic"))]
    for name in NODES:
        condition = IfCondition(LaunchConfiguration("use_cloud")) if name == "cloud_to_mesh" else None
        actions.append(
            Node(
                package=PACKAGE,
                executable=executable(name),
                name=name,
                namespace=LaunchConfiguration("namespace"),
                parameters=[params_file],
                remappings=remappings,
                # As `gbc suite`, though launch has no back-off: a fixed delay, and a node
                # that dies more often than this stays down (the others keep running).
                respawn=True,
                respawn_delay=1.0,
                respawn_max_retries=5,
                output="screen",
                condition=condition,
            )
        )
    actions.append(
        Node(
            package="rviz2",
            executable="rviz2",
            arguments=["-d", str(share / "rviz" / "gbc.rviz")],
            condition=IfCondition(LaunchConfiguration("rviz")),
        )
    )
    return LaunchDescription(actions)
