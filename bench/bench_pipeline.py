"""The whole pipeline at the paper's sizes (issue 7): through the full-grasp service and
offline, per-stage breakdown, service overhead, topic-pipeline throughput."""

from __future__ import annotations

import os
import statistics
import time

TITLE = "Whole pipeline: service, offline and topic throughput vs the paper (Tables 1, 2)"
# Paper's GBC times for a 4-finger grasp (s), by vertex count.
PAPER_SECONDS = {629: 2.59, 1725: 3.73, 7613: 7.82, 122307: 159.82, 183534: 267.63}
OBJECT = "mug"
STAGES = ("segmentation", "superquadric", "handle", "grasp")


def run(report) -> None:
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from std_msgs.msg import Header

    from gbc_interfaces.msg import Grasp as GraspMsg
    from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
    from gbc_objects import make_object
    from gbc_ros import convert
    from gbc_ros.stage_node import PIPELINE_QOS
    from gbc_tools.client import GraspClient, GraspRequest, build_request
    from gbc_tools.pipeline import load_config, run_pipeline
    from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link
    from gbc_tools.suite import Suite, default_params_file

    config = load_config(default_params_file())  # the suite's parameters, for the offline runs
    sizes = [629, 1725, 7613] if report.quick else list(PAPER_SECONDS)
    repeats = 2 if report.quick else 3
    rclpy.init()
    node = rclpy.create_node("gbc_bench_pipeline")
    suite = Suite(
        ["segmentation", "superquadric", "handle", "grasp", "plan_grasp_service"], default_params_file()
    )
    suite.start()
    rows, stage_rows = [], []
    try:
        client = GraspClient(node)
        assert client.wait(180.0), "service did not come up"
        for size in sizes:
            mesh = make_object(OBJECT, seed=0, target_vertices=size).mesh
            request = build_request(
                GraspRequest(fingers=4, seed=0, time_budget=60.0), mesh, header=Header(frame_id="world")
            )
            service_s, offline_s, stage_s, successes = [], [], {s: [] for s in STAGES}, 0
            client.call(request, timeout=600.0)  # warm-up: lazy imports, caches, DDS buffers
            run_pipeline(mesh, config)
            for _ in range(repeats):
                start = time.perf_counter()
                result = client.call(request, timeout=600.0)
                service_s.append(time.perf_counter() - start)
                successes += result.status.success
                offline = run_pipeline(mesh, config)
                offline_s.append(offline.timings["total"])
                for stage in STAGES:
                    stage_s[stage].append(offline.timings.get(stage, float("nan")))
            service, offline = statistics.median(service_s), statistics.median(offline_s)
            paper = PAPER_SECONDS[size]
            rows.append(
                [
                    size,
                    mesh.vertex_count,
                    paper,
                    service,
                    paper / service,
                    offline,
                    service - offline,
                    f"{successes}/{repeats}",
                ]
            )
            stage_rows.append([mesh.vertex_count, *(statistics.median(stage_s[s]) * 1e3 for s in STAGES)])
            report.result(f"service_s_{size}", service)
            report.result(f"speedup_vs_paper_{size}", paper / service)
            report.result(f"offline_s_{size}", offline)
            report.progress(f"{mesh.vertex_count} vertices: service {service:.3f} s ({paper / service:.0f}x)")
        # Throughput of the topic pipeline, every stage its own process.
        count = 4 if report.quick else 10
        meshes = [make_object(OBJECT, seed=s, target_vertices=7613).mesh for s in range(count)]
        publisher = node.create_publisher(ObjectMeshMsg, "gbc/mesh", PIPELINE_QOS)
        grasps = Collector(node, GraspMsg, "gbc/grasp")
        wait_for_link(node, publisher, grasps, probe_mesh, timeout=180, poll=suite.poll)
        start = time.perf_counter()
        for mesh in meshes:
            publisher.publish(convert.mesh_to_msg(mesh))
        spin_until(node, lambda: len(grasps.objects()) >= count, timeout=600, step=0.005)
        elapsed = time.perf_counter() - start
        throughput = len(grasps.objects()) / elapsed
        report.result("topic_throughput_objects_per_s_7613", throughput)
        action_rows = _action_cancel_rows(node, report)
    finally:
        suite.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    report.table(
        [
            "target vertices",
            "vertices",
            "paper (s)",
            "service (s)",
            "speed-up vs paper",
            "offline (s)",
            "service overhead (s)",
            "force-closure",
        ],
        rows,
        caption=f"4-finger grasp of the procedural {OBJECT}, median of {repeats} runs",
    )
    report.table(
        ["vertices", *(f"{s} (ms)" for s in STAGES)], stage_rows, caption="Per-stage time, offline pipeline"
    )
    report.text(
        "Topic pipeline (segmentation, superquadric, handle, grasp nodes as separate processes, 2 cores): "
        f"{count} meshes of 7,613 vertices published at once, {len(grasps.objects())} grasps in "
        f"{elapsed:.2f} s: **{throughput:.2f} objects/s**. Speed-up = paper time / our service time "
        "(the paper's machine is older; the ratio is what the issue asks for). Service overhead = "
        "service round trip minus the offline pipeline on the same mesh."
    )
    report.table(
        ["cancelled during", "hand", "input", "goals", "cancel to result, median (ms)", "max (ms)",
         "status, in stage"],
        action_rows,
        caption=f"The action gbc/plan_grasp: a goal on the 900-vertex mug (time budget 60 s; as a cloud, "
        f"{CANCEL_CLOUD_POINTS} points sampled from it) cancelled as soon as its feedback names the "
        "stage; from the cancel request to the result at the client (target 100 ms)",
    )


# (stage cancelled in, hand, input): the 900-vertex mug as a mesh, or a cloud sampled from it.
CANCEL_CASES = (
    ("cloud_to_mesh", "allegro_right", "cloud"),
    ("segmentation", "allegro_right", "mesh"),
    ("superquadric", "allegro_right", "mesh"),
    ("handle", "allegro_right", "mesh"),
    ("grasp", "allegro_right", "mesh"),
    ("validation", "franka_hand", "mesh"),
)
CANCEL_CLOUD_POINTS = 20000  # reconstructed in seconds: the cancel lands inside


def _action_cancel_rows(node, report, cases: tuple = CANCEL_CASES) -> list[list]:
    """Per stage: how long a cancelled PlanGrasp goal takes to end, at the client, and the
    stages the goals stopped in (a short stage may end before the cancel arrives)."""
    from rclpy.action import ActionClient
    from std_msgs.msg import Header

    from gbc_common.geometry import sample_surface
    from gbc_interfaces.action import PlanGrasp
    from gbc_objects import make_object
    from gbc_ros import convert
    from gbc_ros.pointcloud import arrays_to_cloud
    from gbc_tools.ros_harness import spin_until

    client = ActionClient(node, PlanGrasp, "gbc/plan_grasp")
    assert client.wait_for_server(timeout_sec=60.0), "action server did not come up"
    mug = make_object(OBJECT, seed=8, target_vertices=900).mesh
    header = Header(frame_id="world")
    inputs = {
        "mesh": {"mesh": convert.mesh_to_msg(mug, header)},
        "cloud": {"cloud": arrays_to_cloud(sample_surface(mug, CANCEL_CLOUD_POINTS, seed=1).points, None,
                                           header), "object_id": mug.object_id},
    }
    rows = []
    for stage, hand, given in cases:
        latencies, codes, stopped_in = [], set(), set()
        for _ in range(3 if report.quick else 7):
            stages: list[str] = []
            goal = PlanGrasp.Goal(**inputs[given], hand_name=hand, time_budget=60.0,
                                  validate=stage == "validation", validation_budget=30.0)
            sent = client.send_goal_async(
                goal, feedback_callback=lambda message, seen=stages: seen.append(message.feedback.stage))
            spin_until(node, sent.done, 60.0, step=0.001)
            result = sent.result().get_result_async()
            spin_until(node, lambda seen=stages, wanted=stage: wanted in seen, 120.0, step=0.001)
            start = time.perf_counter()
            sent.result().cancel_goal_async()
            spin_until(node, result.done, 120.0, step=0.001)
            latencies.append(time.perf_counter() - start)
            status = result.result().result.status
            codes.add(status.code)
            stopped_in.add(status.stage)
        median = statistics.median(latencies)
        report.result(f"action_cancel_ms_{stage}", median * 1e3)
        outcome = "CANCELED" if codes == {13} else f"codes {sorted(codes)}"
        rows.append([stage, hand, given, len(latencies), median * 1e3, max(latencies) * 1e3,
                     f"{outcome} in {', '.join(sorted(stopped_in))}"])
    client.destroy()
    return rows
