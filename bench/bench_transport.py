"""Transport of an object mesh between two processes (issue 2): median latency at 10k and
100k vertices, and what the flat-array message saves over shape_msgs/Mesh."""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

TITLE = "Mesh transport between processes"
SIZES = (10_000, 100_000)


def random_mesh(vertex_count: int):
    from gbc_common.model import ObjectMesh

    rng = np.random.default_rng(vertex_count)
    return ObjectMesh(
        rng.normal(size=(vertex_count, 3)), rng.integers(0, vertex_count, (2 * vertex_count, 3))
    )


def run(report) -> None:
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy

    from bench.timing import median_time
    from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
    from gbc_ros import convert
    from gbc_ros.stage_node import PIPELINE_QOS
    from gbc_tools.processes import start_process, stop_process
    from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link

    repeats = 5 if report.quick else 20
    rclpy.init()
    node = rclpy.create_node("gbc_bench_transport")
    echo = start_process("gbc_tools.mesh_echo", ["gbc_bench/in", "gbc_bench/out"])
    rows = []
    try:
        publisher = node.create_publisher(ObjectMeshMsg, "gbc_bench/in", PIPELINE_QOS)
        received = Collector(node, ObjectMeshMsg, "gbc_bench/out")
        wait_for_link(node, publisher, received, probe_mesh, 60)
        for size in SIZES:
            mesh = random_mesh(size)
            msg = convert.mesh_to_msg(mesh)
            round_trips = []
            for _ in range(repeats + 1):
                count = len(received.messages)
                start = time.perf_counter()
                publisher.publish(msg)
                spin_until(node, lambda c=count: len(received.messages) > c, timeout=30, step=0.0005)
                round_trips.append(time.perf_counter() - start)
            round_trip = statistics.median(round_trips[1:])  # the first includes discovery
            to_msg = median_time(lambda m=mesh: convert.mesh_to_msg(m), repeats=5)
            from_msg = median_time(lambda m=msg: convert.mesh_from_msg(m), repeats=5)
            shape = median_time(lambda m=mesh: convert.mesh_to_shape_msg(m), repeats=3, warmup=0)
            rows.append(
                [
                    size,
                    2 * size,
                    round_trip / 2 * 1e3,
                    round_trip * 1e3,
                    to_msg * 1e3,
                    from_msg * 1e3,
                    shape * 1e3,
                    shape / to_msg,
                ]
            )
            report.result(f"latency_ms_{size}", round_trip / 2 * 1e3)
            report.result(f"round_trip_ms_{size}", round_trip * 1e3)
            report.progress(f"{size} vertices: one-way {round_trip / 2 * 1e3:.2f} ms")
    finally:
        stop_process(echo)
        node.destroy_node()
        rclpy.try_shutdown()
    report.table(
        [
            "vertices",
            "triangles",
            "one-way latency (ms)",
            "round trip (ms)",
            "to message (ms)",
            "from message (ms)",
            "to shape_msgs/Mesh (ms)",
            "shape_msgs / flat",
        ],
        rows,
        caption=f"ObjectMesh through an echo process (Fast DDS, loopback), median of {repeats}",
    )
    report.text(
        "One-way latency is half the median round trip (this process -> echo process -> this "
        "process), serialisation included; conversion times are numpy <-> message in Python. "
        "The last column is why bulk geometry is flat `float32[]`/`uint32[]`: building a "
        "`shape_msgs/Mesh` (one Python object per vertex) costs that many times more."
    )
