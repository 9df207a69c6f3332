"""`gbc grasp MESH`: the whole offline pipeline, ending in a force-closure grasp on the handle.

JSON: success, message, code, object_id, handle_part (a label value of face_labels),
face_labels, mu, fingers, cone_edges, contacts (each position and OUTWARD unit surface
normal, in the input's units for position, and the face index), force_closure, epsilon
(Ferrari-Canny L1), basis_quality (eq. 7), timings (seconds per stage and total).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from gbc_bringup.commands.common import add_mesh_options, emit, load_input_mesh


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
    parser.add_argument(
        "--fingers",
        type=int,
        default=defaults.fingers,
        help=f"number of fingers, 3..10 (default {defaults.fingers})",
    )
    parser.add_argument(
        "--mu",
        type=float,
        default=defaults.friction_coefficient,
        help=f"friction coefficient (default {defaults.friction_coefficient})",
    )
    parser.add_argument(
        "--cone-edges",
        type=int,
        default=defaults.cone_edges,
        help=f"friction cone edges (default {defaults.cone_edges})",
    )
    parser.add_argument(
        "--threshold",
        type=float,
        default=defaults.threshold,
        help=f"basis quality threshold of eq. 7 (default {defaults.threshold})",
    )
    parser.add_argument(
        "--nmax",
        type=int,
        default=defaults.nmax,
        help=f"nth-finger tries per placement (default {defaults.nmax})",
    )
    parser.add_argument(
        "--time-budget",
        type=float,
        default=defaults.time_budget,
        help=f"seconds for the grasp search (default {defaults.time_budget})",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    from gbc_bringup.pipeline import PipelineConfig, run_pipeline
    from gbc_bringup.report import grasp_payload, grasp_summary, render_result

    mesh, factor = load_input_mesh(args)
    config = PipelineConfig(seed=args.seed)
    config.grasp = dataclasses.replace(
        config.grasp,
        fingers=args.fingers,
        friction_coefficient=args.mu,
        cone_edges=args.cone_edges,
        threshold=args.threshold,
        nmax=args.nmax,
        time_budget=args.time_budget,
    )
    result = run_pipeline(mesh, config, until="grasp")
    payload = grasp_payload(result, factor)
    payload.update(mu=args.mu, fingers=args.fingers, cone_edges=args.cone_edges)
    if args.png and result.segmented is not None:
        grasp = result.grasp
        title = (
            f"{mesh.object_id}: {args.fingers}-finger grasp, mu {args.mu}, eps {grasp.epsilon:.3g}"
            if grasp is not None
            else f"{mesh.object_id}: no grasp ({result.status.code.name})"
        )
        render_result(args.png, result, title=title)
        payload["png"] = str(args.png)
    summary = grasp_summary(result, factor, args.units)
    if not result.status.success and not getattr(args, "json", False):
        print(summary, file=sys.stderr)
        return 1
    emit(args, payload, summary)
    return 0 if result.status.success else 1
