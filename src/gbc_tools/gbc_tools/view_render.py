"""A picture of one depth view's result: the depth image, each object found, its best grasp."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gbc_common.camera import CameraIntrinsics, depth_in_metres
from gbc_common.colours import CONTACT_COLOUR, PART_COLOURS
from gbc_tools.view_pipeline import ViewResult


def render_view_result(path: Path, image: np.ndarray, encoding: str, camera: CameraIntrinsics,
                       result: ViewResult) -> Path:
    """Depth in grey, each object's pixels tinted and named, its best grasp's contacts as
    red dots joined by a line (projected into the image)."""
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
    for item in result.objects:
        rows, cols = np.divmod(item.indices, camera.width)
        label = f"{item.object_id.rsplit('/', 1)[-1]}: {item.status.code.name}"
        axes.text(float(np.median(cols)), float(rows.min()) - 4, label, color="white", fontsize=8,
                  ha="center", va="bottom", bbox={"facecolor": "black", "alpha": 0.6, "pad": 1})
        grasps = item.result.grasps if item.result is not None else []
        if grasps:
            contacts = np.array([c.position for c in grasps[0].contacts])
            pixels = contacts @ camera.matrix.T
            u, v = pixels[:, 0] / pixels[:, 2], pixels[:, 1] / pixels[:, 2]
            axes.plot(u, v, "-", color=CONTACT_COLOUR, linewidth=1.5)
            axes.plot(u, v, "o", color=CONTACT_COLOUR, markersize=5)
    axes.set_title(f"{result.view_id}: {len(result.objects)} object(s)", fontsize=10)
    axes.axis("off")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return Path(path)
