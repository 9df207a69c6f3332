"""Reliability: hostile inputs (broken, lying or absurd files and clouds), loads and faults,
each run the way a user meets it (command line, service, topics, the suite process), and
counted as handled or not.

Corpus: `gbc_objects.hostile` (broken NPZ files, corrupt or lying mesh files,
absurd scales, inside-out meshes, a mug with 500 floating fragments, a triangle soup) and
clouds with huge float32 / float64 coordinates or little-endian data flagged big-endian).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TITLE = "Reliability: hostile inputs, load and faults"
ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "gbc_tools.cli"]
BUDGET = 2.0


@dataclass
class Outcome:
    defect: int
    case: str
    expected: str
    observed: str
    passed: bool
    seconds: float


def _cli(args: list[str], timeout: float = 300.0, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=timeout, env={**os.environ, **(env or {})}
    )


def _first_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return (lines[-1] if lines else "")[:110]


def file_cases(work: Path) -> list[Outcome]:
    """Defects 9, 11, 13: broken NPZ, corrupt mesh files, absurd scales (`gbc grasp FILE`)."""
    from gbc_common.geometry import face_normals
    from gbc_common.meshio import save_mesh
    from gbc_objects import hostile, make_object

    mug = make_object("mug", seed=0, target_vertices=900).mesh
    groups = [
        (9, hostile.broken_npz_files(work / "npz", mug), (2,)),
        (11, hostile.corrupt_mesh_files(work / "mesh", mug), (2,)),
        (13, hostile.absurd_scale_files(work / "scale", mug), (1, 2)),
    ]
    outcomes = []
    for defect, paths, codes in groups:
        for name, path in paths.items():
            start = time.perf_counter()
            done = _cli(["grasp", str(path), "--json"])
            seconds = time.perf_counter() - start
            clean = "Traceback" not in done.stderr
            refused = done.returncode in codes and clean
            if done.returncode == 1:  # a pipeline failure must say so in its JSON
                refused &= not json.loads(done.stdout or "{}").get("success", True)
            message = _first_line(done.stderr) or _first_line(done.stdout)
            outcomes.append(
                Outcome(
                    defect,
                    name,
                    f"exit {'/'.join(map(str, codes))}, a message",
                    f"exit {done.returncode}: {message}",
                    refused,
                    seconds,
                )
            )
    # Defect 12: an inside-out mesh gives the grasp of the right-side-out one.
    right = save_mesh(mug, work / "mug.ply")
    flipped = save_mesh(hostile.inside_out(mug), work / "mug_inside_out.ply")
    start = time.perf_counter()
    answers = [json.loads(_cli(["grasp", str(p), "--json"]).stdout or "{}") for p in (right, flipped)]
    outward = face_normals(mug)
    got = answers[1]
    ok = bool(got.get("success")) and got.get("handle_part") == answers[0].get("handle_part")
    dots = [float(np.dot(c["normal"], outward[c["face"]])) for c in got.get("contacts", [])]
    ok &= bool(dots) and min(dots) > 0.99
    outcomes.append(
        Outcome(
            12,
            "every face flipped",
            "same handle as the original, contact normals outward",
            f"handle {got.get('handle_part')} (original {answers[0].get('handle_part')}), "
            f"min normal . outward {min(dots, default=float('nan')):.3f}",
            ok,
            time.perf_counter() - start,
        )
    )
    return outcomes


def _cli_peak(args: list[str], timeout: float = 600.0) -> tuple[subprocess.CompletedProcess, float]:
    """A `gbc` command in its own process, and that process's peak resident memory (MiB)."""
    wrapper = ("import sys; from gbc_common.memory import peak_rss_mib; from gbc_tools.cli import main; "
               "code = main(sys.argv[1:]); print('PEAK_MIB', peak_rss_mib(), file=sys.stderr); "
               "sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", wrapper, *args], capture_output=True, text=True,
                          timeout=timeout)
    peak = [line.split()[1] for line in done.stderr.splitlines() if line.startswith("PEAK_MIB")]
    return done, float(peak[0]) if peak else float("nan")


def _error_line(stderr: str) -> str:
    return next((line for line in stderr.splitlines() if "error" in line), "")


def limit_cases(work: Path) -> list[Outcome]:
    """Issue 19, limits: a mesh just above the default size limit is refused before any
    work; one just below it is segmented, with its peak memory (`gbc segment FILE`)."""
    from gbc_common.meshio import save_mesh
    from gbc_common.model import ObjectMesh
    from gbc_objects import make_object
    from gbc_segmentation import SegmentationParams

    limit = SegmentationParams().max_vertices
    count = 3 * (limit // 3 + 1)  # a triangle soup just above the limit
    rng = np.random.default_rng(0)
    soup = save_mesh(ObjectMesh(rng.uniform(0.0, 0.1, (count, 3)), np.arange(count).reshape(-1, 3)),
                     work / "soup_over_limit.ply")
    below = make_object("mug", seed=0, target_vertices=int(0.97 * limit)).mesh
    below_path = save_mesh(below, work / "mug_at_limit.ply")
    outcomes = []
    start = time.perf_counter()
    done, peak = _cli_peak(["segment", str(soup), "--json"])
    seconds = time.perf_counter() - start
    outcomes.append(Outcome(
        19, f"limit: {count:,} vertices (segmentation.max_vertices {limit:,})",
        "exit 2 naming the limit, before any work",
        f"exit {done.returncode}, peak {peak:.0f} MiB: {_error_line(done.stderr)[:70]}",
        done.returncode == 2 and "max_vertices" in done.stderr and "Traceback" not in done.stderr, seconds))
    start = time.perf_counter()
    done, peak = _cli_peak(["segment", str(below_path), "--json"])
    seconds = time.perf_counter() - start
    outcomes.append(Outcome(
        19, f"limit: a mug of {below.vertex_count:,} vertices, {below.face_count:,} faces",
        "segmented; peak memory stated", f"exit {done.returncode}, peak {peak:.0f} MiB",
        done.returncode == 0, seconds))
    outcomes += cloud_limit_cases()
    return outcomes


# A PointCloud2 of N surface points with normals (a hammer) through what gbc/cloud and the
# service's cloud field run: cloud_to_arrays, then cloud_to_mesh with the default parameters.
CLOUD_AT_SIZE = """
import sys, time
from std_msgs.msg import Header
from gbc_common.errors import GbcError
from gbc_common.geometry import sample_surface
from gbc_common.memory import peak_rss_mib
from gbc_objects import make_object
from gbc_ros.pointcloud import arrays_to_cloud, cloud_to_arrays
from gbc_segmentation import CloudToMeshParams, cloud_to_mesh
samples = sample_surface(make_object("hammer", 0, 2000).mesh, int(sys.argv[1]), seed=0)
msg = arrays_to_cloud(samples.points, samples.normals, Header(frame_id="world"))
del samples
before = peak_rss_mib()
start = time.perf_counter()
try:
    mesh = cloud_to_mesh(*cloud_to_arrays(msg), CloudToMeshParams())
    print("OK", f"a mesh of {mesh.vertex_count:,} vertices")
except GbcError as error:
    print(error.code.name, error)
print("RESULT", time.perf_counter() - start, before, peak_rss_mib())
"""


def cloud_limit_cases() -> list[Outcome]:
    """Issue 19, limits: a cloud one point over cloud_to_mesh.max_points is refused naming
    the limit, one at the limit is reconstructed; each in its own process, peak memory
    (the cloud message built first: the peak before is that of holding it)."""
    from gbc_segmentation import CloudToMeshParams

    limit = CloudToMeshParams().max_points
    outcomes = []
    for count, expected in ((limit + 1, "INVALID_INPUT naming the limit, before any work"),
                            (limit, "reconstructed; peak memory stated")):
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", CLOUD_AT_SIZE, str(count)], capture_output=True,
                              text=True, timeout=600)
        result = [line.split()[1:] for line in done.stdout.splitlines() if line.startswith("RESULT")]
        seconds, before, peak = (float(v) for v in result[0]) if result else (float("nan"),) * 3
        said = next((line for line in done.stdout.splitlines() if not line.startswith("RESULT")), "")
        if count > limit:
            ok = said.startswith("INVALID_INPUT") and "cloud_to_mesh.max_points" in said
        else:
            ok = said.startswith("OK")
        outcomes.append(Outcome(
            19, f"limit: a cloud of {count:,} points (cloud_to_mesh.max_points {limit:,})", expected,
            f"{said[:100]}; after {seconds:.1f} s, peak {peak:.0f} MiB "
            f"({before:.0f} MiB holding the message)",
            ok and done.returncode == 0 and "Traceback" not in done.stderr, time.perf_counter() - start))
    return outcomes


def interrupt_cases(work: Path) -> list[Outcome]:
    """Defect 15: Ctrl-C early in a `gbc` command (the ./gbc script) never prints a
    traceback. It ends the command with 130 (or, while the script's shell is still setting
    up, with the shell killed by SIGINT, which a terminal shows as 130); in the interpreter's
    start-up, before GBC code runs, it is ignored and the command runs on. The command is a
    grasp of a 30,000-vertex mug, still running when the last signal comes."""
    from gbc_common.meshio import save_mesh
    from gbc_objects import make_object

    path = save_mesh(make_object("mug", seed=0, target_vertices=30_000).mesh, work / "interrupt.ply")
    outcomes = []
    for delay in (0.02, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0):
        process = subprocess.Popen(
            [str(ROOT / "gbc"), "grasp", str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        time.sleep(delay)
        running = process.poll() is None
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=300)
        quiet = b"Traceback" not in stderr
        code = process.returncode
        outcomes.append(
            Outcome(
                15,
                f"SIGINT after {delay:g} s",
                "exit 130 (or ignored in start-up), no traceback",
                f"exit {code}{'' if quiet else ', traceback'}{'' if running else ', ended before'}",
                running and quiet and (code in (130, -signal.SIGINT) or (code == 0 and delay < 0.5)),
                delay,
            )
        )
    return outcomes


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start_suite(domain: int, nodes: list[str] | None = None, params: Path | None = None) -> subprocess.Popen:
    args = [*CLI, "suite"]
    if nodes:
        args += ["--nodes", *nodes]
    if params:
        args += ["--params-file", str(params)]
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_children(process: subprocess.Popen, count: int, timeout: float = 60.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        children = _children(process.pid)
        if len(children) >= count:
            return children
        time.sleep(0.2)
    return _children(process.pid)


def supervision_cases(domain: int, work: Path) -> list[Outcome]:
    """Defects 5, 6, 8: orphans on SIGHUP / SIGKILL, a bad parameter file, two suites."""
    outcomes = []
    for signum in (signal.SIGHUP, signal.SIGKILL):
        suite = _start_suite(domain, ["segmentation", "handle"])
        children = _wait_children(suite, 2)
        time.sleep(3.0)  # nodes are up and spinning
        start = time.perf_counter()
        suite.send_signal(signum)
        suite.wait(timeout=60)
        deadline = time.monotonic() + 15
        while any(map(_alive, children)) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [pid for pid in children if _alive(pid)]
        for pid in left:
            os.kill(pid, signal.SIGKILL)
        outcomes.append(
            Outcome(
                6,
                f"{signal.Signals(signum).name} to gbc suite",
                "every node exits with it",
                f"{len(children) - len(left)} of {len(children)} nodes gone",
                bool(children) and not left,
                time.perf_counter() - start,
            )
        )
    bad = work / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    grasp:\n      fingers: 50\n")
    start = time.perf_counter()
    suite = _start_suite(domain, params=bad)
    try:
        _, stderr = suite.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        suite.kill()
        _, stderr = suite.communicate()
    outcomes.append(
        Outcome(
            8,
            "grasp.fingers: 50 in the parameter file",
            "exit 2 naming the parameter, no node",
            f"exit {suite.returncode}: {_first_line(stderr)}",
            suite.returncode == 2 and "fingers" in stderr,
            time.perf_counter() - start,
        )
    )
    first = _start_suite(domain, ["markers"])
    try:
        _wait_children(first, 1)
        time.sleep(3.0)
        start = time.perf_counter()
        second = _start_suite(domain, ["markers"])
        try:
            _, stderr = second.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            second.send_signal(signal.SIGTERM)
            _, stderr = second.communicate(timeout=60)
        outcomes.append(
            Outcome(
                5,
                "a second suite on the same domain",
                "refused (exit 2) naming the nodes",
                f"exit {second.returncode}: {_first_line(stderr)}",
                second.returncode == 2,
                time.perf_counter() - start,
            )
        )
    finally:
        first.send_signal(signal.SIGTERM)
        first.wait(timeout=60)
    return outcomes


def _node_pid(suite_pid: int, name: str) -> int | None:
    for pid in _children(suite_pid):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if name.encode() in command:
            return pid
    return None


def ros_cases(domain: int, report) -> list[Outcome]:
    """Defects 1-4, 7, 10, 12-14 through a running suite: the service and the topics."""
    import rclpy
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import Header
    from visualization_msgs.msg import MarkerArray

    from gbc_common.memory import resident_mib
    from gbc_interfaces.msg import Grasp as GraspMsg
    from gbc_interfaces.msg import ObjectMesh as ObjectMeshMsg
    from gbc_interfaces.msg import Status as StatusMsg
    from gbc_objects import hostile, make_object
    from gbc_objects.hostile import small_sphere
    from gbc_ros import convert
    from gbc_ros.stage_node import PIPELINE_QOS
    from gbc_tools.client import GraspClient, GraspRequest, build_request
    from gbc_tools.hostile_clouds import absurd_clouds
    from gbc_tools.ros_harness import Collector, probe_mesh, spin_until, wait_for_link

    def stamped(seconds: int) -> Header:
        header = Header(frame_id="world")
        header.stamp.sec = seconds
        return header

    outcomes: list[Outcome] = []
    suite = _start_suite(domain)
    rclpy.init()
    node = rclpy.create_node("gbc_bench_reliability")
    try:
        mesh_pub = node.create_publisher(ObjectMeshMsg, "gbc/mesh", PIPELINE_QOS)
        cloud_pub = node.create_publisher(PointCloud2, "gbc/cloud", PIPELINE_QOS)
        grasps = Collector(node, GraspMsg, "gbc/grasp")
        meshes = Collector(node, ObjectMeshMsg, "gbc/mesh")
        report.progress("waiting for the suite")
        wait_for_link(node, mesh_pub, grasps, probe_mesh, timeout=240)
        client = GraspClient(node)
        client.wait(120)
        mug = make_object("mug", seed=8, target_vertices=900).mesh

        def serves() -> bool:
            request = build_request(GraspRequest(fingers=3), mug, header=stamped(700))
            return client.call(request, 120).status.success

        report.progress("service cases")
        for name, cloud in absurd_clouds().items():
            request = build_request(GraspRequest(), None, np.zeros((0, 3)), None, stamped(710))
            request.cloud = cloud
            start = time.perf_counter()
            result = client.call(request, 120)
            seconds = time.perf_counter() - start
            ok = result.status.code == StatusMsg.INVALID_INPUT and serves()
            outcomes.append(
                Outcome(
                    1,
                    f"service: cloud with {name}",
                    "INVALID_INPUT, next request served",
                    f"{result.status.code.name}: {result.status.message[:70]}",
                    ok,
                    seconds,
                )
            )
        for name, mesh in (
            ("mug with 500 floating fragments", hostile.fragmented_mug(500)),
            ("3,922 random triangles", hostile.triangle_soup(3922)),
        ):
            request = build_request(GraspRequest(time_budget=BUDGET), mesh, header=stamped(730))
            start = time.perf_counter()
            result = client.call(request, 300)
            seconds = time.perf_counter() - start
            served = result.status.timings.get("service", float("nan"))
            outcomes.append(
                Outcome(
                    7,
                    f"service, {BUDGET:g} s budget: {name}",
                    f"answered within {1.1 * BUDGET:g} s (round trip)",
                    f"{result.status.code.name} after {seconds:.2f} s ({served:.2f} s in the service)",
                    seconds <= 1.1 * BUDGET,
                    seconds,
                )
            )
        for seed in (2**31, 2**32 - 1):
            start = time.perf_counter()
            request = build_request(GraspRequest(fingers=3, seed=seed), mug, header=stamped(740))
            result = client.call(request, 120)
            outcomes.append(
                Outcome(
                    14,
                    f"service: seed {seed}",
                    "accepted",
                    result.status.code.name,
                    result.status.success,
                    time.perf_counter() - start,
                )
            )
        huge = convert.mesh_from_msg(convert.mesh_to_msg(mug))
        huge.vertices = huge.vertices * 1e37
        start = time.perf_counter()
        result = client.call(build_request(GraspRequest(), huge, header=stamped(750)), 120)
        outcomes.append(
            Outcome(
                13,
                "service: mesh at 1e37 m",
                "INVALID_INPUT",
                f"{result.status.code.name}: {result.status.message[:70]}",
                result.status.code == StatusMsg.INVALID_INPUT,
                time.perf_counter() - start,
            )
        )

        report.progress("topic cases")
        stamps = {c.header.stamp.sec for c in absurd_clouds().values()}
        for cloud in absurd_clouds().values():
            cloud_pub.publish(cloud)
        start = time.perf_counter()
        spin_until(node, lambda: len([m for m in meshes.messages if m.header.stamp.sec in stamps]) >= 3, 60)
        answered = [m for m in meshes.messages if m.header.stamp.sec in stamps]
        outcomes.append(
            Outcome(
                2,
                "gbc/cloud: the three absurd clouds",
                "three INVALID_INPUT answers, node up",
                f"{len(answered)} answers: {sorted({m.status.code for m in answered})}",
                len(answered) == 3
                and all(m.status.code == StatusMsg.INVALID_INPUT for m in answered)
                and _node_pid(suite.pid, "cloud_to_mesh") is not None,
                time.perf_counter() - start,
            )
        )
        empty = ObjectMeshMsg(header=stamped(1200), object_id="empty_mesh")
        before = len(grasps.messages)
        mesh_pub.publish(empty)
        start = time.perf_counter()
        spin_until(node, lambda: any(m.object_id == "empty_mesh" for m in grasps.messages[before:]), 60)
        got = [m for m in grasps.messages[before:] if m.object_id == "empty_mesh"]
        carried = bool(got) and got[0].status.code == StatusMsg.INVALID_INPUT
        carried &= bool(got) and got[0].status.stage == "segmentation"
        carried &= bool(got) and "upstream" not in got[0].status.message
        outcomes.append(
            Outcome(
                10,
                "gbc/mesh: empty mesh, answer on gbc/grasp",
                "INVALID_INPUT from segmentation",
                f"code {got[0].status.code} in {got[0].status.stage}: {got[0].status.message[:50]}"
                if got
                else "no answer",
                carried,
                time.perf_counter() - start,
            )
        )
        count = 150
        before = len(grasps.messages)
        start = time.perf_counter()
        for index in range(count):
            mesh_pub.publish(convert.mesh_to_msg(small_sphere(index), stamped(1300)))

        def burst() -> list:
            return [m for m in grasps.messages[before:] if m.object_id.startswith("sphere_")]

        spin_until(node, lambda: len(burst()) >= count, timeout=600)
        seconds = time.perf_counter() - start
        outcomes.append(
            Outcome(
                4,
                f"gbc/mesh: {count} meshes at once",
                f"{count} answers",
                f"{len(burst())} answers ({sum(m.status.success for m in burst())} grasps)",
                len(burst()) == count,
                seconds,
            )
        )
        soup = hostile.triangle_soup(3922)
        before = len(grasps.messages)
        start = time.perf_counter()
        mesh_pub.publish(convert.mesh_to_msg(soup, stamped(1400)))
        mesh_pub.publish(convert.mesh_to_msg(mug, stamped(1401)))
        spin_until(node, lambda: any(m.object_id == mug.object_id for m in grasps.messages[before:]), 600)
        seconds = time.perf_counter() - start
        outcomes.append(
            Outcome(
                7,
                "gbc/mesh: random triangles, then a mug",
                "the mug answered within 30 s",
                f"mug answered after {seconds:.1f} s",
                seconds <= 30.0,
                seconds,
            )
        )

        report.progress("markers memory")
        markers_pid = _node_pid(suite.pid, "markers")
        fragments = hostile.fragmented_mug(500)
        rows = []
        for watching in (False, True):
            collector = Collector(node, MarkerArray, "gbc/markers") if watching else None
            spin_until(node, lambda: False, timeout=2.0)
            base = resident_mib(markers_pid)
            before = len(grasps.messages)
            peak = base
            mesh_pub.publish(convert.mesh_to_msg(fragments, stamped(1500 + int(watching))))

            def done(b=before) -> bool:
                return any(m.object_id == fragments.object_id for m in grasps.messages[b:])

            deadline = time.monotonic() + 300
            while not done() and time.monotonic() < deadline:
                spin_until(node, lambda: False, timeout=0.2)
                peak = max(peak, resident_mib(markers_pid))
            for _ in range(25):
                spin_until(node, lambda: False, timeout=0.2)
                peak = max(peak, resident_mib(markers_pid))
            after = resident_mib(markers_pid)
            points = 0
            if collector is not None:
                points = max((sum(len(m.points) for m in a.markers) for a in collector.messages), default=0)
                node.destroy_subscription(collector.subscription)
            rows.append((watching, base, peak, after, points))
            outcomes.append(
                Outcome(
                    3,
                    f"markers, 502-part object, {'with' if watching else 'no'} subscriber",
                    "bounded: < 300 MB growth, memory returned",
                    f"RSS {base:.0f} -> peak {peak:.0f} -> {after:.0f} MB, {points} marker points",
                    peak - base < 300 and after - base < 100,
                    0.0,
                )
            )
        report.result("markers_rss_mb", [list(r) for r in rows])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        suite.send_signal(signal.SIGTERM)
        try:
            suite.wait(timeout=60)
        except subprocess.TimeoutExpired:
            suite.kill()
    return outcomes


def run(report) -> None:
    domain = 150 + os.getpid() % 50
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    outcomes: list[Outcome] = []
    stages: list[tuple[str, Callable[[], list[Outcome]]]] = []
    with tempfile.TemporaryDirectory() as directory:
        work = Path(directory)
        stages = [
            ("files", lambda: file_cases(work)),
            ("interrupts", lambda: interrupt_cases(work)),
            ("limits", lambda: limit_cases(work)),
            ("suite", lambda: ros_cases(domain, report)),
            ("supervision", lambda: supervision_cases((domain + 7) % 230, work)),
        ]
        for name, stage in stages:
            report.progress(f"{name} cases")
            outcomes += stage()
    outcomes.sort(key=lambda o: o.defect)
    passed = sum(o.passed for o in outcomes)
    report.text(
        f"{passed} of {len(outcomes)} hostile cases handled. Each case is one defect of issue 22 "
        "met the way a user meets it; `python bench/run.py --only reliability` reruns them. "
        "Files go through `gbc grasp FILE --json`; service and topic cases through one "
        "`gbc suite` on a private ROS domain; supervision cases start their own suites."
    )
    report.table(
        ["defect", "case", "expected", "observed", "handled", "s"],
        [
            [o.defect, o.case, o.expected, o.observed, "yes" if o.passed else "NO", o.seconds]
            for o in outcomes
        ],
    )
    report.result("handled", passed)
    report.result("cases", len(outcomes))
    drills(report, domain)
    report.result(
        "outcomes",
        [
            {
                "defect": o.defect,
                "case": o.case,
                "passed": o.passed,
                "observed": o.observed,
                "seconds": o.seconds,
            }
            for o in outcomes
        ],
    )


def drills(report, domain: int) -> None:
    """Issue 19's measured drills (bench/reliability_drills.py), each with its table."""
    sys.path.insert(0, str(ROOT / "bench"))
    import reliability_drills as drill

    quick = report.quick
    examples = 100 if quick else drill.FUZZ_EXAMPLES
    table, run = drill.fuzz(report, examples)
    report.text(
        f"**Fuzzing** (Hypothesis, {examples} random cases per entry point, with its example database in "
        f"`.hypothesis/gbc-fuzz`; the test suite runs a fixed-seed slice of the same tests, "
        f"`tests/integration/test_fuzz_nodes.py`). Property: answered once with a status code "
        f"naming the problem, within a bound (60 s topics and files, 90 s requests), no traceback to the "
        f"user, every node up. pytest exit {run['pytest_exit']}, {run['seconds']:.0f} s"
        + (f"; failing: {'; '.join(run['failed'])}" if run["failed"] else "") + "."
    )
    report.table(["entry point", "cases", "answered OK", "refused (a status naming it)", "crashes",
                  "hangs", "tracebacks", "unanswered", "median / max s",
                  "cases per kind (file suffix; raw goal's shape_mesh)"], table)
    report.result("fuzz", {"table": table, **run})

    rows = drill.budgets((domain + 11) % 230, report)
    report.table(["budget (s): planning + validation", "request", "status", "in the service (s)",
                  "round trip (s)", "round trip / budget", "round trip within budget + 10 %"], rows,
                 caption="Time budgets: the client's round trip on heavy requests (from the call to "
                         "the answer in hand, the answer's conversion on both sides included) against "
                         "budget + 10 % (time_budget, plus validation_budget when the request "
                         "validates); the service's own time beside it")
    report.result("budgets", rows)

    clients, requests = (drill.LOAD_CLIENTS, 25) if quick else (drill.LOAD_CLIENTS, drill.LOAD_REQUESTS)
    rows, summary = drill.load((domain + 13) % 230, report, clients, requests)
    report.table(
        ["requests", "sent", "answered", "wrong", "identical to a lone client's answer", "p50 (s)",
         "p95 (s)", "p99 (s)"], rows,
        caption=f"Load: {clients} concurrent service clients x {requests} requests (valid objects of "
                f"{', '.join(map(str, drill.LOAD_SIZES))} vertices; exactly "
                f"{round(drill.BAD_SHARE * requests)} bad of each client's {requests}, "
                f"{', '.join(drill.BAD_KINDS)} in turn, placed by the "
                f"client's seed), "
                f"{summary['requests_per_s']:.1f} requests/s over {summary['wall_s']:.0f} s")
    report.result("load", summary)

    seconds, warmup = (60.0, 30.0) if quick else (drill.SOAK_SECONDS, drill.SOAK_WARMUP_S)
    rows, summary = drill.soak((domain + 17) % 230, report, seconds, warmup)
    report.table(
        ["node", "RSS before the warm-up (MiB)", "at the soak's first sample", "at the end", "peak",
         "growth: last minute's median - first minute's (target < 20 MB)", "end - first sample",
         "peak - first sample", "restarts"], rows,
        caption=f"Soak: a warm-up of {summary['warmup_s']:.0f} s ({summary['warmup_steps']} steps, every "
                f"kind below sent at least once) of the same traffic, then {seconds / 60:g} min whose "
                f"growth is judged from the median RSS of its first minute to that of its last (six "
                f"samples each). Each step one input on the topic "
                f"pipeline and one service request, in turn: meshes ({len(drill.SOAK_MESHES)} objects) "
                f"on gbc/mesh and clouds ({len(drill.SOAK_CLOUD_SEEDS)} hammers, "
                f"{drill.CLOUD_POINTS} points) on gbc/cloud; requests "
                f"{', '.join(name for name, _ in drill.SOAK_REQUESTS)}; 20 % of the inputs and of the "
                f"requests bad. Soak counts (answered / as expected): {_soak_counts(summary['counts'])}; "
                f"RSS sampled every {drill.SOAK_SAMPLE_S:g} s")
    report.result("soak", {k: v for k, v in summary.items() if k != "samples"})
    _soak_plot(report, summary["samples"])

    from gbc_tools.loss_tracker import WatchdogParams

    burst = 30 if quick else drill.BURST
    rows = drill.faults((domain + 19) % 230, report, burst)
    watchdog = WatchdogParams()  # the suite's defaults, which the drill runs with
    report.table(
        ["killed (SIGKILL)", "inputs sent", "answered once", "lost", "duplicated", "grasps",
         "NODE_DIED (watchdog)", "restarted", "next burst", "s / when", "ids never answered"], rows,
        caption=f"Faults: each stage killed while a burst of {burst} objects flows (5 answered before "
                f"the kill): clouds of {drill.CLOUD_POINTS} points with normals on gbc/cloud for "
                "cloud_to_mesh, meshes of 400 vertices on gbc/mesh for the others; the watchdog "
                "answers NODE_DIED for what the dead process held "
                f"(watchdog.lease {watchdog.lease:g} s, watchdog.take_timeout {watchdog.take_timeout:g} s) "
                "and the suite restarts it")
    report.result("faults", rows)


def _soak_counts(counts: dict) -> str:
    """"kind answered/sent" per topic input and "kind as expected/sent" per request."""
    parts = []
    for key in sorted(counts):
        if key.count(" ") and not key.endswith(("answered", "as expected", "other")):
            good = counts.get(f"{key} answered", counts.get(f"{key} as expected", 0))
            parts.append(f"{key} {good}/{counts[key]}")
    return "; ".join(parts)


def _soak_plot(report, samples: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 3.5))
    for name, series in samples.items():
        times, values = np.array(series).T
        axes.plot(times / 60.0, values, label=name)
    axes.axvline(0.0, color="grey", linewidth=0.8, linestyle="--")  # the warm-up's end
    axes.set_xlabel("minutes from the soak's first sample (warm-up before 0)")
    axes.set_ylabel("RSS (MiB)")
    axes.set_title("Soak: resident memory per node")
    axes.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    figure.savefig(report.plot_path("soak_rss"), dpi=110)
    plt.close(figure)
