"""A picture of one depth view's result: the depth image, each object found, its parts'
fitted superquadrics and its best grasp."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gbc_common.camera import CameraIntrinsics, depth_in_metres
from gbc_common.colours import CONTACT_COLOUR, PART_COLOURS
from gbc_superquadric.mesh import superquadric_mesh
from gbc_tools.view_pipeline import ViewResult

SUPERQUADRIC_ROWS = 10  # latitude rows of each fit's dots
SUPERQUADRIC_DOTS = (0.55, 0.85, 1.0)


def render_view_result(path: Path, image: np.ndarray, encoding: str, camera: CameraIntrinsics,
                       result: ViewResult) -> Path:
    """Depth in grey, each object's pixels tinted and named, its parts' superquadrics as a
    wire of dots (the completed hidden side's shape), its best grasp's contacts as red dots
    joined by a line, hollow where a contact lies on the completed side (projected into the
    image)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    depth = depth_in_metres(image, encoding)
    finite = np.isfinite(depth)
    grey = np.zeros((*depth.shape, 3))
    if finite.any():
        low, high = np.percentile(depth[finite], [2, 98])
        grey[finite] = (1.0 - np.clip((depth[finite] - low) / max(high - low, 1e-9), 0, 1))[:, None] * 0.8
    figure, axes = plt.subplots(figsize=(8, 8 * camera.height / camera.width))
    rgb = grey.reshape(-1, 3)
    for index, item in enumerate(result.objects):
        rgb[item.indices] = 0.4 * rgb[item.indices] + 0.6 * PART_COLOURS[index % len(PART_COLOURS)]
    axes.imshow(rgb.reshape(grey.shape))
    def project(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pixels = points @ camera.matrix.T
        return pixels[:, 0] / pixels[:, 2], pixels[:, 1] / pixels[:, 2]

    for item in result.objects:
        segmented = item.result.segmented if item.result is not None else None
        for part in segmented.parts if segmented is not None else []:
            if part.superquadric is not None and not part.superquadric.degenerate:
                u, v = project(superquadric_mesh(part.superquadric, SUPERQUADRIC_ROWS)[0])
                axes.plot(u, v, ".", color=SUPERQUADRIC_DOTS, markersize=1.5, alpha=0.7)
        rows, cols = np.divmod(item.indices, camera.width)
        label = f"{item.object_id.rsplit('/', 1)[-1]}: {item.status.code.name}"
        axes.text(float(np.median(cols)), float(rows.min()) - 4, label, color="white", fontsize=8,
                  ha="center", va="bottom", bbox={"facecolor": "black", "alpha": 0.6, "pad": 1})
        grasps = item.result.grasps if item.result is not None else []
        if grasps:
            u, v = project(np.array([c.position for c in grasps[0].contacts]))
            seen = np.array([c.seen for c in grasps[0].contacts])
            axes.plot(u, v, "-", color=CONTACT_COLOUR, linewidth=1.5)
            axes.plot(u[seen], v[seen], "o", color=CONTACT_COLOUR, markersize=5)
            axes.plot(u[~seen], v[~seen], "o", markerfacecolor="none", markeredgecolor=CONTACT_COLOUR,
                      markersize=7, markeredgewidth=1.5)
    axes.set_xlim(-0.5, camera.width - 0.5)  # fits reaching outside the image stay cut at its edge
    axes.set_ylim(camera.height - 0.5, -0.5)
    axes.set_title(f"{result.view_id}: {len(result.objects)} object(s)", fontsize=10)
    axes.axis("off")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return Path(path)
