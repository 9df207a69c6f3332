"""The stages import MuJoCo without GLFW, whose loader would start a child Python process."""

from __future__ import annotations

import os
import subprocess
import sys

_IMPORT_AND_REPORT = """
import os, sys
import gbc_hands.kinematics, gbc_physics.trial
print(os.environ["MUJOCO_GL"], "glfw" in sys.modules)
"""


def _import_in_fresh_process(mujoco_gl: str | None) -> list[str]:
    env = {key: value for key, value in os.environ.items() if key != "MUJOCO_GL"}
    if mujoco_gl is not None:
        env["MUJOCO_GL"] = mujoco_gl
    done = subprocess.run([sys.executable, "-c", _IMPORT_AND_REPORT], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    return done.stdout.split()


def test_stages_import_mujoco_without_glfw() -> None:
    assert _import_in_fresh_process(None) == ["disable", "False"]


def test_a_backend_the_user_chose_is_kept() -> None:
    assert _import_in_fresh_process("glfw") == ["glfw", "True"]
