"""Security hygiene of the code that ships and runs (src, bench, scripts), read with ast:
no unpickling (np.load always with allow_pickle=False, no pickle/marshal/shelve), YAML
only through safe loaders, no eval/exec, no shell=True subprocesses."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(p for folder in ("src", "bench", "scripts") for p in (ROOT / folder).rglob("*.py")
               if "/test/" not in str(p) and "/build/" not in str(p))
UNSAFE_MODULES = {"pickle", "cPickle", "marshal", "shelve", "dill"}
UNSAFE_YAML = {"load", "unsafe_load", "full_load", "load_all", "unsafe_load_all", "full_load_all"}


def _name(node: ast.AST) -> str:
    if isinstance(node, ast.Attribute):
        return f"{_name(node.value)}.{node.attr}"
    return node.id if isinstance(node, ast.Name) else ""


def _problems(path: Path, root: Path = ROOT) -> list[str]:
    problems = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        where = f"{path.relative_to(root)}:{getattr(node, 'lineno', 0)}"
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
