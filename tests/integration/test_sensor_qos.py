"""A sensor's best-effort publisher reaches the pipeline through rclpy's QoS overrides.

The stage inputs are reliable by default, which a best-effort publisher (SensorDataQoS:
cameras, lidars) does not match; `qos_overrides.<topic>.subscription.reliability:
best_effort` in the parameter file makes the input take both kinds. Overridden, the topic
pipeline (`gbc suite` in its own namespace, every stage its own process) answers a
best-effort mesh with one grasp; by default the segmentation node does not match it.
"""

from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.qos import qos_profile_sensor_data  # noqa: E402

from gbc_interfaces.msg import Grasp as GraspMsg  # noqa: E402
from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_tools.processes import start_process, stop_process  # noqa: E402
from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NAMESPACE = "/qos_test"


PIPELINE = ["segmentation", "superquadric", "handle", "grasp"]


def _pipeline(tmp_path, reliability: str | None):
    """The topic pipeline in NAMESPACE (overridden), or its segmentation node alone."""
    params = tmp_path / f"params_{reliability}.yaml"
    text = "/**:\n  ros__parameters:\n    segmentation:\n      radius_fraction: 0.04\n"
    if reliability:
        text += (f"    qos_overrides:\n      {NAMESPACE}/gbc/mesh:\n        subscription:\n"
                 f"          reliability: {reliability}\n")
    params.write_text(text)
    if reliability:
        return start_process("gbc_tools.suite", ["--nodes", *PIPELINE, "--params-file", str(params),
                                                 "--ros-args", "-r", f"__ns:={NAMESPACE}"])
    return start_process("gbc_tools.nodes", ["segmentation", "--ros-args", "-r",
                                               f"__ns:={NAMESPACE}", "--params-file", str(params)])


@pytest.mark.parametrize("reliability, matched", [("best_effort", True), (None, False)])
def test_best_effort_mesh_gets_one_grasp_once_overridden(test_node, tmp_path, reliability, matched):
    publisher = test_node.create_publisher(ObjectMeshMsg, f"{NAMESPACE}/gbc/mesh",
                                           qos_profile_sensor_data)
    grasps = Collector(test_node, GraspMsg, f"{NAMESPACE}/gbc/grasp")
    process = _pipeline(tmp_path, reliability)
    try:
        assert spin_until(test_node, lambda: test_node.count_publishers(f"{NAMESPACE}/gbc/segmented") > 0,
                          timeout=60), "segmentation node did not come up"
        linked = spin_until(test_node, lambda: publisher.get_subscription_count() > 0, timeout=5)
        assert linked == matched
        if not matched:
            return
        # Every hop matched end to end (a stage that starts late misses volatile outputs).
        wait_for_link(test_node, publisher, grasps, probe_mesh, timeout=120)
        message = convert.mesh_to_msg(make_object("mug", 0, 900).mesh)
        message.header.frame_id = "world"
        # Best effort has no retransmission, and the node may see the publisher a moment
        # after the publisher sees it: publish as a sensor does, repeatedly (the node drops
        # the repeats of an input it has taken, so one answer comes back).
        for _ in range(120):
            publisher.publish(message)
            if spin_until(test_node, lambda: len(grasps.objects()) > 0, timeout=0.5):
                break
        assert spin_until(test_node, lambda: len(grasps.objects()) > 0, timeout=60)
        spin_until(test_node, lambda: len(grasps.objects()) > 1, timeout=2.0)
        assert len(grasps.objects()) == 1, "repeats of one input must get one answer"
        result = grasps.objects()[0]
        assert result.status.success and result.force_closure, result.status.message
        assert result.header.frame_id == "world" and result.object_id == message.object_id
    finally:
        stop_process(process)
        test_node.destroy_publisher(publisher)
        test_node.destroy_subscription(grasps.subscription)


SENSOR = """
import sys, time, numpy as np, rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2
from gbc_ros.pointcloud import arrays_to_cloud
rclpy.init(); node = rclpy.create_node("sensor")
publisher = node.create_publisher(PointCloud2, "gbc/cloud", qos_profile_sensor_data)
cloud = arrays_to_cloud(np.random.default_rng(0).normal(size=(100, 3)))
print("READY", flush=True)
end = time.monotonic() + 60.0
while time.monotonic() < end:
    publisher.publish(cloud); rclpy.spin_once(node, timeout_sec=0.1)
"""


def test_gbc_bag_record_takes_a_best_effort_sensor(tmp_path):
    """A best-effort sensor alone on gbc/cloud (its own ROS domain) is recorded through a
    best-effort subscription, and its channel holds the QoS it offered."""
    import os
    import subprocess
    import sys

    from rosbags.rosbag2 import Reader

    from gbc_tools.bag import read_bag

    env = {**os.environ, "ROS_DOMAIN_ID": str((int(os.environ.get("ROS_DOMAIN_ID", "0")) + 17) % 230)}
    sensor = subprocess.Popen([sys.executable, "-c", SENSOR], env=env, stdout=subprocess.PIPE, text=True)
    out = tmp_path / "sensor_bag"
    try:
        # The sensor's publisher exists (and is discoverable) before the recorder looks.
        assert "READY" in sensor.stdout.readline()
        time.sleep(2.0)
        recorded = subprocess.run([sys.executable, "-m", "gbc_tools.cli", "bag", "record", str(out),
                                   "--topics", "gbc/cloud", "--duration", "4"],
                                  env=env, capture_output=True, text=True, timeout=120)
        assert recorded.returncode == 0, recorded.stderr
    finally:
        sensor.kill()
        sensor.wait()
    assert any(m.topic == "gbc/cloud" for m in read_bag(out))
    with Reader(out) as reader:
        offered = [q for c in reader.connections for q in c.ext.offered_qos_profiles]
    assert offered and all(q.reliability.name == "BEST_EFFORT" for q in offered)
