"""Transport diagnostic: a node that republishes every ObjectMesh it receives, unchanged.

`python -m gbc_tools.mesh_echo IN OUT` — used by the cross-process transport test and
the transport benchmark to measure what DDS costs for bulk geometry.
"""

from __future__ import annotations

import sys

from rclpy.node import Node

from gbc_interfaces.msg import ObjectMesh
from gbc_ros.stage_node import PIPELINE_QOS, spin_node


class MeshEcho(Node):
    def __init__(self, input_topic: str, output_topic: str) -> None:
        super().__init__("gbc_mesh_echo")
        self.publisher = self.create_publisher(ObjectMesh, output_topic, PIPELINE_QOS)
        self.subscription = self.create_subscription(
            ObjectMesh, input_topic, self.publisher.publish, PIPELINE_QOS
        )


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    input_topic, output_topic = (argv + ["gbc/echo/in", "gbc/echo/out"][len(argv) :])[:2]
    spin_node(lambda: MeshEcho(input_topic, output_topic))


if __name__ == "__main__":
    main()
