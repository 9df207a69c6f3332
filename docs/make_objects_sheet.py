"""Draw docs/objects.png: every library object (and the shared real meshes), handle in black.

Run from the repository root:
  PYTHONPATH=src/gbc_common:src/gbc_objects:src/gbc_tools .venv/bin/python docs/make_objects_sheet.py
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from gbc_common.meshio import LabelledMesh
from gbc_objects import catalog, make_object, shared_objects
from gbc_tools.render import render_object


def one_handle_label(labelled: LabelledMesh) -> tuple:
    """Face labels with every handle part merged into the first, and that label."""
    labels = labelled.face_part.copy()
    handle = labelled.handle_labels[0]
    labels[labelled.handle_face_mask()] = handle
    return labels, handle


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("objects.png"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vertices", type=int, default=3000)
    args = parser.parse_args()
    objects = [make_object(name, args.seed, args.vertices) for name in catalog()]
    objects += shared_objects()
    columns = 6
    rows = math.ceil(len(objects) / columns)
    figure = plt.figure(figsize=(2.6 * columns, 2.8 * rows), dpi=100)
    for index, labelled in enumerate(objects):
        print(f"drawing {labelled.mesh.object_id}", file=sys.stderr)
        axes = figure.add_subplot(rows, columns, index + 1, projection="3d")
        labels, handle = one_handle_label(labelled)
        name = labelled.mesh.object_id
        render_object(None, labelled.mesh, labels, handle, title=name, axes=axes)
    figure.suptitle("GBC object library: ground-truth parts, the handle in black", fontsize=14)
    figure.tight_layout()
    figure.savefig(args.out)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
