"""The reliability benchmark's measured drills (issue 19): fuzzing at every entry point,
time budgets, load, soak, and stage processes killed mid-burst. `bench_reliability` runs
them after its hostile cases; each returns what its table shows.

Every drill that needs ROS runs its own suite (gbc_tools.suite.Suite, one process per node)
on a ROS domain of its own, and this process's rclpy context on that domain.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections import Counter, defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
FUZZ_TEST = ROOT / "tests" / "integration" / "test_fuzz_nodes.py"
FUZZ_EXAMPLES = 1000
LOAD_CLIENTS, LOAD_REQUESTS = 8, 200
LOAD_SIZES = (400, 1500, 7613)  # vertices of the valid objects
BAD_SHARE = 0.2
SOAK_SECONDS = 600.0
SOAK_SAMPLE_S = 10.0
SOAK_WARMUP_S = 90.0  # of the soak's own traffic before its first sample (imports, caches, pools filled)
BURST = 100
CLOUD_POINTS = 1500  # points of each cloud in the cloud_to_mesh burst (hammers, with normals)
KILLED_STAGES = ("cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp")


# --- Fuzzing ---------------------------------------------------------------------------------


def fuzz(report, examples: int = FUZZ_EXAMPLES) -> tuple[list[list], dict]:
    """test_fuzz_nodes with `examples` cases per entry point (random, with the example
    database), in a pytest process of its own; per entry point what its cases recorded."""
    records = Path(os.environ.get("TMPDIR", "/tmp")) / f"gbc_fuzz_{os.getpid()}.jsonl"
    records.unlink(missing_ok=True)
    env = {**os.environ, "GBC_FUZZ_EXAMPLES": str(examples), "GBC_FUZZ_REPORT": str(records)}
    env.pop("ROS_DOMAIN_ID", None)  # the test run picks a domain of its own
    report.progress(f"fuzzing: {examples} cases per entry point")
    start = time.perf_counter()
    # No whole-test time limit: a thousand cases of one entry point take longer than the
    # suite's 600 s on a slow machine, and each case is bounded (and counted) on its own.
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:warnings", "--timeout=0",
                           str(FUZZ_TEST)], cwd=ROOT, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    rows = [json.loads(line) for line in records.read_text().splitlines()] if records.exists() else []
    records.unlink(missing_ok=True)
    by_entry: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_entry[row["entry"]].append(row)
    table = []
    for entry, cases in by_entry.items():
        outcomes = Counter(c["outcome"] for c in cases)
        crashes = sum(n for o, n in outcomes.items() if o.startswith("crash"))
        refused = sum(n for o, n in outcomes.items() if o.startswith("refused"))
        table.append([entry, len(cases), outcomes["answered"], refused, crashes,
                      sum(c["hang"] for c in cases), outcomes["traceback"], outcomes["unanswered"],
                      f"{np.median([c['seconds'] for c in cases]):.3f} / "
                      f"{max(c['seconds'] for c in cases):.2f}", cases_by_kind(cases)])
    failed = [line for line in done.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))]
    return table, {"pytest_exit": done.returncode, "failed": failed, "seconds": seconds,
                   "tail": done.stdout[-3000:] if done.returncode else ""}


def cases_by_kind(cases: list[dict]) -> str:
    """"kind n, ..." over the cases that recorded a kind (a file's suffix, a raw goal's
    shape_mesh), most first; "-" when none did."""
    kinds = Counter(c["kind"] for c in cases if c.get("kind"))
    return ", ".join(f"{kind} {count}" for kind, count in kinds.most_common()) or "-"


# --- A suite of our own ---------------------------------------------------------------------


@contextmanager
def running_suite(domain: int, nodes: list[str], report, ready: bool = True) -> Iterator:
    """A Suite of `nodes` on `domain`, this process's rclpy on it, a node for the drill."""
    import rclpy

    from gbc_tools.suite import Suite, default_params_file

    os.environ["ROS_DOMAIN_ID"] = str(domain)
    suite = Suite(nodes, default_params_file(), respawn=True)
    suite.start()
    rclpy.init(domain_id=domain)
    node = rclpy.create_node(f"gbc_bench_drill_{os.getpid()}")
    try:
        yield suite, node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        suite.stop()


def rss_mib(pid: int) -> float:
    """`pid`'s resident memory (MiB), NaN once it is gone (a killed stage between samples)."""
    from gbc_common.memory import resident_mib

    try:
        return resident_mib(pid)
    except OSError:
        return float("nan")


def _request(mesh, object_id: str, **fields):
    from std_msgs.msg import Header

    from gbc_tools.client import GraspRequest, build_request

    request = build_request(GraspRequest(**fields), mesh, header=Header(frame_id="world"))
    request.mesh.object_id = object_id
    return request


BAD_KINDS = ("NaN vertex", "empty mesh", "fingers 50", "unknown hand", "empty frame")


def _bad_request(kind: str, mesh, object_id: str):
    from gbc_common.errors import ErrorCode

    request = _request(mesh, object_id)
    if kind == "NaN vertex":
        values = np.array(request.mesh.vertices, dtype=np.float32)
        values[4] = np.nan
        request.mesh.vertices = values.tolist()
        return request, ErrorCode.INVALID_INPUT
    if kind == "empty mesh":
        request.mesh.vertices, request.mesh.triangles = [], []
        return request, ErrorCode.INVALID_INPUT
    if kind == "fingers 50":
        request.fingers = 50
        return request, ErrorCode.INVALID_PARAMETER
    if kind == "unknown hand":
        request.hand_name = "no_such_hand"
        return request, ErrorCode.INVALID_PARAMETER
    request.mesh.header.frame_id = ""
    return request, ErrorCode.INVALID_INPUT


# --- Time budgets ------------------------------------------------------------------------------


def budgets(domain: int, report) -> list[list]:
    """Requests with a time budget on heavy inputs: the client's round trip (from the call
    to the answer in hand) against budget + 10 %, and the service's own time beside it."""
    from gbc_objects import hostile, make_object
    from gbc_tools.client import GraspClient

    cases = [("mug, 7613 vertices, hand barrett_bh282 + validation",
              make_object("mug", 3, 7613).mesh, {"hand_name": "barrett_bh282", "validate": True}),
             ("mug with 500 floating fragments", hostile.fragmented_mug(500), {}),
             ("3,922 random triangles", hostile.triangle_soup(3922), {}),
             ("jug, 7613 vertices, 10 point contacts", make_object("jug", 1, 7613).mesh, {"fingers": 10})]
    rows = []
    with running_suite(domain, ["plan_grasp_service"], report) as (_, node):
        client = GraspClient(node)
        client.wait(120.0)
        report.progress("time budgets")
        for budget in (0.25, 1.0, 2.0):
            for name, mesh, fields in cases:
                request = _request(mesh, f"budget_{budget}", time_budget=budget, **fields)
                # Validation's simulated trials have a budget of their own, after planning's.
                allowed = budget
                if fields.get("validate"):
                    request.validation_budget = budget / 2
                    allowed += request.validation_budget
                start = time.perf_counter()
                result = client.call(request, allowed + 120.0)
                round_trip = time.perf_counter() - start
                served = result.status.timings.get("service", float("nan"))
                rows.append([f"{budget:g}" + (f" + {allowed - budget:g}" if allowed > budget else ""), name,
                             result.status.code.name, served, round_trip, round_trip / allowed,
                             "yes" if round_trip <= 1.1 * allowed else "NO"])
    return rows


# --- Load -----------------------------------------------------------------------------------


@dataclass
class LoadAnswer:
    client: int
    kind: str  # "valid <size>" or a BAD_KINDS entry
    seconds: float
    correct: bool
    identical: bool  # a valid answer equal to the one given to a lone client
    code: str


def _grasp_signature(response) -> tuple:
    grasp = response.grasps[0] if response.grasps else None
    if grasp is None:
        return ()
    return (round(grasp.epsilon, 9), tuple(round(c.position.x, 7) for c in grasp.contacts))


def load_plan(seed: int, requests: int) -> list[tuple[int, str | None]]:
    """One client's requests in order: (object size, bad kind or None for a valid one).
    Exactly round(BAD_SHARE * requests) are bad, the BAD_KINDS in turn, at positions and
    with sizes drawn from `seed`."""
    rng = np.random.default_rng(seed)
    bad = round(BAD_SHARE * requests)
    kinds: list[str | None] = [BAD_KINDS[i % len(BAD_KINDS)] for i in range(bad)] + [None] * (requests - bad)
    order = rng.permutation(requests)
    sizes = rng.integers(len(LOAD_SIZES), size=requests)
    return [(LOAD_SIZES[int(sizes[n])], kinds[int(order[n])]) for n in range(requests)]


def load(domain: int, report, clients: int = LOAD_CLIENTS, requests: int = LOAD_REQUESTS
         ) -> tuple[list, dict]:
    """`clients` concurrent service clients, `requests` each: valid objects of three sizes
    and exactly BAD_SHARE bad requests per client, in an order seeded by the client's
    index (load_plan)."""
    import rclpy

    from gbc_common.errors import ErrorCode
    from gbc_objects import make_object
    from gbc_tools.client import GraspClient

    kinds = ("mug", "hammer", "mug")
    objects = {size: make_object(kinds[i], i, size).mesh for i, size in enumerate(LOAD_SIZES)}
    answers: list[LoadAnswer] = []
    lock = threading.Lock()
    with running_suite(domain, ["plan_grasp_service"], report) as (_, node):
        lone = GraspClient(node)
        lone.wait(120.0)
        reference = {}
        for size, mesh in objects.items():
            response = lone.response(_request(mesh, f"reference_{size}", fingers=4, time_budget=30.0), 300.0)
            reference[size] = _grasp_signature(response)

        def client_loop(index: int) -> None:
            own = rclpy.create_node(f"gbc_load_client_{index}")
            client = GraspClient(own)
            client.wait(60.0)
            plan = load_plan(index, requests)
            try:
                for n, (size, kind) in enumerate(plan):
                    object_id = f"load_{index}_{n}"
                    if kind is not None:
                        request, expected = _bad_request(kind, objects[size], object_id)
                    else:
                        kind, expected = f"valid {size}", ErrorCode.OK
                        request = _request(objects[size], object_id, fingers=4, time_budget=30.0)
                    start = time.perf_counter()
                    response = client.response(request, 600.0)
                    seconds = time.perf_counter() - start
                    code = "none" if response is None else ErrorCode(response.status.code).name
                    correct = (response is not None and response.status.code == expected
                               and response.grasp.object_id in (object_id, ""))
                    if correct and expected == ErrorCode.OK:
                        correct = response.grasp.force_closure and response.grasp.object_id == object_id
                    identical = (expected != ErrorCode.OK or
                                 (response is not None and _grasp_signature(response) == reference[size]))
                    with lock:
                        answers.append(LoadAnswer(index, kind, seconds, correct, identical, code))
            finally:
                own.destroy_node()

        report.progress(f"load: {clients} clients x {requests} requests")
        start = time.perf_counter()
        threads = [threading.Thread(target=client_loop, args=(i,)) for i in range(clients)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        wall = time.perf_counter() - start
    rows = []
    for kind in sorted({a.kind for a in answers}):
        chosen = [a for a in answers if a.kind == kind]
        seconds = np.array([a.seconds for a in chosen])
        rows.append([kind, len(chosen), sum(a.code != "none" for a in chosen),
                     sum(not a.correct for a in chosen), sum(a.identical for a in chosen),
                     *np.percentile(seconds, [50, 95, 99])])
    seconds = np.array([a.seconds for a in answers])
    summary = {"sent": clients * requests, "answered": sum(a.code != "none" for a in answers),
               "wrong": sum(not a.correct for a in answers), "wall_s": wall,
               "p50_p95_p99_s": [float(v) for v in np.percentile(seconds, [50, 95, 99])],
               "requests_per_s": len(answers) / wall}
    rows.append(["all", len(answers), summary["answered"], summary["wrong"],
                 sum(a.identical for a in answers), *summary["p50_p95_p99_s"]])
    return rows, summary


# --- Soak -------------------------------------------------------------------------------------


SOAK_MESHES = (("mug", 0, 400), ("hammer", 1, 1500), ("pan", 2, 7613), ("jug", 3, 900),
               ("saucepan", 4, 2000), ("kettle", 5, 1200))  # kind, seed, vertices
SOAK_CLOUD_SEEDS = (10, 11, 12)  # hammers sampled as clouds of CLOUD_POINTS points with normals
SOAK_REQUESTS = (("4 point contacts", {"fingers": 4}), ("franka_hand", {"hand_name": "franka_hand"}),
                 ("barrett_bh282", {"hand_name": "barrett_bh282"}),
                 ("franka_hand + validation", {"hand_name": "franka_hand", "validate": True,
                                               "validation_budget": 0.5}))
SOAK_CYCLE = 25  # steps after which every kind of input and request (each BAD_KINDS entry) has been sent


def soak_step(step: int) -> tuple[str, str]:
    """What step `step` of the soak sends: (topic input, service request). Topic inputs:
    "bad mesh" / "bad cloud" every 5th (in turn), else every 3rd "cloud", else "mesh";
    requests: a BAD_KINDS entry every 5th, else the SOAK_REQUESTS in turn."""
    if step % 5 == 4:
        topic = "bad cloud" if (step // 5) % 2 else "bad mesh"
    else:
        topic = "cloud" if step % 3 == 2 else "mesh"
    if step % 5 == 2:
        request = BAD_KINDS[(step // 5) % len(BAD_KINDS)]
    else:
        request = SOAK_REQUESTS[(step - (step + 2) // 5) % len(SOAK_REQUESTS)][0]  # the valid ones in turn
    return topic, request


def minute_trend(times: np.ndarray, values: np.ndarray) -> float:
    """The soak's last minute's median sample less its first minute's: a leak's growth, with
    the +-10 MB that a heap trim or a middleware pool's refill moves one sample left out."""
    end = times[-1]
    return float(np.median(values[times >= end - 60.0]) - np.median(values[times <= times[0] + 60.0]))


def soak(domain: int, report, seconds: float = SOAK_SECONDS, warmup: float = SOAK_WARMUP_S
         ) -> tuple[list, dict]:
    """Mixed traffic: meshes on gbc/mesh and clouds on gbc/cloud through the topic pipeline,
    requests (point contacts, two hands, validation) to the service, 20 % of each bad, one
    at a time each (soak_step). A warm-up of `warmup` s (at least one SOAK_CYCLE) of the
    same traffic fills imports, caches and pools; then `seconds` of it, with every node's
    RSS sampled from the warm-up's end: growth is judged from that first sample."""
    from std_msgs.msg import Header

    from gbc_common.errors import ErrorCode
    from gbc_common.geometry import sample_surface
    from gbc_objects import make_object
    from gbc_ros import convert
    from gbc_ros.pointcloud import arrays_to_cloud
    from gbc_tools.client import GraspClient
    from gbc_tools.fault_drill import FaultDrill, input_id
    from gbc_tools.node_table import NODES
    from gbc_tools.ros_harness import spin_until

    meshes = [make_object(kind, seed, size).mesh for kind, seed, size in SOAK_MESHES]
    clouds = [sample_surface(make_object("hammer", seed, 400).mesh, CLOUD_POINTS, seed=seed)
              for seed in SOAK_CLOUD_SEEDS]
    requests = dict(SOAK_REQUESTS)
    samples: dict[str, list[tuple[float, float]]] = defaultdict(list)
    counts: Counter = Counter()
    with running_suite(domain, list(NODES), report) as (suite, node):
        drill = FaultDrill(node, suite, "/")
        drill.ready()
        drill.ready_clouds()
        client = GraspClient(node)
        client.wait(120.0)
        rng = np.random.default_rng(0)

        def sample(now: float) -> None:
            for name, process in suite.processes.items():
                samples[name].append((now, rss_mib(process.pid)))

        def topic_input(kind: str, step: int):
            if "cloud" in kind:
                header = Header(frame_id="world")
                header.stamp.sec = 500_000 + step  # a cloud's id is its stamp's
                if kind == "bad cloud":  # not one finite point: refused
                    return arrays_to_cloud(np.full((50, 3), np.nan), None, header)
                points = clouds[int(rng.integers(len(clouds)))]
                return arrays_to_cloud(points.points, points.normals, header)
            msg = convert.mesh_to_msg(meshes[int(rng.integers(len(meshes)))])
            msg.object_id, msg.header.frame_id = f"soak_{step}", "world"
            if kind == "bad mesh":
                msg.vertices = msg.vertices[:-1]  # not whole triples: refused
            return msg

        def one_step(step: int) -> None:
            topic, kind = soak_step(step)
            msg = topic_input(topic, step)
            wanted = input_id(msg)
            drill.answers.messages.clear()
            (drill.cloud_publisher if "cloud" in topic else drill.publisher).publish(msg)
            counts[f"topic {topic}"] += 1
            answered = spin_until(node, lambda: any(m.object_id == wanted for m in drill.answers.messages),
                                  120.0)
            counts[f"topic {topic} answered"] += answered
            mesh = meshes[int(rng.integers(len(meshes)))]
            if kind in requests:
                fields = dict(requests[kind])
                validation = fields.pop("validation_budget", 0.0)
                request = _request(mesh, f"soak_request_{step}", time_budget=5.0, **fields)
                request.validation_budget = validation
                expected = ErrorCode.OK
            else:
                request, expected = _bad_request(kind, mesh, f"soak_request_{step}")
            result = client.call(request, 120.0)
            counts[f"request {kind}"] += 1
            counts[f"request {kind} " + ("as expected" if result.status.code == expected else "other")] += 1
            suite.poll()

        report.progress(f"soak: {warmup:g} s of warm-up, then {seconds:g} s of mixed traffic")
        step = 0
        begun = time.monotonic()
        sample(-(warmup))
        while time.monotonic() - begun < warmup or step < SOAK_CYCLE:
            one_step(step)
            step += 1
        warmup_steps, warmup_s = step, time.monotonic() - begun
        start = next_sample = time.monotonic()
        soak_counts = Counter()
        while time.monotonic() - start < seconds:
            now = time.monotonic()
            if now >= next_sample:
                sample(now - start)
                next_sample += SOAK_SAMPLE_S
            before = Counter(counts)
            one_step(step)
            soak_counts += counts - before
            step += 1
        sample(time.monotonic() - start)
        restarts = dict(suite.restarts)
        drill.close()
    rows = []
    for name, series in samples.items():
        times, values = np.array(series).T
        soaking, soak_times = values[times >= 0.0], times[times >= 0.0]
        first = soaking[0]
        rows.append([name, values[0], first, soaking[-1], soaking.max(), minute_trend(soak_times, soaking),
                     soaking[-1] - first, soaking.max() - first, restarts.get(name, 0)])
    return rows, {"seconds": seconds, "warmup_s": warmup_s, "warmup_steps": warmup_steps,
                  "soak_steps": step - warmup_steps, "counts": dict(soak_counts),
                  "samples": dict(samples)}


# --- Faults -----------------------------------------------------------------------------------


def faults(domain: int, report, burst: int = BURST) -> list[list]:
    """Each stage SIGKILLed in turn during a burst of `burst` objects (clouds on gbc/cloud
    for cloud_to_mesh, meshes on gbc/mesh for the others); then a burst served whole. Last,
    the service server SIGKILLed with a request pending, then served again."""
    from gbc_tools.fault_drill import FaultDrill, burst_clouds, burst_objects

    def objects(stage: str, tag: str) -> list:
        if stage == "cloud_to_mesh":  # a cloud's id is its stamp's: each burst its own seconds
            return burst_clouds(1_000_000 if tag == "killed" else 1_100_000, burst, CLOUD_POINTS)
        return burst_objects(f"{stage}_{tag}", burst)

    rows = []
    nodes = ["cloud_to_mesh", "segmentation", "superquadric", "handle", "grasp", "watchdog"]
    with running_suite(domain, nodes, report) as (suite, node):
        drill = FaultDrill(node, suite, "/")
        drill.ready()
        for stage in KILLED_STAGES:
            report.progress(f"faults: SIGKILL {stage} mid-burst")
            wait = 600.0 if stage == "cloud_to_mesh" else 180.0
            if stage == "cloud_to_mesh":
                drill.ready_clouds()
            killed = drill.burst(objects(stage, "killed"), kill=stage, kill_after=5, timeout=wait)
            drill.ready()
            if stage == "cloud_to_mesh":
                drill.ready_clouds()
            after = drill.burst(objects(stage, "after"), timeout=wait)
            rows.append([stage, killed.sent, killed.answered_once, killed.lost, killed.duplicated,
                         killed.succeeded, killed.node_died, "yes" if killed.restarted else "NO",
                         f"{after.answered_once}/{after.sent} ({after.succeeded} grasps)", killed.seconds,
                         ", ".join(killed.missing + after.missing) or "-"])
        drill.close()
    rows.append(service_kill(domain + 1, report))
    return rows


def service_kill(domain: int, report) -> list:
    """A request pending when its server is SIGKILLed: the client's answer, and when."""
    from gbc_objects import make_object
    from gbc_tools.client import GraspClient
    from gbc_tools.fault_drill import kill_server_mid_request

    with running_suite(domain, ["plan_grasp_service"], report) as (suite, node):
        mug = make_object("mug", 3, 7613).mesh
        client = GraspClient(node)
        client.wait(120.0)
        client.call(_request(mug, "warm", fingers=4), 120.0)
        report.progress("faults: SIGKILL the service mid-request")
        pending = _request(mug, "pending", hand_name="barrett_bh282", validate=True, time_budget=20.0)
        pending.validation_budget = 10.0
        got = kill_server_mid_request(node, suite, pending, _request(mug, "after", fingers=4))
    return ["plan_grasp_service (a client waiting)", 1, 1, 0, 0, 0, int(got.code == "NODE_DIED"),
            "yes" if got.restarted else "NO", f"next request: {got.next_code}",
            f"{got.code} {got.answered_after:.1f} s after the kill", "-"]
