"""`gbc objects`: list and export the object library and the shared real meshes.

The listing always includes the shared real meshes (named `shared:<file stem>`) after the
procedural ones, when their folder exists. `--export DIR` writes each selected object as
`<object id>.<format>` for every `--format` (npz is the labelled format of
gbc_common.meshio; ply/obj/stl carry the geometry only), in `--units`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import LabelledMesh, save_labelled, save_mesh, scaled, unit_scale
from gbc_objects import catalog, make_object, shared_objects
from gbc_tools.commands.common import emit

SHARED_PREFIX = "shared:"
FORMATS = ("npz", "ply", "obj", "stl")


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "objects",
        help="list and export the object library",
        description=__doc__.splitlines()[0],
    )
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.add_argument(
        "--units",
        choices=("m", "mm"),
        default="m",
        help="units of the exported coordinates and listed sizes (default m)",
    )
    parser.add_argument(
        "--name",
        nargs="+",
        metavar="NAME",
        help="only these objects (catalogue names, or shared:<stem> for a real mesh)",
    )
    parser.add_argument("--seed", type=int, default=0, help="proportion seed (default 0)")
    parser.add_argument(
        "--vertices",
        type=int,
        metavar="N",
        help="target vertex count of the procedural objects (within 10 %%)",
    )
    parser.add_argument("--export", type=Path, metavar="DIR", help="write the objects here")
    parser.add_argument(
        "--format",
        nargs="+",
        choices=FORMATS,
        default=["npz"],
        help="export formats (default npz, the labelled format)",
    )
    parser.add_argument("--no-shared", action="store_true", help="leave out the shared real meshes")
    parser.set_defaults(func=run)
    return parser


def _selected(args: argparse.Namespace) -> list[tuple[str, LabelledMesh]]:
    """(listed name, object) for every object the arguments select, in catalogue order."""
    wanted = set(args.name or [])
    known = set(catalog())
    unknown = {n for n in wanted if n not in known and not n.startswith(SHARED_PREFIX)}
    if unknown:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER,
            f"unknown object(s) {sorted(unknown)}; known: {', '.join(catalog())}, or {SHARED_PREFIX}<stem>",
        )
    chosen = [
        (name, make_object(name, args.seed, args.vertices))
        for name in catalog()
        if not wanted or name in wanted
    ]
    wants_shared = any(n.startswith(SHARED_PREFIX) for n in wanted)
    if not args.no_shared and (not wanted or wants_shared):
        try:
            real = shared_objects()
        except GbcError:
            if wants_shared:
                raise
            real = []  # listing works without the shared folder
        for labelled in real:
            name = SHARED_PREFIX + labelled.mesh.object_id
            if not wanted or name in wanted:
                chosen.append((name, labelled))
        missing = {n for n in wanted if n.startswith(SHARED_PREFIX)} - {n for n, _ in chosen}
        if missing:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"no shared object {sorted(missing)}")
    return chosen


def _row(name: str, labelled: LabelledMesh, to_units: float) -> dict:
    mesh = labelled.mesh
    extent = (mesh.vertices.max(axis=0) - mesh.vertices.min(axis=0)) * to_units
    counts = np.bincount(labelled.face_part, minlength=len(labelled.part_names))
    return {
        "name": name,
        "object_id": mesh.object_id,
        "source": "shared" if name.startswith(SHARED_PREFIX) else "procedural",
        "parts": labelled.part_names,
        "part_faces": counts.tolist(),
        "handle_parts": labelled.handle_parts,
        "vertices": mesh.vertex_count,
        "faces": mesh.face_count,
        "extent": extent.tolist(),
    }


def _export(labelled: LabelledMesh, folder: Path, formats: list[str], to_units: float) -> list[str]:
    mesh = scaled(labelled.mesh, to_units)
    written = []
    for suffix in formats:
        path = folder / f"{mesh.object_id}.{suffix}"
        if suffix == "npz":
            in_units = LabelledMesh(mesh, labelled.face_part, labelled.part_names, labelled.handle_parts)
            save_labelled(in_units, path, units="m" if to_units == 1.0 else "mm")
        else:
            save_mesh(mesh, path)
        written.append(str(path))
    return written


def run(args: argparse.Namespace) -> int:
    to_units = 1.0 / unit_scale(args.units)
    chosen = _selected(args)
    rows = [_row(name, labelled, to_units) for name, labelled in chosen]
    written: list[str] = []
    if args.export is not None:
        for _, labelled in chosen:
            written += _export(labelled, args.export, args.format, to_units)
    lines = [f"{'name':24s} {'vertices':>8s} {'faces':>7s}  {'handle':14s} parts"]
    for row in rows:
        lines.append(
            f"{row['name']:24s} {row['vertices']:8d} {row['faces']:7d}  "
            f"{','.join(row['handle_parts']):14s} {', '.join(row['parts'])}"
        )
    if written:
        lines.append(f"wrote {len(written)} files to {args.export}")
    payload = {"units": args.units, "seed": args.seed, "objects": rows, "written": written}
    emit(args, payload, "\n".join(lines))
    return 0
