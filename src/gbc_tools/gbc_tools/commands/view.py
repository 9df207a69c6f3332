"""`gbc view DEPTH --camera-info YAML`: grasp every object on the table of one depth image."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

MAX_DEPTH_PIXELS = 4096 * 4096  # far above any depth camera's resolution

def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "view",
        help="split one depth image into the objects on its table and grasp each",
        description="Read a depth image (.npy: float metres or uint16 millimetres; .png: 16-bit "
        "millimetres, as ROS drivers write 16UC1), remove the support plane, cluster the rest into "
        "objects and run the pipeline on each, as seen from that one camera. Results are in the "
        "camera's optical frame (z forward, x right, y down), in metres; object ids are "
        "<view>/object_<k>, left to right in the image.",
    )
    parser.add_argument("depth", metavar="DEPTH", type=Path, help="depth image: .npy or 16-bit .png")
    parser.add_argument("--camera-info", type=Path, metavar="YAML",
                        help="camera calibration YAML (camera_calibration's format: image_width, "
                        "image_height, camera_matrix.data)")
    parser.add_argument("--intrinsics", type=float, nargs=4, metavar=("FX", "FY", "CX", "CY"),
                        help="pinhole intrinsics in pixels, instead of --camera-info")
    parser.add_argument("--view-id", default=None, help="id of the view (default: the file's stem)")
    parser.add_argument("--hand", default="franka_hand", help="hand to grasp with (default franka_hand)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
    parser.add_argument("--png", type=Path, metavar="OUT", help="write the view with each object and grasp")
    parser.set_defaults(func=run)
    return parser


def read_depth(path: Path) -> tuple[np.ndarray, str]:
    """The image and its REP 118 encoding (16UC1 millimetres or 32FC1 metres)."""
    from PIL import Image

    from gbc_common.errors import ErrorCode, GbcError

    try:
        if path.suffix.lower() == ".npy":
            mapped = np.load(path, mmap_mode="r", allow_pickle=False)  # its size, before reading it
            if mapped.size > MAX_DEPTH_PIXELS:
                raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: a depth image of shape {mapped.shape}, "
                               f"more than {MAX_DEPTH_PIXELS} pixels")
            image = np.array(mapped)
        elif path.suffix.lower() == ".png":
            with Image.open(path) as png:
                if png.width * png.height > MAX_DEPTH_PIXELS:  # refused before it is decoded
                    raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: a depth image of {png.width} x "
                                   f"{png.height} pixels, more than {MAX_DEPTH_PIXELS}")
                image = np.array(png)
        else:
            raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: depth images are .npy or .png")
    except (OSError, ValueError, EOFError, Image.DecompressionBombError) as error:  # EOFError: an empty .npy
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: cannot read a depth image: "
                       f"{error or type(error).__name__}") from None
    if image.ndim != 2:
        raise GbcError(ErrorCode.INVALID_INPUT,
                       f"{path}: a depth image has one channel, got shape {image.shape}")
    if image.dtype == np.uint16:
        return image, "16UC1"
    if np.issubdtype(image.dtype, np.floating):
        return image, "32FC1"
    raise GbcError(ErrorCode.INVALID_INPUT, f"{path}: depth of type {image.dtype}: uint16 (mm) or float (m)")


def read_camera(args: argparse.Namespace, width: int, height: int):
    from gbc_common.camera import CameraIntrinsics
    from gbc_common.errors import ErrorCode, GbcError

    if (args.camera_info is None) == (args.intrinsics is None):
        raise GbcError(ErrorCode.INVALID_PARAMETER, "give the camera: --camera-info YAML or --intrinsics")
    if args.intrinsics is not None:
        fx, fy, cx, cy = args.intrinsics
        return CameraIntrinsics(width, height, fx, fy, cx, cy)
    import yaml

    try:
        info = yaml.safe_load(args.camera_info.read_text())
        camera = CameraIntrinsics.from_k(int(info["image_width"]), int(info["image_height"]),
                                         info["camera_matrix"]["data"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as error:
        raise GbcError(ErrorCode.INVALID_INPUT, f"{args.camera_info}: not a camera calibration YAML "
                       f"({type(error).__name__}: {error})") from None
    return camera  # its size is checked against the image's by depth_image_points


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from gbc_common.camera import depth_image_points
    from gbc_common.errors import GbcError
    from gbc_tools.commands.common import emit
    from gbc_tools.pipeline import PipelineConfig
    from gbc_tools.report import grasp_payload
    from gbc_tools.view_pipeline import run_view_pipeline

    image, encoding = read_depth(args.depth)
    camera = read_camera(args, image.shape[1], image.shape[0])
    points = depth_image_points(image, encoding, camera)
    config = PipelineConfig(seed=args.seed)
    config.grasp = dataclasses.replace(config.grasp, hand=args.hand)
    view_id = args.view_id or args.depth.stem
    result = run_view_pipeline(points, view_id, config)
    if not result.status.success:
        raise GbcError(result.status.code, result.status.message)
    objects = []
    for item in result.objects:
        entry = grasp_payload(item.result, 1.0) if item.result is not None else {
            "success": False, "code": item.status.code.name, "message": item.status.message, "grasps": []}
        entry.pop("face_labels", None)
        objects.append({**entry, "object_id": item.object_id, "seen_points": len(item.points),
                        "time_s": item.seconds})
    payload = {"view_id": view_id, "frame": "camera optical frame", "units": "m",
               "plane": None if result.plane is None else result.plane.tolist(), "objects": objects,
               "split_s": result.split_seconds}
    if args.png:
        from gbc_tools.view_render import render_view_result

        render_view_result(args.png, image, encoding, camera, result)
        payload["png"] = str(args.png)
    lines = [f"{view_id}: {len(objects)} object(s) on the table"]
    lines += [f"  {o['object_id']}: {o['code']}"
              + (f" ({len(o['grasps'])} grasps)" if o["grasps"] else f": {o['message']}") for o in objects]
    emit(args, payload, "\n".join(lines))
    return 0
