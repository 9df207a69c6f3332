"""`gbc segment MESH`: split a mesh into parts at deep concavities (paper section 4.1)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from gbc_tools.commands.common import add_mesh_options

    parser = subparsers.add_parser(
        "segment",
        help="segment a mesh into parts",
        description="Segment the mesh into parts at deep concavities. --json prints "
        "face_labels (one per input face, input order), parts (id, face_count, area in "
        "input units^2) and time_s.",
    )
    add_mesh_options(parser)
    parser.add_argument("--seed", type=int, default=0, help="seed of the feature sampling")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    from gbc_common.errors import GbcError
    from gbc_tools.commands.common import emit, load_input_mesh
    from gbc_tools.pipeline import PipelineConfig, run_pipeline

    mesh, factor = load_input_mesh(args)
    result = run_pipeline(mesh, PipelineConfig(seed=args.seed), until="segment")
    if not result.status.success:
        raise GbcError(result.status.code, result.status.message)
    segmented = result.segmented
    parts = [
        {"id": part.label, "face_count": part.face_count, "area": part.area * factor**2}
        for part in segmented.parts
    ]
    payload = {
        "object_id": mesh.object_id,
        "units": args.units,
        "face_labels": segmented.face_labels,
        "parts": parts,
        "time_s": result.timings["segmentation"],
    }
    if args.png:
        from gbc_tools.render import render_object

        render_object(
            args.png, mesh, segmented.face_labels, title=f"{mesh.object_id}: {len(parts)} parts"
        )
        payload["png"] = str(args.png)
    lines = [f"{mesh.object_id}: {len(parts)} parts in {1000 * payload['time_s']:.1f} ms"]
    lines += [
        f"  part {p['id']}: {p['face_count']} faces, area {p['area']:.4g} {args.units}^2"
        for p in parts
    ]
    emit(args, payload, "\n".join(lines))
    return 0
