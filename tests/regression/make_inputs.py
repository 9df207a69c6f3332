"""Write the inputs of the regression bag: 12 library objects on `gbc/mesh` and 2 scanner
clouds (sampled from library objects, with noise) on `gbc/cloud`.

`python tests/regression/make_inputs.py OUT` then `./gbc bag rebase OUT` records the
expected outputs. The committed bag is `tests/regression/data/objects_bag`; rebase it
(`./gbc bag rebase tests/regression/data/objects_bag`) after an intended change.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from gbc_common.geometry import sample_surface
from gbc_objects import make_object
from gbc_ros import convert
from gbc_ros.pointcloud import arrays_to_cloud
from gbc_tools.bag import BagWriter

OBJECTS = [
    "mug",
    "bucket",
    "pan",
    "hammer",
    "screwdriver",
    "knife",
    "spoon",
    "bottle",
    "wine_glass",
    "kettle",
    "saucepan",
    "flashlight",
]
VERTICES = 800
CLOUDS = ["mug", "hammer"]  # scanned: 6,000 points, noise 0.3 % of the object's size
CLOUD_POINTS = 6000
CLOUD_NOISE = 0.003


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    with BagWriter(out) as writer:
        for index, name in enumerate(OBJECTS):
            mesh = make_object(name, seed=11, target_vertices=VERTICES).mesh
            header = Header(frame_id="world")
            header.stamp.sec = index + 1
            msg = convert.mesh_to_msg(mesh, header)
            writer.write(
                "gbc/mesh", "gbc_interfaces/msg/ObjectMesh", serialize_message(msg), (index + 1) * 10**9
            )
        rng = np.random.default_rng(11)
        for index, name in enumerate(CLOUDS, start=len(OBJECTS) + 1):
            mesh = make_object(name, seed=12, target_vertices=VERTICES).mesh
            points = sample_surface(mesh, CLOUD_POINTS, seed=index).points
            points = points + CLOUD_NOISE * mesh.bounding_box_diagonal() * rng.normal(size=points.shape)
            header = Header(frame_id="world")
            header.stamp.sec = index
            cloud = arrays_to_cloud(points, None, header)
            writer.write("gbc/cloud", "sensor_msgs/msg/PointCloud2", serialize_message(cloud), index * 10**9)
    print(f"wrote {len(OBJECTS)} meshes and {len(CLOUDS)} clouds to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
