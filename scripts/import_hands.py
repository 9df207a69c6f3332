"""Rebuild the shipped robot hand descriptions from the third-party hand data.

Writes `src/gbc_hands/gbc_hands/descriptions/<hand>/` for franka_hand, robotiq_2f85,
barrett_bh282 and allegro_right: `hand.yaml`, `urdf/<hand>.urdf` (plain URDF, mesh paths
relative to the URDF file), `meshes/` (STL or OBJ only, in metres), the upstream licence
file and `PROVENANCE.md`. The output is deterministic: rerunning gives identical files.

    python scripts/import_hands.py [--source ../shared/data/hands]

`--source` is relative to the repository root unless absolute. Import-time dependencies
(the shipped files need none of them at run time): xacro 2.1.1, numpy, trimesh 5.2.4,
pyyaml, pycollada 0.9.3 (trimesh's DAE reader, for the Robotiq meshes) and
fast-simplification 0.2.0 (trimesh's quadric decimation, for the one mesh above the face
budget).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
import xacro
import yaml

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "src" / "gbc_hands" / "gbc_hands" / "descriptions"
MAX_FACES = 20000  # meshes above this are decimated to TARGET_FACES
TARGET_FACES = 8000
XACRO_NS = "http://ros.org/wiki/xacro"


@dataclass
class MeshJob:
    """One mesh file to write: where it comes from and how."""

    source: Path | None  # None: generated (see `box`)
    target: str  # relative to the hand folder, e.g. "meshes/finger.stl"
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    box: tuple[float, float, float] | None = None  # generate a box mesh of these extents
    note: str = ""


@dataclass
class Hand:
    """How one hand is imported."""

    name: str
    folder: str  # below --source
    build: Callable[[Path, Path], ET.Element]  # (hand source folder, temp dir) -> URDF root
    licence: str  # file name of the shipped licence file
    provenance: str  # PROVENANCE.md text (mesh table appended)
    meta: dict[str, Any]  # hand.yaml content
    # package:// prefix (or mesh path prefix) -> folder below the hand source
    mesh_roots: dict[str, str] = field(default_factory=dict)
    # source mesh file name -> (shipped file name, origin xyz override or None), for renamed meshes
    mesh_aliases: dict[str, tuple[str, str | None]] = field(default_factory=dict)
    visual_as_collision: bool = False  # replace primitive collision geometry by the visual mesh
    # <box size="..."> -> generated mesh file (relative to the hand folder) that replaces it
    box_meshes: dict[str, str] = field(default_factory=dict)
    licence_text: str | None = None  # used when the source has no licence file


# ---------------------------------------------------------------------------------------
# xacro / URDF helpers


def expand_xacro(wrapper: Path) -> ET.Element:
    """Expand a xacro file (its includes already resolvable) and return the URDF root."""
    doc = xacro.process_file(str(wrapper))
    root = ET.fromstring(doc.toxml())
    for elem in root.iter():
        for key in [k for k in elem.attrib if k.startswith("{" + XACRO_NS)]:
            del elem.attrib[key]
    return root


def copy_substituted(src: Path, dst: Path, substitutions: dict[str, str]) -> None:
    """Copy a text file, replacing each key of `substitutions` by its value."""
    text = src.read_text()
    for old, new in substitutions.items():
        text = text.replace(old, new)
    dst.write_text(text)


def drop_elements(root: ET.Element, tags: set[str]) -> None:
    """Remove every element whose tag is in `tags` (at any depth)."""
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag in tags:
                parent.remove(child)


def build_franka(src: Path, _tmp: Path) -> ET.Element:
    """The hand subtree of pybullet's panda.urdf, rooted at panda_hand."""
    full = ET.parse(src / "panda.urdf").getroot()
    keep = {"panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget"}
    root = ET.Element("robot", {"name": "franka_hand"})
    # the materials are defined inline on the arm's first link: define them globally here
    materials = {}
    for mat in full.iter("material"):
        if mat.find("color") is not None and mat.get("name") not in materials:
            materials[mat.get("name")] = mat
    used = set()
    for elem in full:
        if elem.tag == "link" and elem.get("name") in keep:
            used |= {m.get("name") for m in elem.iter("material")}
    for name in sorted(used):
        mat = ET.SubElement(root, "material", {"name": name})
        mat.append(ET.fromstring(ET.tostring(materials[name].find("color"))))
    for elem in full:
        if elem.tag == "link" and elem.get("name") in keep:
            root.append(elem)
        elif elem.tag == "joint":
            parent, child = elem.find("parent").get("link"), elem.find("child").get("link")
            if parent in keep and child in keep:
                root.append(elem)
    return root


def build_robotiq(src: Path, tmp: Path) -> ET.Element:
    """The 2F-85 model macro `robotiq_arg2f_85` with an empty prefix."""
    pkg = "$(find robotiq_2f_85_gripper_visualization)/urdf"
    for path in sorted((src / "urdf").glob("*.xacro")):
        copy_substituted(path, tmp / path.name, {pkg: str(tmp)})
    wrapper = tmp / "robotiq_2f85.urdf.xacro"
    wrapper.write_text(
        f'<?xml version="1.0"?>\n<robot name="robotiq_2f85" xmlns:xacro="{XACRO_NS}">\n'
        '  <xacro:include filename="robotiq_arg2f_85_model_macro.xacro"/>\n'
        '  <xacro:robotiq_arg2f_85 prefix=""/>\n</robot>\n'
    )
    root = expand_xacro(wrapper)
    # Upstream gives the inner finger joints the range [0, 0.8757] but mimics them with
    # multiplier -1, so every closed posture would violate it: use the mirrored range.
    for joint in root.iter("joint"):
        if joint.get("name", "").endswith("_inner_finger_joint"):
            limit = joint.find("limit")
            limit.set("lower", "-" + limit.get("upper"))
            limit.set("upper", "0")
    # Upstream comments out the finger links' inertials; restore those CAD values so
    # that simulators (MuJoCo refuses massless moving bodies) load the model.
    for link in root.iter("link"):
        kind = link.get("name", "").split("_", 1)[-1]
        if link.find("inertial") is None and kind in ROBOTIQ_INERTIALS:
            xyz, mass, inertia = ROBOTIQ_INERTIALS[kind]
            inertial = ET.Element("inertial")
            ET.SubElement(inertial, "origin", {"xyz": xyz, "rpy": "0 0 0"})
            ET.SubElement(inertial, "mass", {"value": mass})
            names = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
            ET.SubElement(inertial, "inertia", dict(zip(names, inertia.split(), strict=True)))
            link.insert(0, inertial)
    return root


# Values of the commented-out <inertial> blocks of robotiq_arg2f_85_model_macro.xacro.
ROBOTIQ_INERTIALS = {
    "outer_knuckle": (
        "-0.000200000000003065 0.0199435877845359 0.0292245259211331",
        "0.00853198276973456",
        "2.89328108496468E-06 -1.57935047237397E-19 -1.93980378593255E-19 "
        "1.86719750325683E-06 -1.21858577871576E-06 1.21905238907251E-06",
    ),
    "outer_finger": (
        "0.00030115855001899 0.0373907951953854 -0.0208027427000385",
        "0.022614240507152",
        "1.52518312458174E-05 9.76583423954399E-10 -5.43838577022588E-10 "
        "6.17694243867776E-06 6.78636130740228E-06 1.16494917907219E-05",
    ),
    "inner_knuckle": (
        "0.000123011831763771 0.0507850843201817 0.00103968640075166",
        "0.0271177346495152",
        "2.61910379223783E-05 -2.43616858946494E-07 -6.37789906117123E-09 "
        "2.8270243746167E-06 -5.37200748039765E-07 2.83695868220296E-05",
    ),
    "inner_finger": (
        "0.000299999999999317 0.0160078233491243 -0.0136945669206257",
        "0.0104003125914103",
        "2.71909453810972E-06 1.35402465472579E-21 -7.1817349065269E-22 "
        "7.69100314106116E-07 6.74715432769696E-07 2.30315190420171E-06",
    ),
}


def build_barrett(src: Path, tmp: Path) -> ET.Element:
    """`bhand_macro` (name "bh") of bh282.urdf.xacro on an empty root link."""
    pkg = "$(find barrett_hand_description)/urdf"
    copy_substituted(src / "urdf" / "bh282.urdf.xacro", tmp / "bh282.urdf.xacro", {pkg: str(tmp)})
    # the Gazebo include is not shipped upstream's data: an empty bh_gazebo macro stands in
    (tmp / "bh282.gazebo.xacro").write_text(
        f'<?xml version="1.0"?>\n<robot xmlns:xacro="{XACRO_NS}">\n'
        '  <xacro:macro name="bh_gazebo" params="name"/>\n</robot>\n'
    )
    wrapper = tmp / "barrett_bh282.urdf.xacro"
    wrapper.write_text(
        f'<?xml version="1.0"?>\n<robot name="barrett_bh282" xmlns:xacro="{XACRO_NS}">\n'
        '  <xacro:include filename="bh282.urdf.xacro"/>\n'
        '  <link name="hand_base_link"/>\n'
        '  <xacro:bhand_macro name="bh" parent="hand_base_link">\n'
        '    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        "  </xacro:bhand_macro>\n</robot>\n"
    )
    return expand_xacro(wrapper)


def build_allegro(src: Path, _tmp: Path) -> ET.Element:
    """allegro_right_hand.urdf as it is."""
    root = ET.parse(src / "urdf" / "allegro_right_hand.urdf").getroot()
    root.set("name", "allegro_right")
    for elem in root.iter():
        for key in [k for k in elem.attrib if k.startswith("{" + XACRO_NS)]:
            del elem.attrib[key]
    return root


# ---------------------------------------------------------------------------------------
# meshes


def resolve_meshes(hand: Hand, src: Path, root: ET.Element) -> list[MeshJob]:
    """Point every <mesh> of `root` at its shipped file and list the files to write."""
    jobs: dict[str, MeshJob] = {}
    for link in root.iter("link"):
        if hand.visual_as_collision:
            visual_mesh = link.find("visual/geometry/mesh")
            for coll in link.findall("collision"):
                geom = coll.find("geometry")
                if visual_mesh is not None and geom.find("mesh") is None:
                    for child in list(geom):
                        geom.remove(child)
                    geom.append(ET.fromstring(ET.tostring(visual_mesh)))
                    for origin in coll.findall("origin"):
                        coll.remove(origin)
                    visual_origin = link.find("visual/origin")
                    if visual_origin is not None:
                        coll.insert(0, ET.fromstring(ET.tostring(visual_origin)))
        for part in [*link.findall("visual"), *link.findall("collision")]:
            geom = part.find("geometry")
            box = geom.find("box")
            if box is not None and box.get("size") in hand.box_meshes:
                extents = tuple(float(v) for v in box.get("size").split())
                geom.remove(box)
                target = hand.box_meshes[box.get("size")]
                ET.SubElement(geom, "mesh", {"filename": "../" + target})
                note = f"generated: the upstream URDF's <box size=\"{box.get('size')}\"> as a mesh"
                jobs[target] = MeshJob(None, target, box=extents, note=note)  # type: ignore[arg-type]
                continue
            mesh = geom.find("mesh")
            if mesh is None:
                continue
            filename = mesh.get("filename")
            for prefix, folder in hand.mesh_roots.items():
                if filename.startswith(prefix):
                    rel = folder + "/" + filename[len(prefix) :]
                    break
            else:
                raise SystemExit(f"{hand.name}: no mesh root for {filename}")
            rel_path = Path(rel)
            if rel_path.name in hand.mesh_aliases:
                new_name, origin_xyz = hand.mesh_aliases[rel_path.name]
                rel_path = rel_path.with_name(new_name)
                if origin_xyz is not None:
                    origin = part.find("origin")
                    origin.set("xyz", origin_xyz)
            source = src / rel_path
            if not source.is_file():
                raise SystemExit(f"{hand.name}: missing mesh {source}")
            scale = tuple(float(v) for v in mesh.get("scale", "1 1 1").split())
            inner = rel_path.relative_to(Path(rel_path.parts[0]))  # path below meshes/
            if source.suffix.lower() in (".stl", ".obj") and scale == (1.0, 1.0, 1.0):
                target = "meshes/" + inner.as_posix()
            else:
                target = "meshes/" + inner.with_suffix(".stl").as_posix()
            if "scale" in mesh.attrib:
                del mesh.attrib["scale"]
            mesh.set("filename", "../" + target)
            jobs[target] = MeshJob(source, target, scale=scale)  # type: ignore[arg-type]
    return [jobs[k] for k in sorted(jobs)]


def write_mesh(job: MeshJob, hand_dir: Path) -> str:
    """Write one mesh; returns a note on what was done to it."""
    out = hand_dir / job.target
    out.parent.mkdir(parents=True, exist_ok=True)
    if job.box is not None:
        export_stl(trimesh.creation.box(extents=job.box), out)
        return job.note
    assert job.source is not None
    if job.source.suffix.lower() in (".stl", ".obj") and job.scale == (1.0, 1.0, 1.0):
        mesh = trimesh.load(job.source, force="mesh")
        if len(mesh.faces) <= MAX_FACES:
            out.write_bytes(job.source.read_bytes())
            if job.source.suffix.lower() == ".obj":
                return "copied" + copy_obj_materials(job.source, out.parent)
            return "copied"
    mesh = trimesh.load(job.source, force="mesh")
    notes = [f"converted {job.source.suffix.lstrip('.').upper()} to binary STL"]
    if job.scale != (1.0, 1.0, 1.0):
        mesh.apply_scale(np.array(job.scale))
        notes.append(f"scale {' '.join(f'{s:g}' for s in job.scale)} applied")
    if len(mesh.faces) > MAX_FACES:
        faces = len(mesh.faces)
        mesh = mesh.simplify_quadric_decimation(face_count=TARGET_FACES)
        notes.append(f"simplified from {faces} to {len(mesh.faces)} faces (quadric decimation)")
    export_stl(mesh, out)
    return ", ".join(notes)


def export_stl(mesh: trimesh.Trimesh, out: Path) -> None:
    """Binary STL with a fixed header (no time stamps)."""
    data = mesh.export(file_type="stl")
    header = b"gbc import_hands.py".ljust(80, b" ")
    out.write_bytes(header + data[80:])


def copy_obj_materials(obj: Path, out_dir: Path) -> str:
    """Copy the .mtl files an OBJ names and the textures those name; returns a note."""
    copied = []
    for line in obj.read_text(errors="replace").splitlines():
        if line.startswith("mtllib "):
            mtl = obj.parent / line.split(None, 1)[1].strip()
            if mtl.is_file():
                (out_dir / mtl.name).write_bytes(mtl.read_bytes())
                copied.append(mtl.name)
                for mline in mtl.read_text(errors="replace").splitlines():
                    if mline.strip().startswith("map_"):
                        tex = mtl.parent / mline.split()[-1]
                        if tex.is_file():
                            (out_dir / tex.name).write_bytes(tex.read_bytes())
                            copied.append(tex.name)
    return f" (with {', '.join(sorted(set(copied)))})" if copied else ""


# ---------------------------------------------------------------------------------------
# output


def urdf_text(root: ET.Element, hand: Hand) -> str:
    """Deterministic, indented URDF text with a provenance banner."""
    ET.indent(root, "  ")
    body = ET.tostring(root, encoding="unicode")
    banner = (
        f"<!-- {hand.name}: generated by scripts/import_hands.py from the third-party data "
        f"'{hand.folder}' (see ../PROVENANCE.md); do not edit by hand. -->"
    )
    return f'<?xml version="1.0"?>\n{banner}\n{body}\n'


def yaml_text(meta: dict[str, Any]) -> str:
    """hand.yaml with a comment header on its conventions."""
    header = (
        "# Grasp description of this hand for GBC (generated by scripts/import_hands.py).\n"
        "# Lengths in metres, angles in radians; frames are URDF link frames.\n"
        "# grasp_pose = pose of wrist_link. tcp, approach_axis, closing_axis: wrist_link frame.\n"
        "# closing_axis (parallel_jaw): unit vector from fingers[0]'s pad point to fingers[1]'s\n"
        "#   pad point, i.e. fingers[0] closes along +closing_axis and fingers[1] along -closing_axis.\n"
        "# pad_point / pad_normal: on the tip link's collision mesh, tip link frame; the normal points\n"
        "#   out of the pad, towards the grasped object. postures: values of actuated_joints; every\n"
        "#   other joint follows from the URDF <mimic> tags and `couplings`\n"
        "#   (joint = ratio * source + offset). aperture: pad-to-pad distance (closed, open) by FK.\n"
    )
    return header + yaml.safe_dump(meta, sort_keys=False, default_flow_style=None, width=100)


def import_hand(hand: Hand, source_root: Path) -> None:
    """Rebuild descriptions/<hand.name>/ from source_root/<hand.folder>."""
    src = source_root / hand.folder
    hand_dir = OUT / hand.name
    if hand_dir.exists():
        shutil.rmtree(hand_dir)
    (hand_dir / "urdf").mkdir(parents=True)
    with tempfile.TemporaryDirectory() as tmp:
        root = hand.build(src, Path(tmp))
    drop_elements(root, {"gazebo", "transmission"})
    jobs = resolve_meshes(hand, src, root)
    notes = {job.target: write_mesh(job, hand_dir) for job in jobs}
    (hand_dir / "urdf" / f"{hand.name}.urdf").write_text(urdf_text(root, hand))
    if hand.licence_text is not None:
        (hand_dir / hand.licence).write_text(hand.licence_text)
    else:
        (hand_dir / hand.licence).write_bytes((src / hand.licence).read_bytes())
    (hand_dir / "hand.yaml").write_text(yaml_text(hand.meta))
    table = ["| shipped file | from | what was done |", "|---|---|---|"]
    for job in jobs:
        origin = "-" if job.source is None else f"`{job.source.relative_to(source_root).as_posix()}`"
        table.append(f"| `{job.target}` | {origin} | {notes[job.target]} |")
    provenance = hand.provenance.rstrip() + "\n\n## Meshes\n\n" + "\n".join(table) + "\n"
    (hand_dir / "PROVENANCE.md").write_text(provenance)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", default="../shared/data/hands", help="hand data folder")
    args = parser.parse_args(argv)
    source_root = Path(args.source)
    if not source_root.is_absolute():
        source_root = (ROOT / source_root).resolve()
    if not source_root.is_dir():
        print(f"no hand data at {source_root}", file=sys.stderr)
        return 1
    for hand in HANDS:
        import_hand(hand, source_root)
        files = sorted(p for p in (OUT / hand.name).rglob("*") if p.is_file())
        size = sum(p.stat().st_size for p in files)
        print(f"{hand.name}: {len(files)} files, {size / 1024:.0f} KiB")
    return 0


FRANKA_PROVENANCE = """\
# franka_hand: provenance

- Hand: Franka Emika Hand (the parallel-jaw gripper of the Panda), 1 actuated DOF
  (`panda_finger_joint1`; `panda_finger_joint2` mirrors it through a URDF `<mimic>`).
- Upstream: `pybullet_data/franka_panda/` of the pybullet 3.2.7 wheel (PyPI), itself derived
  from Franka Emika's `franka_description` (franka_ros), Apache-2.0. Licence: `LICENSE.txt`
  (Apache-2.0), copied unchanged.
- Taken from: the project's third-party data folder `data/hands/franka_panda/`.

## What was changed

- Only the hand subtree of `panda.urdf` is kept: links `panda_hand`, `panda_leftfinger`,
  `panda_rightfinger`, `panda_grasptarget` and the joints between them; `panda_hand` is the
  root (the arm and `panda_hand_joint` are dropped). The material `panda_white`, defined on
  the arm's first link upstream, is defined once at the top instead.
- Mesh paths rewritten from `package://meshes/...` to paths relative to the URDF. Joint
  limits, the mimic tag, inertials and pybullet's `<contact>` blocks are kept as they were.
- The meshes are the upstream OBJ files, byte for byte (visual ones with their `.mtl` and
  texture).

## hand.yaml

- TCP (0, 0, 0.1034) m in `panda_hand`: Franka's documented flange-to-TCP offset, which is
  also the centre of the fingers' flat pads (finger joint at z = 0.0584, pad centre 0.045 above
  it). The URDF's `panda_grasptarget` (z = 0.105, pybullet's) is kept as it was.
- Pads: the flat inner face of each finger's collision mesh near the tip
  (z = 0.036 .. 0.054 m in the finger frame, 17.5 mm wide); pad_radius 8 mm.
- max_finger_force 70 N: Franka Emika Panda data sheet, Hand: continuous force 70 N
  (maximum 140 N).
"""

ROBOTIQ_PROVENANCE = """\
# robotiq_2f85: provenance

- Hand: Robotiq 2F-85 adaptive parallel gripper, 1 actuated DOF (`finger_joint`); the
  four-bar linkage is written as `<mimic>` joints (`right_outer_knuckle_joint`,
  `left/right_inner_knuckle_joint` x1, `left/right_inner_finger_joint` x-1).
- Upstream: ros-industrial/robotiq @ 45196f6, package `robotiq_2f_85_gripper_visualization`
  (`urdf/robotiq_arg2f_85_model_macro.xacro`, `robotiq_arg2f.xacro`). Licence: `LICENSE`
  (BSD-2-Clause, ROS-Industrial), copied unchanged.
- Taken from: the project's third-party data folder `data/hands/robotiq_2f85/`.

## What was changed

- Expanded with xacro 2.1.1: macro `robotiq_arg2f_85` with an empty prefix, from a wrapper
  xacro; `$(find robotiq_2f_85_gripper_visualization)` points at a temporary copy of the
  upstream xacro files. The `<transmission>` is dropped.
- Mesh paths rewritten to paths relative to the URDF; DAE meshes converted to binary STL
  with the URDF's `scale="0.001 0.001 0.001"` applied (so the `scale` attribute is gone and
  the STL files are in metres). The visual base link (34248 faces) is decimated to 8000.
- The finger pads are `<box size="0.022 0.00635 0.0375">` upstream (visual and collision);
  they are shipped as a generated 12-triangle STL box of exactly that size.
- `left/right_inner_finger_joint`: upstream limits are [0, 0.8757] while the mimic
  multiplier is -1, so any closing violates them; the range is mirrored to [-0.8757, 0].
- The finger links' inertials, commented out upstream, are restored with upstream's own
  (CAD) values, so that simulators that refuse massless moving bodies load the model.

## hand.yaml

- Pads: the inner face of the pad box (`*_inner_finger_pad` frame, y = -0.003175, normal
  -y); pad_radius 11 mm (half the pad width).
- TCP: midpoint of the two pad points in the closed posture (z = 0.1443 m); the pads rise
  from z = 0.1303 (open) to 0.1443 (closed) along the approach axis as the gripper closes.
- aperture: pad-to-pad distance by FK, 1.5 mm at `finger_joint` = 0.8 (the URDF limit) to
  86.0 mm at 0 (the 2F-85's 85 mm stroke).
- max_finger_force 235 N, min_finger_force 20 N: Robotiq 2F-85 specifications (instruction
  manual, section 6): grip force 20 to 235 N.
"""

BARRETT_PROVENANCE = """\
# barrett_bh282: provenance

- Hand: Barrett BH8-282, 3 fingers, 4 actuated DOF: spread `bh_j11_joint` (fingers 1 and 2
  rotate together: `bh_j21_joint` mimics it) and one flexion per finger (`bh_j12_joint`,
  `bh_j22_joint`, `bh_j32_joint`); each distal joint (`bh_j13/23/33_joint`) follows its
  proximal joint by the fixed ratio 0.84/2.44, written upstream as a `<mimic>` tag (so
  hand.yaml has no extra couplings). Finger 3 does not spread.
- Upstream: RobotnikAutomation/barrett_hand_common @ b3d96fe, package
  `barrett_hand_description` (`urdf/bh282.urdf.xacro`). Licence: `LICENSE` (BSD-3-Clause),
  copied unchanged.
- Taken from: the project's third-party data folder `data/hands/barrett_bh282/`.

## What was changed

- Expanded with xacro 2.1.1: macro `bhand_macro` (name `bh`) instantiated on an empty root
  link `hand_base_link` with an identity origin, as upstream's `bh_alone.urdf.xacro` does.
  The missing include `$(find barrett_hand_description)/urdf/bh282.gazebo.xacro` is replaced
  by a stub defining an empty `bh_gazebo` macro. `<transmission>` elements are dropped.
- Meshes: the xacro names DAE files that the data folder does not have; it has the STL
  versions, shipped byte for byte: `palm_282.dae` -> `palm_282.stl`, `finger.dae` ->
  `finger.stl`, `finger_tip.dae` -> `finger_tip.stl`, `knuckle.dae` -> `knucke.stl`
  (upstream's spelling). `knuckle_fixed.dae` (finger 3's fixed knuckle) is drawn upstream
  at origin x = -0.04 because that DAE has its own offset; `knucke.stl` is modelled in the
  knuckle frame (it reaches the proximal hinge at x = -0.05 and touches the palm at
  origin 0, as the spreading knuckles do), so finger 3's knuckle uses it at origin 0.
  `palm_280.stl` and `adapter.stl` are not used by the BH8-282 and are not shipped.
- Joint limits, mimic tags and inertials (upstream's placeholder values) are kept.

## hand.yaml

- Pads: the inner (palmar) face of the distal link mesh `finger_tip.stl`, mid-length; that
  face is slightly convex (its normal turns about 12 degrees along the link); pad_radius
  6 mm.
- TCP (0, 0, 0.12) m in `bh_base_link`: on the palm axis where the three pad points cross
  it as the fingers close (flexion about 1.73 rad).
- max_finger_force 15 N: ESTIMATE. Barrett's BH8-series material quotes about 15 N active
  fingertip force and a 2 kg load limit per finger (Barrett support wiki, BH8-280/282 and
  BH-262 pages); not checked against a data sheet here.
"""

ALLEGRO_PROVENANCE = """\
# allegro_right: provenance

- Hand: Wonik Robotics Allegro Hand (v4), right, 4 fingers, 16 actuated DOF (`joint_0.0` ..
  `joint_15.0`; no mimic joints, no couplings). Fingertips: `link_3.0_tip` (index),
  `link_7.0_tip` (middle), `link_11.0_tip` (ring), `link_15.0_tip` (thumb).
- Upstream: `robots/allegro_hand_description/urdf/allegro_right_hand.urdf` of the
  example-robot-data 6.0.0 wheel (PyPI), whose README names the upstream
  Wonikrobotics-git/allegro_hand_linux_v4 `ros_source/src/allegro_hand_description` and
  its licence as "BSD".
- Taken from: the project's third-party data folder `data/hands/allegro/` (its README.md
  gives the upstream and licence above; the folder has no licence file).
- Licence: `LICENSE` is written by the import script (no upstream licence file was
  available): it records the declared licence (BSD) and the BSD-2-Clause terms of
  example-robot-data.

## What was changed

- Mesh paths rewritten from `package://example-robot-data/...` to paths relative to the
  URDF; the STL meshes are shipped byte for byte (only the ones the right hand uses).
- Collision geometry: upstream collides with boxes (links, palm) and 12 mm spheres
  (fingertips) that approximate the visual meshes (same extents); each link's collision
  is its visual mesh instead, so that every collision geometry is a mesh.
- The robot name is `allegro_right`. Joint limits, dynamics and inertials are kept.

## hand.yaml

- Pads: the palm-side (+x) point of each fingertip hemisphere `link_*_tip`, radius 12 mm;
  pad_radius 5 mm.
- Postures: open = fingers straight, thumb rotated into opposition (`joint_12.0` = 1.396,
  its upper limit); closed = a fingertip pinch: fingers flexed (1.1, 0.8, 0.2 rad from base
  to tip, no spread), thumb (1.396, 0.5, 0.8, 0.0), where the thumb pad is 11 mm from the
  middle-finger pad (tip meshes 5 mm apart, no self-collision) and the index and ring pads
  close 43 mm to either side. The Allegro thumb opposes the fingertips' centres, not their
  palm-side points: the two pad normals there are about 100 degrees apart.
- TCP (0.10, 0.0, 0.0) m in `palm_link`: midpoint of the thumb and middle-finger pads in
  the closed posture; approach axis +x (the palm normal, the side the fingers curl to).
- max_finger_force 6 N: ESTIMATE, from the Allegro Hand v4 maximum joint torque (0.7 N m)
  over the 0.12 m from the proximal flexion joint to the fingertip.
"""

ALLEGRO_LICENCE = """\
Allegro Hand description (allegro_hand_description), as shipped in GBC
=====================================================================

Origin: Wonik Robotics, allegro_hand_linux_v4, ros_source/src/allegro_hand_description;
redistributed in example-robot-data 6.0.0 (robots/allegro_hand_description).

Declared licence of the model: BSD (example-robot-data's README for this model:
"license: BSD"). No licence file came with the copy this project imported from; the
copyright holder of the model is Wonik Robotics. example-robot-data itself is distributed
under the BSD 2-Clause License, whose terms follow.

Redistribution and use in source and binary forms, with or without modification, are
permitted provided that the following conditions are met:

1. Redistributions of source code must retain the above copyright notice, this list of
   conditions and the following disclaimer.

2. Redistributions in binary form must reproduce the above copyright notice, this list of
   conditions and the following disclaimer in the documentation and/or other materials
   provided with the distribution.

THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND ANY EXPRESS
OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED WARRANTIES OF
MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE
COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL,
EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION)
HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR
TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS
SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
"""

TRANSLATIONS = {
    "pre_grasp_approach": {"desired": 0.10, "min": 0.05},
    "post_grasp_retreat": {"desired": 0.10, "min": 0.05},
}


def finger(name: str, tip: str, point: list[float], normal: list[float], radius: float,
           tip_radius: float = 0.0) -> dict[str, Any]:
    """One hand.yaml finger entry (the normal is normalised and rounded); `tip_radius` > 0
    for a spherical fingertip (its centre lies tip_radius behind the pad point)."""
    unit = np.asarray(normal, dtype=float)
    unit = unit / np.linalg.norm(unit)
    entry = {
        "name": name,
        "tip_link": tip,
        "pad_point": [float(v) for v in point],
        "pad_normal": [round(float(v), 6) + 0.0 for v in unit],
        "pad_radius": radius,
    }
    if tip_radius > 0:
        entry["tip_radius"] = tip_radius
    return entry


def common(name: str, description: str, kind: str, licence: str) -> dict[str, Any]:
    return {
        "name": name,
        "description": description,
        "kind": kind,
        "urdf": f"urdf/{name}.urdf",
        "licence": licence,
        "provenance": "PROVENANCE.md",
    }


BARRETT_FLEXIONS = ["bh_j12_joint", "bh_j22_joint", "bh_j32_joint"]
ALLEGRO_JOINTS = [f"joint_{i}.0" for i in range(16)]
ALLEGRO_OPEN = dict.fromkeys(ALLEGRO_JOINTS, 0.0) | {"joint_12.0": 1.396}
ALLEGRO_CLOSED = {
    **{f"joint_{4 * f + k}.0": v for f in range(3) for k, v in enumerate((0.0, 1.1, 0.8, 0.2))},
    "joint_12.0": 1.396,
    "joint_13.0": 0.5,
    "joint_14.0": 0.8,
    "joint_15.0": 0.0,
}
ALLEGRO_PAD = ([0.012, 0.0, 0.0], [1.0, 0.0, 0.0], 0.005, 0.012)  # the tips are 12 mm spheres

HANDS: list[Hand] = [
    Hand(
        name="franka_hand",
        folder="franka_panda",
        build=build_franka,
        licence="LICENSE.txt",
        provenance=FRANKA_PROVENANCE,
        mesh_roots={"package://meshes/": "meshes"},
        meta={
            **common("franka_hand", "Franka Emika Hand (parallel jaw, 1 actuated DOF)", "parallel_jaw",
                     "LICENSE.txt"),
            "wrist_link": "panda_hand",
            "tcp": {"xyz": [0.0, 0.0, 0.1034]},
            "approach_axis": [0.0, 0.0, 1.0],
            "closing_axis": [0.0, -1.0, 0.0],
            "actuated_joints": ["panda_finger_joint1"],
            "couplings": [],
            "fingers": [
                finger("left", "panda_leftfinger", [0.0, -0.0001, 0.045], [0.0, -1.0, 0.0], 0.008),
                finger("right", "panda_rightfinger", [0.0, 0.0001, 0.045], [0.0, 1.0, 0.0], 0.008),
            ],
            "postures": {"open": {"panda_finger_joint1": 0.04}, "closed": {"panda_finger_joint1": 0.0}},
            "aperture": [0.0, 0.0798],
            "max_finger_force": 70.0,
            **TRANSLATIONS,
        },
    ),
    Hand(
        name="robotiq_2f85",
        folder="robotiq_2f85",
        build=build_robotiq,
        licence="LICENSE",
        provenance=ROBOTIQ_PROVENANCE,
        mesh_roots={"package://robotiq_2f_85_gripper_visualization/meshes/": "meshes"},
        box_meshes={"0.022 0.00635 0.0375": "meshes/collision/robotiq_arg2f_85_inner_finger_pad.stl"},
        meta={
            **common("robotiq_2f85", "Robotiq 2F-85 (adaptive parallel jaw, 1 actuated DOF)",
                     "parallel_jaw", "LICENSE"),
            "wrist_link": "robotiq_arg2f_base_link",
            "tcp": {"xyz": [0.0, 0.0, 0.1443]},
            "approach_axis": [0.0, 0.0, 1.0],
            "closing_axis": [0.0, 1.0, 0.0],
            "actuated_joints": ["finger_joint"],
            "couplings": [],
            "fingers": [
                finger("left", "left_inner_finger_pad", [0.0, -0.003175, 0.0], [0.0, -1.0, 0.0], 0.011),
                finger("right", "right_inner_finger_pad", [0.0, -0.003175, 0.0], [0.0, -1.0, 0.0], 0.011),
            ],
            "postures": {"open": {"finger_joint": 0.0}, "closed": {"finger_joint": 0.8}},
            "aperture": [0.0015, 0.086],
            "max_finger_force": 235.0,
            "min_finger_force": 20.0,
            **TRANSLATIONS,
        },
    ),
    Hand(
        name="barrett_bh282",
        folder="barrett_bh282",
        build=build_barrett,
        licence="LICENSE",
        provenance=BARRETT_PROVENANCE,
        mesh_roots={"package://barrett_hand_description/meshes/": "meshes"},
        mesh_aliases={
            "palm_282.dae": ("palm_282.stl", None),
            "knuckle.dae": ("knucke.stl", None),
            "knuckle_fixed.dae": ("knucke.stl", "0 0 0"),
            "finger.dae": ("finger.stl", None),
            "finger_tip.dae": ("finger_tip.stl", None),
        },
        meta={
            **common("barrett_bh282", "Barrett BH8-282 (3 fingers, spread + 3 flexions: 4 actuated DOF)",
                     "multi_finger", "LICENSE"),
            "wrist_link": "bh_base_link",
            "tcp": {"xyz": [0.0, 0.0, 0.12]},
            "approach_axis": [0.0, 0.0, 1.0],
            "actuated_joints": ["bh_j11_joint", *BARRETT_FLEXIONS],
            "couplings": [],
            "fingers": [
                finger(f"finger_{i}", f"bh_finger_{i}3_link", [-0.0201, 0.0312, 0.0005], [0.606, 0.7955, 0.0],
                       0.006)
                for i in (1, 2, 3)
            ],
            "postures": {
                "open": {"bh_j11_joint": 0.0} | dict.fromkeys(BARRETT_FLEXIONS, 0.0),
                "closed": {"bh_j11_joint": 0.0} | dict.fromkeys(BARRETT_FLEXIONS, 2.44),
            },
            "max_finger_force": 15.0,
            **TRANSLATIONS,
        },
    ),
    Hand(
        name="allegro_right",
        folder="allegro",
        build=build_allegro,
        licence="LICENSE",
        licence_text=ALLEGRO_LICENCE,
        provenance=ALLEGRO_PROVENANCE,
        mesh_roots={"package://example-robot-data/robots/allegro_hand_description/meshes/": "meshes"},
        visual_as_collision=True,
        meta={
            **common("allegro_right", "Wonik Allegro Hand v4, right (4 fingers, 16 actuated DOF)",
                     "multi_finger", "LICENSE"),
            "wrist_link": "palm_link",
            "tcp": {"xyz": [0.10, 0.0, 0.0]},
            "approach_axis": [1.0, 0.0, 0.0],
            "actuated_joints": ALLEGRO_JOINTS,
            "couplings": [],
            "fingers": [
                finger(name, f"link_{tip}_tip", *ALLEGRO_PAD)
                for name, tip in (("index", "3.0"), ("middle", "7.0"), ("ring", "11.0"), ("thumb", "15.0"))
            ],
            "postures": {"open": ALLEGRO_OPEN, "closed": ALLEGRO_CLOSED},
            "max_finger_force": 6.0,
            **TRANSLATIONS,
        },
    ),
]


if __name__ == "__main__":
    sys.exit(main())
