"""The object catalogue: names, seeded instances at a vertex count, the shared real meshes."""

from __future__ import annotations

import os
from pathlib import Path

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.meshio import LabelledMesh, load_labelled
from gbc_objects import containers, glassware, tools, utensils  # noqa: F401 (registers)
from gbc_objects.assemble import build_to_vertices
from gbc_objects.registry import FAMILIES, Family, Proportions

DEFAULT_VERTICES = 2000
SHARED_OBJECTS_ENV = "GBC_SHARED_OBJECTS"


def catalog() -> list[str]:
    """Names of every procedural object, in a fixed order."""
    return list(FAMILIES)


def family_of(name: str) -> Family:
    """The registered family called `name`; GbcError for an unknown name."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise GbcError(
            ErrorCode.INVALID_PARAMETER, f"unknown object {name!r}; known: {', '.join(FAMILIES)}"
        ) from None


def make_object(name: str, seed: int = 0, target_vertices: int | None = None) -> LabelledMesh:
    """The object `name` with proportions drawn from `seed`, at `target_vertices` (+-10 %).

    Default size: DEFAULT_VERTICES. Metres, z up; mesh.object_id is f"{name}_{seed}".
    """
    chosen = family_of(name)
    target = DEFAULT_VERTICES if target_vertices is None else target_vertices

    def build(res):  # fresh draws per resolution, so every try has the same proportions
        return chosen.build(Proportions(name, seed), res)

    return build_to_vertices(build, chosen.handle_parts, target, object_id=f"{name}_{seed}")


def library(seed: int = 0, target_vertices: int | None = None) -> list[LabelledMesh]:
    """Every catalogue object for one seed."""
    return [make_object(name, seed, target_vertices) for name in catalog()]


def default_shared_directory() -> Path:
    """$GBC_SHARED_OBJECTS, else <repo root>/../shared/data/objects next to the checkout.

    Path(__file__).resolve() follows colcon --symlink-install links back to the source
    tree, so this also works from an install space.
    """
    if os.environ.get(SHARED_OBJECTS_ENV):
        return Path(os.environ[SHARED_OBJECTS_ENV])
    here = Path(__file__).resolve()
    # .../<repo>/src/gbc_objects/gbc_objects/catalog.py -> <repo> is parents[3]
    for parent in here.parents:
        candidate = parent.parent / "shared" / "data" / "objects"
        if (parent / "src" / "gbc_common").is_dir() and candidate.is_dir():
            return candidate
    return here.parents[3].parent / "shared" / "data" / "objects"


def shared_objects(directory: str | Path | None = None) -> list[LabelledMesh]:
    """Every labelled NPZ of the shared real-object folder, sorted by name."""
    folder = default_shared_directory() if directory is None else Path(directory)
    if not folder.is_dir():
        raise GbcError(
            ErrorCode.INVALID_INPUT,
            f"shared object folder not found: {folder} (set ${SHARED_OBJECTS_ENV} to its path)",
        )
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise GbcError(ErrorCode.INVALID_INPUT, f"no labelled .npz meshes in {folder}")
    return [load_labelled(path) for path in files]
