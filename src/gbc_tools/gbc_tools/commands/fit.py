"""`gbc fit MESH`: segment the mesh, then fit one tapered/bent superquadric per part."""

from __future__ import annotations

import argparse
from pathlib import Path

from gbc_tools.commands.common import add_mesh_options


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "fit",
        help="segment and fit a superquadric to every part",
        description="Run segmentation, then fit a superquadric with tapering and bending to "
        "every part. Lengths are reported in the input's units.",
    )
    add_mesh_options(parser)
    parser.add_argument("--points", type=int, default=None, help="surface samples per part")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.add_argument(
        "--surfaces",
        metavar="DIR",
        type=Path,
        help="write each part's fitted surface (taper and bend applied) as DIR/part_<label>.ply, "
        "in the input's frame and units",
    )
    parser.add_argument(
        "--surface-resolution",
        type=int,
        default=24,
        help="latitude rows of each written surface (about 8 x rows^2 triangles; default 24)",
    )
    parser.set_defaults(func=run)
    return parser


def part_payload(part, seconds: float, factor: float) -> dict:
    sq = part.superquadric
    return {
        "label": part.label,
        "face_count": part.face_count,
        "model_class": sq.model_class.label,
        "a1": sq.a1 * factor,
        "a2": sq.a2 * factor,
        "a3": sq.a3 * factor,
        "e1": sq.e1,
        "e2": sq.e2,
        "kx": sq.kx,
        "ky": sq.ky,
        "bend": sq.bend,
        "position": sq.position * factor,
        "orientation": sq.orientation,
        "residual": sq.residual * factor,
        "degenerate": bool(sq.degenerate),
        "time_s": seconds,
    }


def write_surfaces(segmented, directory: Path, factor: float, resolution: int) -> list[str]:
    """One closed PLY per fitted part, vertices scaled by `factor` (metres to input units)."""
    from gbc_common.meshio import save_mesh, scaled
    from gbc_common.model import ObjectMesh
    from gbc_superquadric.mesh import superquadric_mesh

    paths = []
    for part in segmented.parts:
        surface = ObjectMesh(*superquadric_mesh(part.superquadric, resolution), segmented.mesh.object_id)
        paths.append(str(save_mesh(scaled(surface, factor), directory / f"part_{part.label}.ply")))
    return paths


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from gbc_common.errors import ErrorCode, GbcError
    from gbc_superquadric.fit import fit_parts_timed
    from gbc_tools.commands.common import emit, load_input_mesh
    from gbc_tools.pipeline import PipelineConfig, run_pipeline

    if args.surfaces is not None and args.surface_resolution < 3:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            f"--surface-resolution must be >= 3, got {args.surface_resolution}",
        )
    mesh, factor = load_input_mesh(args)
    config = PipelineConfig(seed=args.seed)
    if args.points is not None:
        config.fit = dataclasses.replace(config.fit, point_count=args.points)
    result = run_pipeline(mesh, config, until="segment")
    if not result.status.success:
        raise GbcError(result.status.code, result.status.message)
    segmented, times = fit_parts_timed(result.segmented, config.seeded(config.fit).validate())
    parts = [part_payload(part, t, factor) for part, t in zip(segmented.parts, times, strict=True)]
    payload = {
        "object_id": mesh.object_id,
        "units": args.units,
        "parts": parts,
        "face_labels": segmented.face_labels,
        "time_s": sum(times),
        "timings": {**result.timings, "superquadric": sum(times)},
    }
    if args.surfaces is not None:
        payload["surfaces"] = write_surfaces(
            segmented, args.surfaces, factor, args.surface_resolution
        )
    if args.png:
        from gbc_tools.render import render_object

        render_object(
            args.png,
            mesh,
            segmented.face_labels,
            superquadrics=[p.superquadric for p in segmented.parts],
            title=f"{mesh.object_id}: {len(parts)} superquadrics",
        )
        payload["png"] = str(args.png)
    lines = [f"{mesh.object_id}: {len(parts)} parts"]
    lines += [
        f"  part {p['label']}: {p['model_class']:16s} a=({p['a1']:.4g}, {p['a2']:.4g}, "
        f"{p['a3']:.4g}) e=({p['e1']:.2f}, {p['e2']:.2f}) k=({p['kx']:.2f}, {p['ky']:.2f}) "
        f"bend={p['bend']:.2f}  residual {p['residual']:.3g}  {1000 * p['time_s']:.1f} ms"
        + ("  (degenerate)" if p["degenerate"] else "")
        for p in parts
    ]
    if args.surfaces is not None:
        lines.append(f"  surfaces: {len(parts)} PLY files in {args.surfaces}")
    emit(args, payload, "\n".join(lines))
    return 0
