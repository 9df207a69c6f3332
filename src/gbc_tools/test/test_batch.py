"""`gbc batch`: manifests, a local 2-worker Ray run into the Parquet table, a resume that
does no work twice, a broken file recorded without stopping the batch, a killed worker
losing no object (and an object whose retries run out recorded), the same grasps as a
plain sequential loop, the time and memory limits, joining a running cluster by each
kind of address, the summary command and the service's lookup by id."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gbc_common.errors import GbcError
from gbc_common.meshio import save_mesh
from gbc_objects import make_object
from gbc_tools.batch.manifest import read_items
from gbc_tools.batch.results import ResultsTable
from gbc_tools.batch.runner import run_batch, run_sequential
from gbc_tools.batch.summary import hand_rates
from gbc_tools.batch.task import BatchSettings

pytest.importorskip("ray")
pytestmark = pytest.mark.slow
NAMES = ("mug", "hammer", "pan", "spoon")
# Budgets no search reaches here: each stops on its grasp count, so the grasps are the
# same whatever worker plans them and however loaded the machine is.
SETTINGS = BatchSettings(hands=("none", "franka_hand"), time_budget=30.0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("objects")
    for name in NAMES:
        save_mesh(make_object(name, seed=3, target_vertices=600).mesh, folder / f"{name}.ply")
    (folder / "broken.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 99\n")
    return folder


def test_manifests_name_their_problems(folder, tmp_path):
    csv = tmp_path / "objects.csv"
    csv.write_text(f"path,units,object_id,pose\n{folder}/mug.ply,m,cup,0.1 0 0 0 0 0 1\n"
                   f"{folder}/hammer.ply,,,\n")
    items = read_items(csv)
    assert [(i.object_id, i.units, i.pose) for i in items] == [
        ("cup", "m", (0.1, 0, 0, 0, 0, 0, 1)), ("hammer", "m", None)]
    jsonl = tmp_path / "objects.jsonl"
    jsonl.write_text(json.dumps({"path": str(folder / "pan.ply"), "units": "mm"}) + "\n")
    assert read_items(jsonl)[0].units == "mm"
    bad = {"missing.csv": "path\nnowhere.ply\n", "pose.csv": f"path,pose\n{folder}/mug.ply,1 2 3\n",
           "twice.csv": f"path,object_id\n{folder}/mug.ply,a\n{folder}/pan.ply,a\n",
           "units.csv": f"path,units\n{folder}/mug.ply,inch\n"}
    words = {"missing.csv": "mesh file not found", "pose.csv": "pose needs 7 numbers",
             "twice.csv": "object id 'a' is given twice", "units.csv": "units 'inch'"}
    for name, text in bad.items():
        (tmp_path / name).write_text(text)
        with pytest.raises(GbcError, match=words[name]):
            read_items(tmp_path / name)


def test_two_workers_fill_the_table_and_a_resume_does_nothing_twice(folder, tmp_path):
    items = read_items(folder)
    out = tmp_path / "batch"
    done = run_batch(items, SETTINGS, out, workers=2)
    assert (done.objects, done.planned, done.skipped) == (5, 5, 0)
    rows = ResultsTable(out).read().to_pylist()
    assert sorted((r["object_id"], r["hand"]) for r in rows) == sorted(
        (o, h) for o in (*NAMES, "broken") for h in SETTINGS.hands)
    for row in rows:
        if row["object_id"] == "broken":  # recorded with its error; the batch went on
            assert not row["success"] and row["code"] == "INVALID_INPUT" and "broken.ply" in row["message"]
        else:
            assert row["success"], row["message"]
            assert row["grasps"] and row["grasps"][0]["hand_name"] == row["hand"] and row["grasp_list_cdr"]
    parts = sorted((out / "results").glob("part-*.parquet"))
    again = run_batch(items, SETTINGS, out, workers=2)
    assert (again.planned, again.skipped) == (0, 5)
    assert sorted((out / "results").glob("part-*.parquet")) == parts
    # The same objects in a plain loop: the same grasps (deterministic per object for a seed).
    loop = tmp_path / "loop"
    run_sequential(items, SETTINGS, loop)
    key = ("object_id", "hand", "code", "handle_part", "content_hash", "mesh_digest", "best_quality")

    def table(path):
        return sorted((tuple(r[k] for k in key), json.dumps(r["grasps"], sort_keys=True))
                      for r in ResultsTable(path).read().to_pylist())

    assert table(loop) == table(out)
    rates = {r["hand"]: r for r in hand_rates(out)}
    assert rates["franka_hand"]["success_rate"] == pytest.approx(4 / 5)
    assert rates["none"]["failures"] == {"INVALID_INPUT": 1}
    # `gbc batch summary` prints those rates and draws them.
    printed = subprocess.run([sys.executable, "-m", "gbc_tools.cli", "batch", "summary", str(out)],
                             capture_output=True, text=True, timeout=120)
    assert printed.returncode == 0, printed.stderr
    assert "franka_hand: 5 objects, grasp 80.0 %" in printed.stdout
    assert "none: 5 objects, grasp 80.0 %" in printed.stdout and "INVALID_INPUT 1" in printed.stdout
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _plan_tasks() -> list[int]:
    """Ray worker processes running an object's task now."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if b"plan_object" in (entry / "cmdline").read_bytes():
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


def _batch_killing_one_task(folder: Path, out: Path, *options: str) -> list[dict]:
    """`gbc batch` in its own process, SIGKILLing the first worker seen running an
    object's task; the table's rows once it is done."""
    # SETTINGS' budget, which no search reaches: a retried task's fresh worker starts with
    # its libraries and hands to load.
    batch = subprocess.Popen([sys.executable, "-m", "gbc_tools.cli", "batch", str(folder), "--out", str(out),
                              "--hands", "none", "franka_hand", "--time-budget", str(SETTINGS.time_budget),
                              *options],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and time.monotonic() < deadline and batch.poll() is None:
        running = _plan_tasks()
        if running:
            killed = running[0]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    _, stderr = batch.communicate(timeout=300)
    assert killed is not None, "no task was seen running"
    assert batch.returncode == 0, stderr
    rows = ResultsTable(out).read().to_pylist()
    pairs = [(r["object_id"], r["hand"]) for r in rows]
    assert sorted(pairs) == sorted((o, h) for o in (*NAMES, "broken") for h in ("none", "franka_hand"))
    return rows


def test_a_killed_worker_loses_no_object(folder, tmp_path):
    rows = _batch_killing_one_task(folder, tmp_path / "killed", "--workers", "2")
    failed = [(r["object_id"], r["hand"], r["code"], r["message"]) for r in rows
              if r["object_id"] != "broken" and not r["success"]]
    assert not failed


def test_an_object_whose_retries_run_out_is_recorded_and_the_batch_goes_on(folder, tmp_path):
    rows = _batch_killing_one_task(folder, tmp_path / "no_retries", "--workers", "1", "--retries", "0")
    lost = [r for r in rows if r["code"] == "INTERNAL_ERROR"]
    assert len(lost) == 2 and len({r["object_id"] for r in lost}) == 1  # both hands of one object
    assert "task failed after 0 retries" in lost[0]["message"]
    assert all(r["success"] for r in rows if r["object_id"] not in ("broken", lost[0]["object_id"]))


def test_a_task_past_its_time_limit_is_recorded_timeout(folder, tmp_path):
    items = [i for i in read_items(folder) if i.object_id in ("mug", "hammer")]
    timed = tmp_path / "timed"
    run_batch(items, BatchSettings(hands=("none",), time_budget=1.0), timed, workers=1, task_time_limit=0.01)
    rows = ResultsTable(timed).read().to_pylist()
    assert sorted(r["object_id"] for r in rows) == ["hammer", "mug"]
    assert all(r["code"] == "TIMEOUT" and "time limit of 0.01 s" in r["message"] for r in rows)


def test_the_memory_cap_refuses_what_passes_it_and_is_lifted_after():
    from gbc_tools.batch.memory_cap import memory_cap, out_of_memory

    with memory_cap(50):
        kept = bytearray(10 * 2**20)  # within the cap
        with pytest.raises(MemoryError) as refused:
            bytearray(200 * 2**20)
    assert out_of_memory(refused.value) and len(kept) == 10 * 2**20
    assert resource.getrlimit(resource.RLIMIT_AS)[0] == resource.RLIM_INFINITY
    assert len(bytearray(200 * 2**20)) == 200 * 2**20


def test_an_object_over_the_task_memory_limit_is_recorded_and_the_next_planned(folder, tmp_path,
                                                                                 monkeypatch):
    from gbc_tools.batch import task

    items = [i for i in read_items(folder) if i.object_id in ("mug", "hammer")]
    handled = task._handled

    def greedy(mesh, settings):  # the hammer's pipeline needs 200 MiB
        if mesh.object_id == "hammer":
            return bytearray(200 * 2**20)
        return handled(mesh, settings)

    monkeypatch.setattr(task, "_handled", greedy)
    out = tmp_path / "capped"
    run_sequential(items, BatchSettings(hands=("none", "franka_hand"), time_budget=30.0), out,
                   task_memory_mib=100)
    rows = {(r["object_id"], r["hand"]): r for r in ResultsTable(out).read().to_pylist()}
    for hand in ("none", "franka_hand"):
        assert rows["hammer", hand]["code"] == "INVALID_INPUT"
        assert "task memory limit of 100 MiB" in rows["hammer", hand]["message"]
        assert rows["mug", hand]["success"], rows["mug", hand]["message"]
    assert resource.getrlimit(resource.RLIMIT_AS)[0] == resource.RLIM_INFINITY


@pytest.fixture()
def cluster():
    """A Ray cluster started with `ray start --head`, as on a real head node: its GCS and
    Ray Client addresses."""
    gcs, client = _free_port(), _free_port()
    head = subprocess.Popen(["ray", "start", "--head", "--block", f"--port={gcs}",
                             f"--ray-client-server-port={client}", "--num-cpus=1",
                             "--include-dashboard=false", "--disable-usage-stats"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                            env={**os.environ, "GRPC_ENABLE_FORK_SUPPORT": "0"})  # as scripts/env.sh
    try:
        deadline = time.monotonic() + 90
        while not _listening(client) and time.monotonic() < deadline:
            assert head.poll() is None, "ray start --head exited"
            time.sleep(0.5)
        assert _listening(client), "the head's Ray Client server never listened"
        yield f"127.0.0.1:{gcs}", f"ray://127.0.0.1:{client}"
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        try:
            head.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _listening(port: int) -> bool:
    import socket

    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        return True
    except OSError:
        return False


def test_a_batch_joins_a_running_cluster_by_its_address(folder, tmp_path, cluster):
    items = [i for i in read_items(folder) if i.object_id in ("mug", "broken")]
    hands = BatchSettings(hands=("none",), time_budget=1.0)
    for index, address in enumerate(cluster):
        out = tmp_path / f"joined_{index}"
        done = run_batch(items, hands, out, address=address)
        assert done.planned == 2, address
        codes = {r["object_id"]: r["code"] for r in ResultsTable(out).read().to_pylist()}
        assert codes == {"mug": "OK", "broken": "INVALID_INPUT"}, address


def test_an_address_where_no_cluster_answers_is_refused_naming_it(folder, tmp_path):
    port = _free_port()
    for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
        batch = subprocess.run([sys.executable, "-m", "gbc_tools.cli", "batch", str(folder), "--out",
                                str(tmp_path / "nowhere"), "--address", address],
                               capture_output=True, text=True, timeout=180)
        assert batch.returncode == 2, batch.stderr
        assert f"--address {address}" in batch.stderr and "Traceback" not in batch.stderr


def test_the_service_lookup_matches_ids_only_when_asked(folder, tmp_path):
    pytest.importorskip("rclpy")
    from gbc_tools.batch.lookup import BatchLookup

    out = tmp_path / "lookup"
    items = [i for i in read_items(folder) if i.object_id == "hammer"]
    run_sequential(items, BatchSettings(hands=("franka_hand",), time_budget=30.0), out)
    row = ResultsTable(out).read().to_pylist()[0]
    assert row["success"], row["message"]
    by_geometry = BatchLookup(out).find(row["mesh_digest"], "anything", "franka_hand")
    assert [g.id for g in by_geometry.grasps] == [g["id"] for g in row["grasps"]]
    assert BatchLookup(out).find("another mesh", "hammer", "franka_hand") is None
    by_id = BatchLookup(out, match_ids=True).find("another mesh", "hammer", "franka_hand")
    assert [g.grasp_quality for g in by_id.grasps] == [g["grasp_quality"] for g in row["grasps"]]
    assert BatchLookup(out, match_ids=True).find("another mesh", "hammer", "none") is None


def test_ctrl_c_leaves_a_consistent_table_that_the_next_run_completes(folder, tmp_path):
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "gbc_tools.cli", "batch", str(folder), "--out", str(out),
               "--hands", "none", "--workers", "1"]
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    seen = ""
    while batch.poll() is None and time.monotonic() < deadline and " 1/5 objects" not in seen:
        seen += batch.stderr.read(1)  # the progress bar: one object done
    batch.send_signal(signal.SIGINT)
    _, rest = batch.communicate(timeout=120)
    assert batch.returncode == 130, seen + rest
    assert "Traceback" not in rest
    first = ResultsTable(out).read().to_pylist()
    assert 1 <= len(first) < 5 and len({r["object_id"] for r in first}) == len(first)
    finished = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    rows = ResultsTable(out).read().to_pylist()
    assert sorted(r["object_id"] for r in rows) == sorted((*NAMES, "broken"))


def test_an_added_hand_plans_only_that_hand_and_shared_content_keeps_both_ids(folder, tmp_path):
    csv = tmp_path / "skus.csv"
    csv.write_text(f"path,object_id\n{folder}/mug.ply,sku_a\n{folder}/mug.ply,sku_b\n")
    items = read_items(csv)
    out = tmp_path / "skus"
    first = run_sequential(items, BatchSettings(hands=("none",), time_budget=1.0), out)
    assert first.planned == 2  # the same bytes under two ids: two objects
    more = run_sequential(items, BatchSettings(hands=("none", "franka_hand"), time_budget=1.0), out)
    assert more.planned == 2
    rows = ResultsTable(out).read().to_pylist()
    assert sorted((r["object_id"], r["hand"]) for r in rows) == [
        ("sku_a", "franka_hand"), ("sku_a", "none"), ("sku_b", "franka_hand"), ("sku_b", "none")]


def test_the_row_key_is_the_hash_of_the_bytes_planned(tmp_path):
    """A file rewritten after the resume check hashed it is recorded under what the worker got."""
    from gbc_tools.batch.runner import _work, pending_items

    path = save_mesh(make_object("mug", 0, 300).mesh, tmp_path / "mug.ply")
    items = read_items(tmp_path)
    (item, content, _), = pending_items(items, BatchSettings(), ResultsTable(tmp_path / "out"))
    save_mesh(make_object("mug", 1, 300).mesh, path)
    work = _work(item)
    assert work.content_hash == item.content_hash() != content
    assert work.content_hash == item.content_hash(path.read_bytes())


def test_object_json_files_stay_under_the_results_folder(tmp_path):
    from gbc_common.model import Status
    from gbc_tools.batch.manifest import BatchItem
    from gbc_tools.batch.task import failure_row

    settings = BatchSettings(hands=("none",))
    table = ResultsTable(tmp_path / "out")
    ids = ("../../escaped", "shelf/sku 7", "..")
    for object_id in ids:
        item = BatchItem(path=tmp_path / "x.ply", object_id=object_id)
        table.append([failure_row(item, "hash", settings, "none", Status(message=object_id))])
    assert table.write_object_json() == 3
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.json"))
    assert written == sorted(Path("out/objects") / name / "none.json"
                             for name in (".._.._escaped", "shelf_sku_7", "_.."))
    stored = {json.loads(p.read_text())["object_id"] for p in tmp_path.rglob("*.json")}
    assert stored == set(ids)
