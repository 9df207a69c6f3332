"""What a batch runs on: a folder of mesh files, or a manifest (CSV or JSONL) of them.

A manifest row has `path` (relative to the manifest's folder unless absolute) and
optionally `units` (m or mm), `object_id` (default: the file's stem) and `pose` (the
object's pose in the frame the answer should be in: x y z qx qy qz qw, CSV as seven
space-separated numbers). Object ids are unique within a batch.
"""

from __future__ import annotations

import csv
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import MESH_SUFFIXES

UNITS = ("m", "mm")


@dataclass(frozen=True)
class BatchItem:
    path: Path
    object_id: str
    units: str = "m"
    pose: tuple[float, ...] | None = None  # x y z qx qy qz qw

    def content_hash(self, data: bytes | None = None) -> str:
        """sha256 of the file's bytes (`data`, else read now), its units and pose: the row
        key a resume looks for."""
        digest = hashlib.sha256(self.path.read_bytes() if data is None else data)
        digest.update(json.dumps([self.units, self.pose]).encode())
        return digest.hexdigest()


def read_items(source: str | Path) -> list[BatchItem]:
    """The batch's objects; GbcError(INVALID_INPUT) naming the file, line and problem."""
    source = Path(source)
    if source.is_dir():
        files = sorted(p for p in source.iterdir() if p.suffix.lower() in {*MESH_SUFFIXES, ".npz"})
        items = [BatchItem(p, p.stem) for p in files]
    elif source.suffix.lower() == ".csv":
        with source.open(newline="") as handle:
            items = [_item(source, row, f"line {n}") for n, row in enumerate(csv.DictReader(handle), start=2)]
    elif source.suffix.lower() == ".jsonl":
        items = []
        for n, line in enumerate(source.read_text().splitlines(), start=1):
            if line.strip():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError as error:
                    raise GbcError(ErrorCode.INVALID_INPUT,
                                   f"{source}: line {n}: not JSON ({error})") from None
                items.append(_item(source, row, f"line {n}"))
    elif not source.exists():
        raise GbcError(ErrorCode.INVALID_INPUT, f"batch input not found: {source}")
    else:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"{source}: a batch input is a folder of meshes or a .csv / .jsonl manifest")
    if not items:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{source}: no mesh files to run")
    seen: dict[str, Path] = {}
    for item in items:
        if item.object_id in seen:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{source}: object id {item.object_id!r} is given "
                           f"twice ({seen[item.object_id].name}, {item.path.name})")
        seen[item.object_id] = item.path
    return items


def _item(manifest: Path, row: dict, where: str) -> BatchItem:
    if not isinstance(row, dict) or not row.get("path"):
        raise GbcError(ErrorCode.INVALID_INPUT, f"{manifest}: {where}: no path")
    path = Path(row["path"])
    path = path if path.is_absolute() else manifest.parent / path
    if not path.is_file():
        raise GbcError(ErrorCode.INVALID_INPUT, f"{manifest}: {where}: mesh file not found: {path}")
    units = row.get("units") or "m"
    if units not in UNITS:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{manifest}: {where}: units {units!r}, not one of {UNITS}")
    pose = row.get("pose") or None
    if isinstance(pose, str):
        pose = pose.split()
    if pose is not None:
        try:
            pose = tuple(float(v) for v in pose)
        except (TypeError, ValueError):
            pose = ()
        if len(pose) != 7:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{manifest}: {where}: pose needs 7 numbers "
                           "(x y z qx qy qz qw)")
    return BatchItem(path, str(row.get("object_id") or path.stem), units, pose)
