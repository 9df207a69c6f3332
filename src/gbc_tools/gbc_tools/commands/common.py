"""Options and output helpers shared by every `gbc` subcommand."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.errors import ErrorCode
from gbc_common.meshio import load_mesh, scaled, unit_scale
from gbc_common.model import ObjectMesh, Status

# What the caller must fix (the file, an option): exit 2; any other failure exits 1.
INPUT_ERRORS = frozenset({ErrorCode.INVALID_INPUT, ErrorCode.INVALID_PARAMETER})


def exit_code_of(code: ErrorCode) -> int:
    """The documented exit status of a failure code: 2 input or parameter error, 1 a
    failure of the pipeline (no handle, no grasp, timeout, ...), 0 for OK."""
    if code == ErrorCode.OK:
        return 0
    return 2 if code in INPUT_ERRORS else 1


def exit_code(status: Status) -> int:
    return 0 if status.success else exit_code_of(status.code)


def add_mesh_options(parser: argparse.ArgumentParser, png: bool = True) -> None:
    """MESH, --json, --units and (optionally) --png, the same for every stage command."""
    parser.add_argument("mesh", metavar="MESH", help="mesh file: PLY, OBJ, STL (or labelled NPZ)")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.add_argument(
        "--units",
        choices=("m", "mm"),
        default="m",
        help="units of the input mesh; outputs are reported in the same units (default m)",
    )
    if png:
        parser.add_argument("--png", metavar="OUT", type=Path, help="write a picture of the result")


def load_input_mesh(args: argparse.Namespace, limited: bool = True) -> tuple[ObjectMesh, float]:
    """The input mesh in metres, and the factor that turns metres back into input units;
    `limited` False for a mesh sent to a service, which applies its own limits.

    GbcError(INVALID_INPUT) for a file that cannot be read, is over the size limits or
    whose coordinates, in metres, lie outside the sane range (gbc_common.extent): an
    input error, exit 2.
    """
    from gbc_tools.pipeline import PipelineConfig

    to_metres = unit_scale(args.units)
    mesh = load_mesh(args.mesh, limits=PipelineConfig().size_limits() if limited else None)
    return scaled(mesh, to_metres).validate(), 1.0 / to_metres


def to_jsonable(value: Any) -> Any:
    """numpy arrays and scalars to lists and Python numbers; NaN and inf to null."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def emit(args: argparse.Namespace, payload: dict[str, Any], summary: str) -> None:
    """Print JSON when --json was given, else the human summary."""
    if getattr(args, "json", False):
        json.dump(to_jsonable(payload), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(summary)
