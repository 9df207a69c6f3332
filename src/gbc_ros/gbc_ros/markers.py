"""RViz markers for GBC results: parts coloured (handle black), superquadric surfaces,
contacts with friction cones. Message classes only (no rclpy); nodes publish them.

Geometry that belongs to a stage (a superquadric's triangles, a cone's edge directions) is
passed in by the caller, so this module needs no stage package.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from gbc_common.colours import CONTACT_COLOUR, SUPERQUADRIC_COLOUR, face_colours
from gbc_common.model import Contact, SegmentedObject

# Bounds on what one object draws (a Point object per triangle corner is the cost in rclpy):
MAX_MARKER_FACES = 20_000  # mesh faces drawn; an even subset of larger meshes
MAX_SURFACES = 32  # fitted superquadric surfaces drawn, the largest parts first
SURFACE_RESOLUTION = 12  # latitude rows of a drawn superquadric (about 1,150 triangles)


def _points(array: np.ndarray) -> list[Point]:
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(array).reshape(-1, 3)]


def _colour(rgb: Sequence[float], alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=float(alpha))


def _marker(header: Header, ns: str, marker_id: int, kind: int) -> Marker:
    marker = Marker(header=header, ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = 1.0
    return marker


def clear_all(header: Header) -> Marker:
    """A DELETEALL marker: put first in an array so old objects' markers disappear."""
    return Marker(header=header, action=Marker.DELETEALL)


def parts_marker(segmented: SegmentedObject, header: Header, ns: str = "parts") -> Marker:
    """One TRIANGLE_LIST of the mesh, each face in its part's colour, the handle black."""
    mesh = segmented.mesh
    faces = np.arange(mesh.face_count)
    if faces.size > MAX_MARKER_FACES:
        faces = faces[:: int(np.ceil(faces.size / MAX_MARKER_FACES))]
    colours = face_colours(segmented.face_labels, mesh.face_count, segmented.handle_part)[faces]
    marker = _marker(header, ns, 0, Marker.TRIANGLE_LIST)
    marker.points = _points(mesh.vertices[mesh.faces[faces]])
    marker.colors = [_colour(c) for c in np.repeat(colours, 3, axis=0)]
    marker.color = _colour((1, 1, 1))
    return marker


def surface_marker(
    vertices: np.ndarray, faces: np.ndarray, header: Header, ns: str, marker_id: int, alpha: float = 0.45,
    rgb: Sequence[float] = SUPERQUADRIC_COLOUR,
) -> Marker:
    """A translucent TRIANGLE_LIST surface (e.g. a fitted superquadric, a hand link)."""
    marker = _marker(header, ns, marker_id, Marker.TRIANGLE_LIST)
    marker.points = _points(np.asarray(vertices)[np.asarray(faces)])
    marker.color = _colour(rgb, alpha)
    return marker


def contact_markers(
    contacts: Sequence[Contact],
    cone_directions: Sequence[np.ndarray],
    header: Header,
    size: float,
    ns: str = "contacts",
) -> list[Marker]:
    """Contacts as spheres and their friction cones as lines.

    `cone_directions[i]` holds unit edge directions (m, 3) of contact i's cone, pointing
    into the object; each is drawn from the contact back out over `size` metres.
    """
    spheres = _marker(header, ns, 0, Marker.SPHERE_LIST)
    spheres.scale.x = spheres.scale.y = spheres.scale.z = 0.12 * size
    spheres.color = _colour(CONTACT_COLOUR)
    spheres.points = _points(np.array([c.position for c in contacts]).reshape(-1, 3))
    lines = _marker(header, f"{ns}_cones", 1, Marker.LINE_LIST)
    lines.scale.x = 0.02 * size
    lines.color = _colour(CONTACT_COLOUR, 0.8)
    segments = []
    for contact, directions in zip(contacts, cone_directions, strict=True):
        for direction in np.asarray(directions).reshape(-1, 3):
            segments += [contact.position - size * direction, contact.position]
    lines.points = _points(np.array(segments).reshape(-1, 3))
    return [spheres, lines]


DEFAULT_FRAME = "world"  # the RViz config's fixed frame, for inputs that name no frame


def marker_array(markers: Sequence[Marker], header: Header) -> MarkerArray:
    """Markers preceded by a DELETEALL so each object replaces the previous one; markers
    of an input without a frame are drawn in DEFAULT_FRAME."""
    if not header.frame_id:
        header = Header(stamp=header.stamp, frame_id=DEFAULT_FRAME)
        for marker in markers:
            marker.header = header
    return MarkerArray(markers=[clear_all(header), *markers])
