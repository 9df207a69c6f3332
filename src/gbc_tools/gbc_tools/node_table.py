"""Every GBC node once: its name (the parameter YAML's key) and the function that runs it.

`gbc suite`, the launch file, the console scripts (setup.py reads this file; it
imports only the standard library) and the parameter-file check derive from it. Each
node's executable is `<name>_node` in gbc_tools.
"""

from dataclasses import dataclass

PACKAGE = "gbc_tools"


@dataclass(frozen=True)
class Node:
    """One node: the function that runs it ("module:function", taking the node's argv;
    rclpy skips argv[0]) and the parameter namespaces it declares (`grasp.*`, `node.*`:
    docs/parameters.md), which the suite's parameter-file check holds a file to."""

    entry: str
    parameters: tuple[str, ...] = ()


# The plan_grasp_service runs every stage in one process, so it declares every stage's
# namespace (and none of `node.*`: it has no input topic).
_ALL_STAGES = ("segmentation", "cloud_to_mesh", "view_to_meshes", "superquadric", "handle", "grasp",
               "validation")

NODES = {
    "cloud_to_mesh": Node("gbc_segmentation.node:main_cloud_to_mesh", ("cloud_to_mesh", "node")),
    # It meshes each object of the view as cloud_to_mesh does.
    "view_to_meshes": Node("gbc_segmentation.view_node:main", ("view_to_meshes", "cloud_to_mesh", "node")),
    "segmentation": Node("gbc_segmentation.node:main_segmentation", ("segmentation", "node")),
    "superquadric": Node("gbc_superquadric.node:main", ("superquadric", "node")),
    "handle": Node("gbc_handle.node:main", ("handle", "node")),
    # It validates its grasps before publishing them.
    "grasp": Node("gbc_grasp.node:main", ("grasp", "validation", "node")),
    "plan_grasp_service": Node("gbc_tools.service:main", (*_ALL_STAGES, "batch")),
    "markers": Node("gbc_tools.markers_node:main"),
    "watchdog": Node("gbc_tools.watchdog_node:main", ("watchdog",)),
}

# The topic pipeline (gbc/cloud or gbc/mesh in, gbc/grasp out) and its watchdog, without
# service and markers.
PIPELINE_NODES = ("cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp", "watchdog")

EXECUTABLE_SUFFIX = "_node"


def executable(name: str) -> str:
    """The console script that runs node `name`."""
    return name + EXECUTABLE_SUFFIX
