"""Every GBC node by name, so the suite can start each as its own process:
`python -m gbc_bringup.nodes NAME [--ros-args ...]`."""

from __future__ import annotations

import importlib
import sys

from gbc_common.shutdown import install_stop_handlers

# name -> "module:function"; also the console scripts of each package (setup.py).
NODES = {
    "cloud_to_mesh": "gbc_segmentation.node:main_cloud_to_mesh",
    "segmentation": "gbc_segmentation.node:main_segmentation",
    "superquadric": "gbc_superquadric.node:main",
    "handle": "gbc_handle.node:main",
    "grasp": "gbc_grasp.node:main",
    "plan_grasp_service": "gbc_bringup.service:main",
    "markers": "gbc_bringup.markers_node:main",
}

# The topic pipeline (gbc/cloud or gbc/mesh in, gbc/grasp out), without service and markers.
PIPELINE_NODES = ("cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp")


def entry_point(name: str):
    try:
        module, function = NODES[name].split(":")
    except KeyError:
        raise SystemExit(f"unknown node {name!r}; known: {', '.join(NODES)}") from None
    return getattr(importlib.import_module(module), function)


def main(argv: list[str] | None = None) -> None:
    install_stop_handlers()  # before the heavy imports: a stop during start-up stays clean
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        raise SystemExit(
            f"usage: python -m gbc_bringup.nodes NAME [--ros-args ...]; NAME in {', '.join(NODES)}"
        )
    entry_point(argv[0])(argv)  # rclpy.init skips argv[0], as for a program name


def plan_grasp_service() -> None:
    """The `plan_grasp_service` console script (stop handlers before its imports)."""
    main(["plan_grasp_service", *sys.argv[1:]])


def markers() -> None:
    """The `markers_node` console script (stop handlers before its imports)."""
    main(["markers", *sys.argv[1:]])


if __name__ == "__main__":
    main()
