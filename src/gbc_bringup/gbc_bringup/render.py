"""Pictures of results: the mesh coloured by part, the handle in black (as in the paper's
figures), fitted superquadrics as wireframes, contacts with their friction cones.

matplotlib (Agg) only, so it works headless. Large meshes are drawn at most
`MAX_DRAWN_FACES` faces (an even subset), which keeps a 180k-vertex picture to seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gbc_common.geometry import face_normals
from gbc_common.model import NO_HANDLE, Contact, ObjectMesh, Superquadric

MAX_DRAWN_FACES = 40_000
HANDLE_COLOUR = (0.08, 0.08, 0.08)
LIGHT = np.array([0.4, -0.5, 0.77])
PART_COLOURS = np.array(
    [
        (0.65, 0.81, 0.89),
        (0.70, 0.87, 0.54),
        (0.99, 0.75, 0.44),
        (0.79, 0.70, 0.84),
        (0.98, 0.60, 0.60),
        (1.00, 1.00, 0.60),
        (0.55, 0.63, 0.80),
        (0.90, 0.77, 0.58),
        (0.60, 0.85, 0.78),
        (0.85, 0.85, 0.85),
    ]
)


def part_colour(label: int) -> np.ndarray:
    return PART_COLOURS[int(label) % len(PART_COLOURS)]


def face_colours(face_labels: np.ndarray | None, face_count: int, handle_part: int = NO_HANDLE) -> np.ndarray:
    """RGB per face: distinct light colours per part, the handle black."""
    if face_labels is None:
        return np.tile(PART_COLOURS[0], (face_count, 1))
    colours = PART_COLOURS[np.mod(face_labels, len(PART_COLOURS))].copy()
    if handle_part != NO_HANDLE:
        colours[face_labels == handle_part] = HANDLE_COLOUR
    return colours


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


def draw_superquadric(axes, superquadric: Superquadric, colour=(0.8, 0.1, 0.1)) -> None:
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

    mu = 0.5 if friction_coefficient is None else friction_coefficient
    segments = []
    for contact in contacts:
        inward = -contact.normal / np.linalg.norm(contact.normal)
        helper = np.array([1.0, 0, 0]) if abs(inward[0]) < 0.9 else np.array([0, 1.0, 0])
        u = np.cross(inward, helper)
        u /= np.linalg.norm(u)
        v = np.cross(inward, u)
        tip = contact.position
        for angle in np.linspace(0, 2 * np.pi, 12, endpoint=False):
            edge = inward + mu * (np.cos(angle) * u + np.sin(angle) * v)
            edge *= scale / np.linalg.norm(edge)
            segments.append([tip - edge, tip])
    if segments:
        axes.add_collection3d(Line3DCollection(segments, colors=[(0.85, 0.1, 0.1)], linewidths=0.8))
        points = np.array([c.position for c in contacts])
        axes.scatter(*points.T, color=(0.9, 0.0, 0.0), s=30, depthshade=False, zorder=10)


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
) -> Path | None:
    """Write a PNG of the object (or draw into `axes`, e.g. a thumbnail sheet cell)."""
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
