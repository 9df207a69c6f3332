"""`gbc hands`: the hands `gbc grasp --hand`, `gbc call --hand` and `grasp.hand` accept.

One row per hand: name, kind, fingers, actuated DOF, description and licence file, first
`none` (free-floating point contacts, `grasp.fingers` of them), then the shipped
descriptions and those of GBC_HAND_PATH folders. Only the YAML of each hand is read (no
kinematics are built). A description that cannot be read is listed with its error and
makes the command exit 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from gbc_common.errors import GbcError
from gbc_tools.commands.common import emit

POINT_CONTACTS = {
    "name": "none",
    "kind": "point_contacts",
    "fingers": None,  # grasp.fingers, 3..10
    "actuated_dof": 0,
    "description": "free-floating hard point contacts with friction (the paper's hand); "
    "grasp.fingers of them",
    "licence": "",
    "directory": "",
}


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "hands", help="list the robot hands a grasp can be planned for", description=__doc__.splitlines()[0]
    )
    parser.add_argument("names", nargs="*", metavar="NAME", help="only these hands (default: all)")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.set_defaults(func=run)
    return parser


def hand_row(name: str) -> dict[str, Any]:
    """The listing of one hand; a broken description gives a row with `error`."""
    from gbc_hands import load_hand_spec, resolve_hand

    if name == POINT_CONTACTS["name"]:
        return dict(POINT_CONTACTS)
    path = resolve_hand(name)  # an unknown name raises: a usage error
    try:
        spec = load_hand_spec(path)
    except GbcError as error:
        return {"name": name, "error": str(error), "directory": str(path.parent)}
    return {
        "name": spec.name,
        "kind": spec.kind,
        "fingers": len(spec.fingers),
        "actuated_dof": len(spec.actuated_joints),
        "description": spec.description,
        "licence": str(spec.directory / spec.licence) if spec.licence else "",
        "directory": str(spec.directory),
    }


def run(args: argparse.Namespace) -> int:
    from gbc_hands import hand_names

    names = args.names or [POINT_CONTACTS["name"], *hand_names()]
    rows = [hand_row(name) for name in names]
    lines = [f"{'name':16s} {'kind':15s} {'fingers':>7s} {'DOF':>3s}  description"]
    for row in rows:
        if "error" in row:
            lines.append(f"{row['name']:16s} BROKEN: its description cannot be read (below)")
            continue
        fingers = "3-10" if row["fingers"] is None else str(row["fingers"])
        kind, dof = row["kind"], row["actuated_dof"]
        lines.append(f"{row['name']:16s} {kind:15s} {fingers:>7s} {dof:3d}  {row['description']}")
        if row["licence"]:
            lines.append(f"{'':16s} licence: {row['licence']}")
    emit(args, {"hands": rows}, "\n".join(lines))
    broken = [row for row in rows if "error" in row]
    for row in broken:
        print(f"gbc hands: error [INVALID_PARAMETER]: {row['error']}", file=sys.stderr)
    return 2 if broken else 0
