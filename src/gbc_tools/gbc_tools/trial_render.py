"""Pictures of a simulated grasp (`gbc simulate --png/--gif`): the object and the hand's
collision meshes posed at recorded instants of a trial (gbc_physics `TrialResult.frames`).

Drawn with matplotlib (Agg) in the style of `gbc_tools.render`, not with MuJoCo's own
renderer: that needs OpenGL, which a headless machine lacks. Every frame shares one set of
axis limits, so the lift and shake show as motion.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gbc_common.colours import face_colours
from gbc_common.model import NO_HANDLE, ObjectMesh

# The phases of gbc_physics.trial in order; the last frame of each is drawn, the middle one
# of the shake, and then the end of the gravity test that moved the object most.
PHASES = ("pre_grasp", "approach", "close", "squeeze", "lift", "shake", "settle")
FRAME_SECONDS = 0.8  # per frame of the GIF


def key_frames(trial: Any) -> list[Any]:
    """About eight frames across the protocol: one per phase, then the worst gravity test."""
    by_phase: dict[str, list[Any]] = {}
    for frame in trial.frames:
        by_phase.setdefault(frame.phase, []).append(frame)
    chosen = []
    for phase in PHASES:
        frames = by_phase.get(phase, [])
        if frames:
            chosen.append(frames[len(frames) // 2] if phase == "shake" else frames[-1])
    gravity = [t for t in trial.tests if t.name.startswith("gravity") and by_phase.get(t.name)]
    if gravity:
        worst = max(gravity, key=lambda t: (t.displacement, t.rotation))
        chosen.append(by_phase[worst.name][-1])
    return chosen


def _scene(frame: Any, mesh: ObjectMesh, hand: Any) -> tuple[ObjectMesh, list[tuple[np.ndarray, np.ndarray]]]:
    from gbc_hands.posed import posed_links

    pose = frame.object_pose
    posed = ObjectMesh(mesh.vertices @ pose[:3, :3].T + pose[:3, 3], mesh.faces, mesh.object_id)
    return posed, posed_links(hand, frame.link_poses)


def _limits(scenes: Sequence[tuple[ObjectMesh, list]]) -> tuple[np.ndarray, float]:
    points = [m.vertices for m, _ in scenes] + [v for _, links in scenes for v, _ in links]
    stacked = np.concatenate(points)
    low, high = stacked.min(axis=0), stacked.max(axis=0)
    return 0.5 * (low + high), float(np.max(high - low)) or 1.0


def _draw(axes, scene: tuple[ObjectMesh, list], colours: np.ndarray, centre: np.ndarray, size: float,
          title: str) -> None:
    from gbc_tools.render import draw_hand, draw_mesh

    posed, links = scene
    draw_mesh(axes, posed, colours)
    draw_hand(axes, links, alpha=0.8)
    for set_limits, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        set_limits(c - 0.55 * size, c + 0.55 * size)
    axes.set_box_aspect((1, 1, 1))
    axes.view_init(elev=22, azim=-60)
    axes.set_axis_off()
    axes.set_title(title, fontsize=8)


def _title(frame: Any) -> str:
    return f"{frame.phase.replace('_', ' ')}, t = {frame.time:.2f} s"


def render_trial(
    mesh: ObjectMesh,
    hand: Any,
    trial: Any,
    png: str | Path | None = None,
    gif: str | Path | None = None,
    face_labels: np.ndarray | None = None,
    handle_part: int = NO_HANDLE,
    title: str = "",
) -> list[Path]:
    """Write a PNG strip and/or an animated GIF of the trial's key frames; the paths written.

    `mesh`: the object as simulated (its frame is the simulation's world); `hand`: the
    gbc_hands Hand whose links the frames pose.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = key_frames(trial)
    if not frames:
        return []
    scenes = [_scene(frame, mesh, hand) for frame in frames]
    centre, size = _limits(scenes)
    colours = face_colours(face_labels, mesh.face_count, handle_part)
    written = []
    if png is not None:
        figure = plt.figure(figsize=(2.4 * len(frames), 2.9), dpi=100)
        for index, (frame, scene) in enumerate(zip(frames, scenes, strict=True)):
            axes = figure.add_subplot(1, len(frames), index + 1, projection="3d")
            _draw(axes, scene, colours, centre, size, _title(frame))
        if title:
            figure.suptitle(title, fontsize=10)
        written.append(_save(figure, png))
        plt.close(figure)
    if gif is not None:
        from matplotlib.animation import FuncAnimation, PillowWriter

        figure = plt.figure(figsize=(4.5, 4.5), dpi=90)
        axes = figure.add_subplot(projection="3d")

        def show(index: int) -> None:
            axes.clear()
            _draw(axes, scenes[index], colours, centre, size,
                  f"{title}\n{_title(frames[index])}" if title else _title(frames[index]))

        animation = FuncAnimation(figure, show, frames=len(frames), interval=1000 * FRAME_SECONDS)
        path = Path(gif)
        path.parent.mkdir(parents=True, exist_ok=True)
        animation.save(path, writer=PillowWriter(fps=1.0 / FRAME_SECONDS))
        plt.close(figure)
        written.append(path)
    return written


def _save(figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, bbox_inches="tight")
    return path
