"""Procedural object library: watertight everyday objects with ground-truth parts.

Each object is a boolean union (manifold3d) of parts, so part junctions are real creases,
and comes as a `gbc_common.meshio.LabelledMesh`: `face_part` (one part index per face,
from manifold provenance), `part_names`, and `handle_parts`, the part a person grasps it
by (the paper's section 3.1: the curved handle of a mug, bucket or kettle, the elongated
handle of a knife, spoon, hammer or screwdriver, the stem of a wine glass or flute, the
bowl of a brandy glass, the body of a bottle). Metres, z up; every object is one
connected closed surface. Proportions vary with the seed; the kind of object does not.

Public API (stable; other stages rely on it):

- `catalog() -> list[str]`: the object names.
- `make_object(name, seed=0, target_vertices=None) -> LabelledMesh`: one object,
  `mesh.object_id == f"{name}_{seed}"`, with `target_vertices` vertices within 10 %
  (default `DEFAULT_VERTICES`); any count from about 600 up (the paper's 629, 1,725, 7,613
  and 120,000-180,000 included). GbcError(INVALID_PARAMETER) for an unknown name or an
  impossible count.
- `library(seed=0, target_vertices=None) -> list[LabelledMesh]`: the whole catalogue.
- `shared_objects(directory=None) -> list[LabelledMesh]`: the real labelled meshes
  (`*.npz` through `gbc_common.meshio.load_labelled`) of `$GBC_SHARED_OBJECTS`, else of
  `<repo>/../shared/data/objects`; GbcError(INVALID_INPUT) when the folder is missing.
- `family_of(name) -> Family`: builder, handle parts and the reason for the handle.

Building your own objects (the part-builder layer, `gbc_objects.parts`): every
builder takes a `Resolution(edge, min_segments)` and returns a closed manifold3d
`Manifold`: `cylinder` (tapered, cone), `capsule`, `box`, `rounded_box`, `ellipsoid`,
`sphere`, `torus_segment` (bent cylinder of elliptic section), `revolve_profile`,
`vessel` / `thick_profile` / `vessel_cavity` (open containers and the space inside them),
`extrude_outline` (plates), and the deformations `bend` and `taper` (the Superquadric
conventions of gbc_common.model) and `place`. Then
`assemble(named_parts, handle_parts, target_vertices=None, object_id="") -> LabelledMesh`
unions them with labels (parts of the same name share a label) and refines up to a vertex
count; `build_to_vertices(build, handle_parts, target_vertices, object_id)` rebuilds a
`build(Resolution) -> [(name, Manifold)]` function at the resolution that gives the count,
which also allows coarse meshes.
"""

from gbc_objects.assemble import assemble, build_to_vertices
from gbc_objects.catalog import (
    DEFAULT_VERTICES,
    SHARED_OBJECTS_ENV,
    catalog,
    default_shared_directory,
    family_of,
    library,
    make_object,
    shared_objects,
)
from gbc_objects.parts import Resolution
from gbc_objects.registry import Family, Proportions

__all__ = [
    "DEFAULT_VERTICES",
    "SHARED_OBJECTS_ENV",
    "Family",
    "Proportions",
    "Resolution",
    "assemble",
    "build_to_vertices",
    "catalog",
    "default_shared_directory",
    "family_of",
    "library",
    "make_object",
    "shared_objects",
]
