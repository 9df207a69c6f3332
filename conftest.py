"""Test-wide isolation: each pytest run gets its own ROS domain, and DDS stays on loopback.

Set before any test imports rclpy, and inherited by the node processes tests start, so
parallel runs (or a developer's running suite) never cross-talk.
"""

import os
import sys
from pathlib import Path

os.environ["ROS_DOMAIN_ID"] = os.environ.get("GBC_TEST_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")

# tests/hostile_inputs.py (Hypothesis strategies) is shared by test files in several folders.
sys.path.insert(0, str(Path(__file__).resolve().parent / "tests"))
