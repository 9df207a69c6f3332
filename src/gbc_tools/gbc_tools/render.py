"""Pictures of results: the mesh coloured by part, the handle in black (as in the paper's
figures), fitted superquadrics as wireframes, contacts with their friction cones, and the
hand at its grasp and pre-grasp.

matplotlib (Agg) only, so it works headless. Large meshes are drawn at most
`MAX_DRAWN_FACES` faces (an even subset), which keeps a 180k-vertex picture to seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gbc_common.colours import CONTACT_COLOUR, HAND_COLOUR, SUPERQUADRIC_COLOUR, face_colours
from gbc_common.geometry import face_normals
from gbc_common.model import NO_HANDLE, Contact, ObjectMesh, Superquadric

MAX_DRAWN_FACES = 40_000
LIGHT = np.array([0.4, -0.5, 0.77])


def draw_mesh(axes, mesh: ObjectMesh, colours: np.ndarray, alpha: float = 1.0) -> None:
    """Lambert-shaded triangles on a 3-D axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = np.arange(mesh.face_count)
    if faces.size > MAX_DRAWN_FACES:
        faces = faces[:: int(np.ceil(faces.size / MAX_DRAWN_FACES))]
    normals = face_normals(mesh)[faces]
    shade = 0.45 + 0.55 * np.abs(normals @ (LIGHT / np.linalg.norm(LIGHT)))
    rgb = np.clip(colours[faces] * shade[:, None], 0, 1)
    collection = Poly3DCollection(mesh.vertices[mesh.faces[faces]], linewidths=0, alpha=alpha)
    collection.set_facecolor(rgb)
    axes.add_collection3d(collection)


def draw_superquadric(axes, superquadric: Superquadric, colour=SUPERQUADRIC_COLOUR) -> None:
    from gbc_superquadric import superquadric_mesh

    vertices, faces = superquadric_mesh(superquadric)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)[::3]
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    axes.add_collection3d(Line3DCollection(vertices[edges], colors=[colour], linewidths=0.3, alpha=0.6))


def draw_contacts(
    axes, contacts: Sequence[Contact], friction_coefficient: float | None, scale: float
) -> None:
    """Contacts as red dots; friction cones as lines from the contact along -normal (the
    direction the finger pushes), opening with half-angle atan(mu)."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    from gbc_grasp.wrench import friction_cone_edges

    mu = 0.5 if friction_coefficient is None else friction_coefficient
    segments = []
    for contact in contacts:
        for direction in friction_cone_edges(contact.normal, mu, 12):
            # The cone opens outside the object, around the finger pushing along -normal.
            segments.append([contact.position - scale * direction, contact.position])
    if segments:
        axes.add_collection3d(Line3DCollection(segments, colors=[CONTACT_COLOUR], linewidths=0.8))
        points = np.array([c.position for c in contacts])
        axes.scatter(*points.T, color=CONTACT_COLOUR, s=30, depthshade=False, zorder=10)


def draw_hand(axes, meshes: Sequence[tuple[np.ndarray, np.ndarray]], alpha: float) -> None:
    """A posed hand (link meshes in the object's frame), shaded grey."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for vertices, faces in meshes:
        triangles = vertices[faces]
        normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        shade = 0.45 + 0.55 * np.abs(normals @ (LIGHT / np.linalg.norm(LIGHT)))
        collection = Poly3DCollection(triangles, linewidths=0, alpha=alpha)
        collection.set_facecolor(np.clip(np.outer(shade, HAND_COLOUR), 0, 1))
        axes.add_collection3d(collection)


def render_object(
    out_path: str | Path,
    mesh: ObjectMesh,
    face_labels: np.ndarray | None = None,
    handle_part: int = NO_HANDLE,
    superquadrics: Sequence[Superquadric] = (),
    contacts: Sequence[Contact] = (),
    friction_coefficient: float | None = None,
    title: str = "",
    axes=None,
    hands: Sequence[tuple[Sequence[tuple[np.ndarray, np.ndarray]], float]] = (),
) -> Path | None:
    """Write a PNG of the object (or draw into `axes`, e.g. a thumbnail sheet cell).

    `hands`: posed hands to draw, each (link meshes in the object frame, opacity): the hand
    at the grasp and, fainter, at its pre-grasp.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure = None
    if axes is None:
        figure = plt.figure(figsize=(6, 6), dpi=110)
        axes = figure.add_subplot(projection="3d")
    colours = face_colours(face_labels, mesh.face_count, handle_part)
    draw_mesh(axes, mesh, colours, alpha=0.55 if contacts else 1.0)
    for superquadric in superquadrics:
        draw_superquadric(axes, superquadric)
    low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    size = float(np.max(high - low)) or 1.0
    draw_contacts(axes, contacts, friction_coefficient, scale=0.15 * size)
    for meshes, alpha in hands:
        draw_hand(axes, meshes, alpha)
        for vertices, _ in meshes:
            low, high = np.minimum(low, vertices.min(axis=0)), np.maximum(high, vertices.max(axis=0))
    size = float(np.max(high - low)) or 1.0
    centre = 0.5 * (low + high)
    for set_limits, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
        set_limits(c - 0.55 * size, c + 0.55 * size)
    axes.set_box_aspect((1, 1, 1))
    axes.view_init(elev=22, azim=-60)
    axes.set_axis_off()
    if title:
        axes.set_title(title, fontsize=9)
    if figure is None:
        return None
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_path, bbox_inches="tight")
    plt.close(figure)
    return out_path
