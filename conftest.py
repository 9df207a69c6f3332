"""Test-wide isolation: each pytest run gets its own ROS domain, and DDS stays on loopback.

Set before any test imports rclpy, and inherited by the node processes tests start, so
parallel runs (or a developer's running suite) never cross-talk.
"""

import os

os.environ["ROS_DOMAIN_ID"] = os.environ.get("GBC_TEST_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")
