"""`gbc handle MESH`: segment, fit superquadrics and pick the part a person grasps."""

from __future__ import annotations

import argparse

from gbc_tools.commands.common import add_mesh_options, emit, load_input_mesh


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "handle",
        help="segment, fit and choose the handle (natural grasping component)",
        description="Run segmentation, superquadric fitting and the handle classifier on a mesh.",
    )
    add_mesh_options(parser)
    parser.add_argument(
        "--reduction",
        choices=("round_robin", "pairwise"),
        default=None,
        help="how many-part objects are reduced (default: the HandleParams default)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from gbc_common.errors import GbcError
    from gbc_tools.pipeline import PipelineConfig, run_pipeline

    mesh, _ = load_input_mesh(args)  # handle choice has no lengths: nothing to scale back
    config = PipelineConfig(seed=args.seed)
    if args.reduction is not None:
        config.handle = dataclasses.replace(config.handle, reduction=args.reduction)
    result = run_pipeline(mesh, config, until="handle")
    if not result.status.success:
        raise GbcError(result.status.code, result.status.message)
    segmented = result.segmented
    parts = [
        {
            "label": part.label,
            "score": part.handle_score,
            "face_count": part.face_count,
            "model_class": part.superquadric.model_class.label if part.superquadric else None,
            "degenerate": bool(part.superquadric.degenerate) if part.superquadric else None,
        }
        for part in segmented.parts
    ]
    payload = {
        "object_id": mesh.object_id,
        "handle_part": segmented.handle_part,
        "reduction": config.handle.reduction,
        "parts": parts,
        "face_labels": segmented.face_labels,
        "time_s": result.timings.get("total"),
        "timings": result.timings,
    }
    if args.png:
        from gbc_tools.render import render_object

        render_object(
            args.png,
            mesh,
            segmented.face_labels,
            segmented.handle_part,
            title=f"{mesh.object_id}: handle = part {segmented.handle_part}",
        )
        payload["png"] = str(args.png)
    lines = [f"{mesh.object_id}: {len(parts)} parts, handle = part {segmented.handle_part}"]
    lines += [
        f"  part {p['label']}: score {p['score']:.3f}  {p['model_class']}  {p['face_count']} faces"
        + ("  <- handle" if p["label"] == segmented.handle_part else "")
        for p in parts
    ]
    lines.append(f"  time {payload['time_s']:.3f} s (handle stage {result.timings['handle']:.4f} s)")
    emit(args, payload, "\n".join(lines))
    return 0
