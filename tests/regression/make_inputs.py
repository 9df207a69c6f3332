"""Write the inputs of the regression bag: 12 library objects on `gbc/mesh`.

`python tests/regression/make_inputs.py OUT` then `./gbc bag rebase OUT` records the
expected outputs. The committed bag is `tests/regression/data/objects_bag`; rebase it
(`./gbc bag rebase tests/regression/data/objects_bag`) after an intended change.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from gbc_objects import make_object
from gbc_ros import convert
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
    print(f"wrote {len(OBJECTS)} objects to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
