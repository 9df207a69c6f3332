"""Point the ROS wheels' exported CMake files at this venv's Python and numpy headers.

The PyPI wheels hard-code the build host's /opt/python/cp3XX-cp3XX paths, and CMake's
generate step fails on them ("includes non-existent path"). Safe to run repeatedly.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

NUMPY_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include")
PYTHON_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")


def main() -> int:
    venv = Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
    patched = 0
    for path in (venv / "share").rglob("*.cmake"):
        text = path.read_text(errors="replace")
        if "/opt/python/" not in text:
            continue
        text = NUMPY_INCLUDE.sub(numpy.get_include(), text)
        text = PYTHON_INCLUDE.sub(sysconfig.get_paths()["include"], text)
        path.write_text(text)
        patched += 1
    if patched:
        print(f"[setup] patched {patched} ROS CMake files for this venv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
