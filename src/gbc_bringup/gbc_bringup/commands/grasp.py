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
    status, segmented, grasp = result.status, result.segmented, result.grasp
    payload = {
        "success": bool(status.success),
        "message": status.message,
        "code": status.code.name,
        "object_id": mesh.object_id,
        "handle_part": segmented.handle_part if segmented is not None else None,
        "face_labels": segmented.face_labels if segmented is not None else None,
        "mu": args.mu,
        "fingers": args.fingers,
        "cone_edges": args.cone_edges,
        "normal_convention": "outward",
        "contacts": [],
        "force_closure": False,
        "epsilon": -1.0,
        "basis_quality": 0.0,
        "timings": result.timings,
    }
    if grasp is not None:
        payload.update(
            contacts=[
                {"finger": c.finger, "position": c.position * factor, "normal": c.normal, "face": c.face}
                for c in grasp.contacts
            ],
            force_closure=grasp.force_closure,
            epsilon=grasp.epsilon,
            basis_quality=grasp.basis_quality,
        )
    if args.png and segmented is not None:
        from gbc_bringup.render import render_object

        title = (
            f"{mesh.object_id}: {args.fingers}-finger grasp, mu {args.mu}, eps {grasp.epsilon:.3g}"
            if grasp is not None
            else f"{mesh.object_id}: no grasp ({status.code.name})"
        )
        render_object(
            args.png,
            mesh,
            segmented.face_labels,
            segmented.handle_part,
            contacts=grasp.contacts if grasp is not None else (),
            friction_coefficient=args.mu,
            title=title,
        )
        payload["png"] = str(args.png)
    if status.success:
        lines = [
            f"{mesh.object_id}: {args.fingers}-finger force-closure grasp on part "
            f"{segmented.handle_part}, mu {args.mu}: epsilon {grasp.epsilon:.4g}, "
            f"basis quality {grasp.basis_quality:.3g}"
        ]
        lines += [
            f"  finger {c['finger']}: position {_fmt(c['position'])} normal (outward) "
            f"{_fmt(c['normal'])} face {c['face']}"
            for c in payload["contacts"]
        ]
        lines.append("  timings: " + ", ".join(f"{k} {v:.3f} s" for k, v in result.timings.items()))
        summary = "\n".join(lines)
    else:
        summary = f"{mesh.object_id}: no grasp [{status.code.name}]: {status.message}"
        if not getattr(args, "json", False):
            print(summary, file=sys.stderr)
            return 1
    emit(args, payload, summary)
    return 0 if status.success else 1


def _fmt(vector) -> str:
    return "(" + ", ".join(f"{float(x):.4g}" for x in vector) + ")"
