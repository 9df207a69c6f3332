"""Security hygiene of all the Python code (src with its package tests, bench, scripts,
tests), read with ast: no unpickling (np.load always with allow_pickle=False, no
pickle/marshal/shelve), YAML only through safe loaders, no eval/exec, no shell=True
subprocesses. Test code is checked too: a test that unpickles a fixture it did not make
runs that fixture's code on a developer's machine.

DELIBERATE lists the few functions that do one of these on purpose, each with its reason."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(p for folder in ("src", "bench", "scripts", "tests") for p in (ROOT / folder).rglob("*.py")
               if "/build/" not in str(p))
UNSAFE_MODULES = {"pickle", "cPickle", "marshal", "shelve", "dill"}
# "path::function" -> why it may: checked only inside that function.
DELIBERATE = {
    "tests/common/test_hostile_properties.py::test_the_canary_tells_when_a_pickle_is_loaded":
        "unpickles its own canary archive to prove the canary fires when a pickle is loaded",
}
UNSAFE_YAML = {"load", "unsafe_load", "full_load", "load_all", "unsafe_load_all", "full_load_all"}


def _name(node: ast.AST) -> str:
    if isinstance(node, ast.Attribute):
        return f"{_name(node.value)}.{node.attr}"
    return node.id if isinstance(node, ast.Name) else ""


def _deliberate_lines(tree: ast.AST, relative: str) -> set[int]:
    """The lines of the functions of this file listed in DELIBERATE."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        function = isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        if function and f"{relative}::{node.name}" in DELIBERATE:
            lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    return lines


def _problems(path: Path, root: Path = ROOT) -> list[str]:
    problems = []
    relative = path.relative_to(root).as_posix()
    tree = ast.parse(path.read_text(), str(path))
    allowed = _deliberate_lines(tree, relative)
    for node in ast.walk(tree):
        if getattr(node, "lineno", 0) in allowed:
            continue
        where = f"{relative}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] + ([node.module] if isinstance(node, ast.ImportFrom) else [])
            if any((n or "").split(".")[0] in UNSAFE_MODULES for n in names):
                problems.append(f"{where}: imports an unpickler")
        if not isinstance(node, ast.Call):
            continue
        called = _name(node.func)
        keywords = {k.arg: k.value for k in node.keywords}
        if called in ("np.load", "numpy.load"):
            flag = keywords.get("allow_pickle")
            if not (isinstance(flag, ast.Constant) and flag.value is False):
                problems.append(f"{where}: np.load without allow_pickle=False")
        if called.startswith("yaml.") and called.split(".", 1)[1] in UNSAFE_YAML:
            problems.append(f"{where}: {called} (use yaml.safe_load)")
        if called in ("eval", "exec", "torch.load"):
            problems.append(f"{where}: {called}")
        shell = keywords.get("shell")
        if called.startswith("subprocess.") and isinstance(shell, ast.Constant) and shell.value:
            problems.append(f"{where}: subprocess with shell=True")
    return problems


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_unsafe_loading_or_execution(path: Path) -> None:
    assert not _problems(path)


def test_the_checker_sees_what_it_looks_for(tmp_path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("import pickle\nimport numpy as np\nimport yaml\nnp.load('a')\nyaml.load(s)\neval('1')\n")
    found = _problems(bad, tmp_path)
    assert len(found) == 4, found


def test_test_code_is_checked() -> None:
    checked = {path.relative_to(ROOT).as_posix() for path in FILES}
    assert "src/gbc_superquadric/test/test_bent_parts.py" in checked
    assert "tests/hostile_inputs.py" in checked


def test_a_deliberate_function_is_exempt_and_only_it(tmp_path) -> None:
    folder = tmp_path / "tests" / "common"
    folder.mkdir(parents=True)
    source = folder / "test_hostile_properties.py"
    source.write_text(
        "import numpy as np\n\n\ndef test_the_canary_tells_when_a_pickle_is_loaded():\n"
        "    np.load('a', allow_pickle=True)\n\n\ndef other():\n    np.load('b')\n"
    )
    expected = "tests/common/test_hostile_properties.py:9: np.load without allow_pickle=False"
    assert _problems(source, tmp_path) == [expected]
