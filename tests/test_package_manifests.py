"""Every import of every package is declared in its package.xml, so `rosdep install
--from-paths src` on a real Jazzy brings what the nodes need.

Imports are read with `ast` from the package's Python sources (exec_depend) and its tests
(test_depend or exec_depend). Modules that rosdep has no key for are pip-only: they must
be pinned in requirements/python.txt and named in the README's install section.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent for p in (ROOT / "src").glob("*/package.xml"))

# import name -> rosdep key (ROS packages are their own key).
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "mpl_toolkits": "python3-matplotlib",
    "trimesh": "python3-trimesh-pip",
    "networkx": "python3-networkx",
    "rtree": "python3-rtree",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "ament_index_python": "ament_index_python",
    "launch": "launch",
    "launch_ros": "launch_ros",
    "rclpy": "rclpy",
    "rosidl_runtime_py": "rosidl_runtime_py",
    "rosbag2_py": "rosbag2_py",
}
ROS_MESSAGE_PACKAGE = re.compile(r"^[a-z_]+_(msgs|interfaces)$")
# import name -> requirements/python.txt distribution, where rosdep has no key.
PIP_ONLY = {
    "open3d": "open3d-cpu",
    "manifold3d": "manifold3d",
    "rosbags": "rosbags",
    "mujoco": "mujoco",
    "fcl": "python-fcl",
    "coacd": "coacd",
    "mcap": "mcap",
    "ray": "ray",
    "pyarrow": "pyarrow",
    "torch": "torch",
}


def _optional(tree: ast.AST) -> set[int]:
    """ids of the import nodes inside `try: ... except ImportError` (optional imports,
    such as moveit_msgs for the MoveIt adapter)."""
    guarded = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            isinstance(h.type, ast.Name) and h.type.id in ("ImportError", "ModuleNotFoundError")
            for h in node.handlers
        ):
            guarded.update(id(n) for statement in node.body for n in ast.walk(statement))
    return guarded


def _imports(files: list[Path]) -> set[str]:
    names = set()
    for path in files:
        tree = ast.parse(path.read_text(), str(path))
        optional = _optional(tree)
        for node in ast.walk(tree):
            if id(node) in optional:
                continue
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names if n not in sys.stdlib_module_names and n != "__future__"}


def _key(name: str) -> str | None:
    """The rosdep key of import `name`; None for a pip-only module."""
    if name in PIP_ONLY:
        return None
    if name.startswith("gbc_") or ROS_MESSAGE_PACKAGE.match(name):
        return name
    if name not in ROSDEP_KEYS:
        raise AssertionError(f"import {name!r}: add its rosdep key (or pip-only entry) here")
    return ROSDEP_KEYS[name]


def _declared(package: Path) -> dict[str, set[str]]:
    root = ET.parse(package / "package.xml").getroot()
    tags = {}
    for tag in ("depend", "exec_depend", "test_depend", "build_depend"):
        tags[tag] = {e.text.strip() for e in root.findall(tag)}
    return tags


def _sources(package: Path) -> tuple[list[Path], list[Path]]:
    code = [p for p in (package / package.name).rglob("*.py")] if (package / package.name).is_dir() else []
    code += list((package / "launch").glob("*.py"))
    tests = list((package / "test").rglob("*.py"))
    return code, tests


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_every_import_is_declared(package: Path) -> None:
    code, tests = _sources(package)
    declared = _declared(package)
    runtime = declared["depend"] | declared["exec_depend"]
    missing = []
    for name in sorted(_imports(code) - {package.name}):
        key = _key(name)
        if key is not None and key not in runtime:
            missing.append(f"exec_depend {key} (import {name})")
    for name in sorted(_imports(tests) - {package.name}):
        key = _key(name)
        if key is not None and key not in runtime | declared["test_depend"]:
            missing.append(f"test_depend {key} (import {name} in a test)")
    assert not missing, f"{package.name}/package.xml lacks: " + "; ".join(missing)


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_no_undeclared_rclpy_in_libraries(package: Path) -> None:
    """The data model and the stage libraries import no rclpy: only node.py files, the
    ROS glue (gbc_ros) and the composition root (gbc_tools) may."""
    code, _ = _sources(package)
    if package.name in ("gbc_ros", "gbc_tools", "gbc_bringup"):
        return
    using = [p.relative_to(ROOT) for p in code if p.name != "node.py" and "rclpy" in _imports([p])]
    assert not using, f"rclpy imported by library modules {using}"


def test_gbc_common_is_ros_free() -> None:
    common = ROOT / "src" / "gbc_common"
    code, _ = _sources(common)
    ros = {n for n in _imports(code) if n == "rclpy" or ROS_MESSAGE_PACKAGE.match(n)}
    assert not ros, f"gbc_common imports {sorted(ros)}"
    assert "rclpy" not in _declared(common)["exec_depend"]


def test_pip_only_modules_are_pinned_and_documented() -> None:
    # A distribution's extras ("ray[client]") pin the distribution itself.
    pinned = {line.split("==")[0].split("[")[0].strip().lower() for line in
              (ROOT / "requirements" / "python.txt").read_text().splitlines()
              if "==" in line and not line.startswith("#")}
    readme = (ROOT / "README.md").read_text()
    used = set().union(*(_imports([*code, *tests]) for code, tests in map(_sources, PACKAGES)))
    used &= set(PIP_ONLY)
    for name in sorted(used):
        assert PIP_ONLY[name].lower() in pinned, f"{PIP_ONLY[name]} not pinned in requirements/python.txt"
        assert PIP_ONLY[name] in readme, f"pip-only {PIP_ONLY[name]} not named in the README"


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_every_package_names_its_licence_and_the_files_exist(package: Path) -> None:
    licences = ET.parse(package / "package.xml").getroot().findall("license")
    assert licences and all(e.text and e.text.strip() for e in licences)
    for licence in licences:
        if licence.get("file"):
            assert (package / licence.get("file")).is_file(), licence.get("file")
    if package.name == "gbc_hands":  # every vendored hand's own licence is named
        named = {licence.get("file") for licence in licences}
        for description in sorted((package / "gbc_hands" / "descriptions").iterdir()):
            files = {str(p.relative_to(package)) for p in description.glob("LICENSE*")}
            assert files & named, f"{description.name}: its licence is not in package.xml"


STAGES = ("gbc_segmentation", "gbc_superquadric", "gbc_handle", "gbc_grasp")


@pytest.mark.parametrize("stage", STAGES)
def test_no_stage_imports_another_stage(stage: str) -> None:
    code, _ = _sources(ROOT / "src" / stage)
    others = _imports(code) & (set(STAGES) - {stage})
    assert not others, f"{stage} imports {sorted(others)}: stages meet through gbc_interfaces and gbc_common"


def test_package_dependencies_have_no_cycle() -> None:
    """colcon orders the build by the package.xml graph: a cycle would stop it."""
    names = {p.name for p in PACKAGES}
    graph = {}
    for package in PACKAGES:
        declared = _declared(package)
        graph[package.name] = {d for tag in ("depend", "exec_depend", "build_depend", "test_depend")
                               for d in declared[tag] if d in names}
    visiting, done = set(), set()

    def visit(name: str, path: list[str]) -> None:
        assert name not in visiting, f"dependency cycle: {' -> '.join([*path, name])}"
        if name in done:
            return
        visiting.add(name)
        for child in sorted(graph[name]):
            visit(child, [*path, name])
        visiting.discard(name)
        done.add(name)

    for name in sorted(graph):
        visit(name, [])
