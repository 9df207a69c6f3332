"""Import MuJoCo without its OpenGL back-ends: GBC simulates with MuJoCo, never renders with it.

With MUJOCO_GL unset, `import mujoco` loads GLFW, whose loader starts a Python child process
to read the library's version: about 60 ms on every start, and a child that a Ctrl-C leaves
writing into a closed pipe (a BrokenPipeError traceback on the terminal). A MUJOCO_GL that
the user set is kept; a mujoco that something else imported first keeps the back-end it
loaded then.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType


def import_mujoco() -> ModuleType:
    """`mujoco`, imported with rendering disabled unless MUJOCO_GL asks for a back-end."""
    os.environ.setdefault("MUJOCO_GL", "disable")
    return importlib.import_module("mujoco")
