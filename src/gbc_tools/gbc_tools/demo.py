"""The main job (`make demo`): start the suite, ask its service for a grasp of the bundled
example object, print the grasp, write `out/demo.png` and `out/demo.json`, stop the suite.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import rclpy
from std_msgs.msg import Header

from gbc_common.meshio import load_mesh
from gbc_tools.client import GraspClient, GraspRequest, build_request
from gbc_tools.commands.common import to_jsonable
from gbc_tools.processes import start_process, stop_process
from gbc_tools.report import grasp_payload, grasp_summary, render_result

EXAMPLE = Path(__file__).resolve().parent / "examples" / "mug.ply"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("mesh", nargs="?", type=Path, default=EXAMPLE, help="object (default: bundled mug)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder for demo.png and demo.json")
    parser.add_argument("--fingers", type=int, default=4)
    args = parser.parse_args(argv)
    mesh = load_mesh(args.mesh)
    print(f"[demo] {args.mesh.name}: {mesh.vertex_count} vertices; starting the suite", file=sys.stderr)
    suite = start_process("gbc_tools.suite")
    rclpy.init()
    node = rclpy.create_node("gbc_demo")
    try:
        client = GraspClient(node)
        if not client.wait(120.0):
            print("[demo] the service did not come up within 120 s", file=sys.stderr)
            return 1
        print("[demo] calling gbc/plan_grasp", file=sys.stderr)
        request = build_request(GraspRequest(fingers=args.fingers), mesh, header=Header(frame_id="world"))
        result = client.call(request, timeout=120.0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        stop_process(suite)
    result.mesh = mesh
    print(grasp_summary(result))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "demo.json").write_text(json.dumps(to_jsonable(grasp_payload(result))) + "\n")
    if result.segmented is not None:
        render_result(args.out / "demo.png", result, title=f"{mesh.object_id}: handle black, contacts red")
        print(f"[demo] wrote {args.out / 'demo.png'} and {args.out / 'demo.json'}", file=sys.stderr)
    return 0 if result.status.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
