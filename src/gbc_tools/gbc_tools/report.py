"""How a pipeline result is shown: the JSON payload, the human summary, the picture.

Shared by `gbc grasp` (offline), `gbc call` (through the service) and the demo, so every
path reports a grasp the same way. Lengths are multiplied by `to_units` (metres -> the
input's units); contact normals are OUTWARD unit surface normals. Joint values are the
URDF's (rad, or m for a prismatic joint) and are never scaled: they belong to the hand.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gbc_common.model import NO_HANDLE, Grasp, GripperTranslation, Posture
from gbc_tools.pipeline import PipelineResult


def _contacts(grasp: Grasp, to_units: float) -> list[dict[str, Any]]:
    return [
        {"finger": c.finger, "position": c.position * to_units, "normal": c.normal, "face": c.face,
         "seen": c.seen}
        for c in grasp.contacts
    ]


def _posture(posture: Posture) -> dict[str, Any]:
    return {"joint_names": list(posture.joint_names), "positions": list(posture.positions)}


def _translation(translation: GripperTranslation, to_units: float) -> dict[str, Any]:
    return {
        "direction": translation.direction,
        "desired_distance": translation.desired_distance * to_units,
        "min_distance": translation.min_distance * to_units,
    }


def grasp_entry(grasp: Grasp, to_units: float = 1.0) -> dict[str, Any]:
    """One grasp of the ranked `grasps` list, every field of gbc_interfaces/Grasp."""
    return {
        "id": grasp.id,
        "hand_name": grasp.hand_name,
        "handle_part": grasp.handle_part,
        "grasp_quality": grasp.grasp_quality,
        "epsilon": grasp.epsilon,
        "basis_quality": grasp.basis_quality,
        "force_closure": grasp.force_closure,
        "contact_model": grasp.contact_model,
        "contacts": _contacts(grasp, to_units),
        "grasp_pose": {
            "position": grasp.grasp_pose.position * to_units,
            "quaternion": grasp.grasp_pose.orientation,
        },
        "pre_grasp_posture": _posture(grasp.pre_grasp_posture),
        "grasp_posture": _posture(grasp.grasp_posture),
        "pre_grasp_approach": _translation(grasp.pre_grasp_approach, to_units),
        "post_grasp_retreat": _translation(grasp.post_grasp_retreat, to_units),
        "max_contact_force": grasp.max_contact_force,
    }


def grasp_payload(result: PipelineResult, to_units: float = 1.0) -> dict[str, Any]:
    """The JSON of a full-pipeline result (see the `gbc grasp` row of docs/command-line.md)."""
    segmented, grasp, status = result.segmented, result.grasp, result.status
    payload: dict[str, Any] = {
        "success": status.success,
        "message": status.message or "ok",
        "code": status.code.name,
        "object_id": segmented.object_id if segmented is not None else "",
        "handle_part": segmented.handle_part if segmented is not None else NO_HANDLE,
        "face_labels": segmented.face_labels if segmented is not None else [],
        "parts": [],
        "mu": None,
        "fingers": None,
        "cone_edges": None,
        "contacts": [],
        "normal_convention": "outward",
        "force_closure": False,
        "epsilon": -1.0,
        "basis_quality": 0.0,
        "hand_name": "",
        "grasps": [grasp_entry(g, to_units) for g in result.grasps],
        "timings": dict(status.timings),
    }
    if segmented is not None:
        for part in segmented.parts:
            row = {"id": part.label, "face_count": part.face_count, "area": part.area * to_units**2}
            row["score"] = part.handle_score
            if part.superquadric is not None:
                row["class"] = part.superquadric.model_class.label
            payload["parts"].append(row)
    if grasp is not None:
        payload.update(
            mu=grasp.friction_coefficient,
            fingers=len(grasp.contacts),
            cone_edges=grasp.cone_edges,
            force_closure=grasp.force_closure,
            epsilon=grasp.epsilon,
            basis_quality=grasp.basis_quality,
            hand_name=grasp.hand_name,
            contacts=_contacts(grasp, to_units),
        )
    return payload


def grasp_summary(result: PipelineResult, to_units: float = 1.0, units: str = "m") -> str:
    """A few human-readable lines: handle, contacts, force closure, epsilon, timings."""
    status, segmented, grasp = result.status, result.segmented, result.grasp
    name = segmented.object_id if segmented is not None else "object"
    lines = []
    if segmented is not None:
        lines.append(f"{name}: {len(segmented.parts)} parts, handle part {segmented.handle_part}")
    if grasp is not None:
        lines.append(
            f"grasp: {len(grasp.contacts)} fingers, mu {grasp.friction_coefficient:g}, "
            f"force closure {'yes' if grasp.force_closure else 'NO'}, epsilon {grasp.epsilon:.4f}, "
            f"basis quality {grasp.basis_quality:.3g}"
        )
        for c in grasp.contacts:
            p = c.position * to_units
            lines.append(
                f"  finger {c.finger}: ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) {units}, face {c.face}, "
                f"normal ({c.normal[0]:+.2f}, {c.normal[1]:+.2f}, {c.normal[2]:+.2f})"
            )
        if grasp.grasp_posture.joint_names:
            w = grasp.grasp_pose.position * to_units
            lines.append(
                f"hand {grasp.hand_name}: {len(result.grasps)} grasp(s) ranked, best {grasp.id}: wrist at "
                f"({w[0]:.4g}, {w[1]:.4g}, {w[2]:.4g}) {units}, closed "
                + ", ".join(f"{n} {v:.4g}" for n, v in zip(
                    grasp.grasp_posture.joint_names, grasp.grasp_posture.positions, strict=True))
                + f", max contact force {grasp.max_contact_force:.3g} N"
            )
    if not status.success:
        lines.append(f"FAILED [{status.code.name}]: {status.message}")
    if status.timings:
        lines.append("timings: " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in status.timings.items()))
    return "\n".join(lines)


def hand_drawings(grasp: Grasp | None) -> list[tuple[list, float]]:
    """The hand of a hand grasp, posed at the grasp and (fainter) at its pre-grasp."""
    if grasp is None:
        return []
    from gbc_hands.posed import grasp_and_pre_grasp

    return list(zip(grasp_and_pre_grasp(grasp), (0.9, 0.25), strict=False))  # [] with no hand


def render_result(path: str | Path, result: PipelineResult, title: str = "") -> Path | None:
    """PNG: parts coloured, handle black, superquadrics, contacts with friction cones, and
    the hand at the best grasp and its pre-grasp."""
    from gbc_tools.render import render_object

    mesh = result.segmented.mesh if result.segmented is not None else result.mesh
    if mesh is None:
        return None
    segmented, grasp = result.segmented, result.grasp
    return render_object(
        path,
        mesh,
        face_labels=segmented.face_labels if segmented is not None else None,
        handle_part=segmented.handle_part if segmented is not None else NO_HANDLE,
        contacts=grasp.contacts if grasp is not None else (),
        friction_coefficient=grasp.friction_coefficient if grasp is not None else None,
        title=title or (mesh.object_id if mesh is not None else ""),
        hands=hand_drawings(grasp),
    )
