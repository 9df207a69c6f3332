"""Every GBC node once: its name (the parameter YAML's key) and the function that runs it.

`gbc suite`, the launch file and the console scripts (setup.py reads this file; it
imports nothing) derive from it. Each node's executable is `<name>_node` in gbc_tools.
"""

PACKAGE = "gbc_tools"

# name -> "module:function"; the function takes the node's argv (rclpy skips argv[0]).
NODES = {
    "cloud_to_mesh": "gbc_segmentation.node:main_cloud_to_mesh",
    "view_to_meshes": "gbc_segmentation.view_node:main",
    "segmentation": "gbc_segmentation.node:main_segmentation",
    "superquadric": "gbc_superquadric.node:main",
    "handle": "gbc_handle.node:main",
    "grasp": "gbc_grasp.node:main",
    "plan_grasp_service": "gbc_tools.service:main",
    "markers": "gbc_tools.markers_node:main",
    "watchdog": "gbc_tools.watchdog_node:main",
}

# The topic pipeline (gbc/cloud or gbc/mesh in, gbc/grasp out) and its watchdog, without
# service and markers.
PIPELINE_NODES = ("cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp", "watchdog")

EXECUTABLE_SUFFIX = "_node"


def executable(name: str) -> str:
    """The console script that runs node `name`."""
    return name + EXECUTABLE_SUFFIX
