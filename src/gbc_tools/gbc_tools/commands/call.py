"""`gbc call MESH`: the full grasp through the running suite's service (`gbc suite`).

The mesh is sent in `--frame-id` (the service refuses an empty frame); `--hand` sets the
request's hand_name; `--validate` asks the service to simulate the hand grasps and re-rank
them by held share (grasp_quality), `--validation-budget` its seconds of trials.
`--action` sends it as a goal of the planning action instead, printing each stage as it
starts (feedback) to stderr; Ctrl-C cancels the goal. JSON as `gbc grasp`."""

from __future__ import annotations

import argparse
import sys

from gbc_common.errors import ErrorCode, GbcError
from gbc_tools.commands.common import add_mesh_options, emit, exit_code, load_input_mesh


def register(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "call", help="grasp a mesh through the running service (start it with `gbc suite`)"
    )
    add_mesh_options(parser)
    add_request_options(parser)
    parser.add_argument("--wait", type=float, default=15.0, help="seconds to wait for the service")
    parser.add_argument(
        "--action", action="store_true",
        help="use the planning action gbc/plan_grasp: progress per stage, Ctrl-C cancels the goal",
    )
    parser.set_defaults(func=run, keyboard_interrupt=True)  # Ctrl-C reaches the client: cancel
    return parser


def add_request_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fingers", type=int, default=0, help="number of fingers (default: server's, 4)")
    parser.add_argument("--mu", type=float, default=0.0, help="friction coefficient (default: server's)")
    parser.add_argument("--time-budget", type=float, default=0.0, help="seconds (default: server's)")
    parser.add_argument(
        "--hand", default="", metavar="NAME", help="hand of `gbc hands` (default: the server's grasp.hand)"
    )
    parser.add_argument(
        "--frame-id",
        default="world",
        help="frame the mesh is given in; every pose of the answer is in it (default world)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.add_argument(
        "--validate", action="store_true",
        help="simulate the hand grasps in MuJoCo and re-rank them by held share (needs a hand)",
    )
    parser.add_argument(
        "--validation-budget", type=float, default=0.0, metavar="S",
        help="seconds of simulated trials (default: server's validation.budget)",
    )


def run(args: argparse.Namespace) -> int:
    import rclpy
    from std_msgs.msg import Header

    from gbc_tools.client import ActionGraspClient, GraspClient, GraspRequest, build_request
    from gbc_tools.report import grasp_payload, grasp_summary, render_result

    mesh, to_units = load_input_mesh(args, limited=False)
    request = GraspRequest(args.fingers, args.mu, args.time_budget, args.seed, hand_name=args.hand,
                           validate=args.validate, validation_budget=args.validation_budget)
    from rclpy.signals import SignalHandlerOptions

    # Ctrl-C stays a KeyboardInterrupt here (rclpy's handler would shut the context down
    # first), so that the client can still cancel its goal.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("gbc_call")
    try:
        client = ActionGraspClient(node) if args.action else GraspClient(node)
        if not client.wait(args.wait):
            what = "action" if args.action else "service"
            raise GbcError(ErrorCode.TIMEOUT, f"{what} gbc/plan_grasp not found; start it with `gbc suite`")
        budget = (args.time_budget or 30.0) + (args.validation_budget or 30.0) * args.validate
        built = build_request(request, mesh, header=Header(frame_id=args.frame_id))
        if args.action:
            result = client.call(built, timeout=budget + 60.0, on_feedback=_progress)
        else:
            result = client.call(built, timeout=budget + 60.0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    result.mesh = mesh
    if args.png and result.segmented is not None:
        render_result(args.png, result)
    emit(args, grasp_payload(result, to_units), grasp_summary(result, to_units, args.units))
    return exit_code(result.status)


def _progress(feedback) -> None:
    found = f", {len(feedback.grasps)} grasp(s) so far" if feedback.grasps else ""
    print(f"[gbc call] {feedback.stage} ({feedback.elapsed:.2f} s{found})", file=sys.stderr, flush=True)
