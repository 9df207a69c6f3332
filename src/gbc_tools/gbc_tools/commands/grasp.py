"""`gbc grasp MESH`: the whole offline pipeline, ending in a force-closure grasp on the handle.

JSON: success, message, code, object_id, handle_part (a label value of face_labels),
face_labels, mu, fingers, cone_edges, contacts (each position and OUTWARD unit surface
normal, in the input's units for position, and the face index), force_closure, epsilon
(Ferrari-Canny L1), basis_quality (eq. 7), hand_name, timings (seconds per stage and
total); these describe the best grasp, and `grasps` lists every grasp ranked best first
with all its fields (id, grasp_pose, postures, approach and retreat, max_contact_force,
contacts, qualities). `--hand NAME` places a hand of `gbc hands` instead of point contacts.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from gbc_tools.commands.common import add_mesh_options, emit, exit_code, load_input_mesh

# (flag, GraspParams field, type, help): the grasp parameters the command exposes.
GRASP_OPTIONS = (
    ("--fingers", "fingers", int, "number of fingers, 3..10"),
    ("--mu", "friction_coefficient", float, "friction coefficient"),
    ("--cone-edges", "cone_edges", int, "friction cone edges"),
    ("--threshold", "threshold", float, "basis quality threshold of eq. 7"),
    ("--nmax", "nmax", int, "nth-finger tries per placement"),
    ("--time-budget", "time_budget", float, "seconds for the grasp search"),
    ("--hand", "hand", str, "hand: a name of `gbc hands` or a hand.yaml path (none: point contacts)"),
    ("--hand-grasps", "hand_grasps", int, "hand grasps returned, ranked"),
)


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "grasp",
        help="segment, fit, choose the handle and plan an n-finger force-closure grasp on it",
        description="Run the whole offline pipeline on a mesh and plan a force-closure grasp "
        "on the chosen handle with the paper's sufficient condition (every reported grasp "
        "is verified by an exact LP test).",
    )
    add_mesh_options(parser)
    from gbc_grasp.params import GraspParams

    defaults = GraspParams()
    for flag, field, kind, text in GRASP_OPTIONS:
        default = getattr(defaults, field)
        parser.add_argument(flag, type=kind, default=default, help=f"{text} (default {default})")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    from gbc_tools.pipeline import PipelineConfig, run_pipeline
    from gbc_tools.report import grasp_payload, grasp_summary, render_result

    mesh, factor = load_input_mesh(args)
    config = PipelineConfig(seed=args.seed)
    chosen = {field: getattr(args, flag.lstrip("-").replace("-", "_")) for flag, field, _, _ in GRASP_OPTIONS}
    config.grasp = dataclasses.replace(config.grasp, **chosen)
    result = run_pipeline(mesh, config, until="grasp")
    payload = grasp_payload(result, factor)
    payload.update(mu=args.mu, fingers=args.fingers, cone_edges=args.cone_edges)
    if args.png and result.segmented is not None:
        grasp = result.grasp
        hand = f"{args.fingers}-finger" if args.hand == "none" else args.hand
        title = (
            f"{mesh.object_id}: {hand} grasp, mu {args.mu}, eps {grasp.epsilon:.3g}"
            if grasp is not None
            else f"{mesh.object_id}: no grasp ({result.status.code.name})"
        )
        render_result(args.png, result, title=title)
        payload["png"] = str(args.png)
    summary = grasp_summary(result, factor, args.units)
    if not result.status.success and not getattr(args, "json", False):
        print(summary, file=sys.stderr)
        return exit_code(result.status)
    emit(args, payload, summary)
    return exit_code(result.status)
