"""`gbc batch`: manifests, a local 2-worker Ray run into the Parquet table, a resume that
does no work twice, a broken file recorded without stopping the batch, a killed worker
losing no object, the same rows as a plain sequential loop."""

from __future__ import annotations

import json
import os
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
SETTINGS = BatchSettings(hands=("none", "franka_hand"), time_budget=1.0)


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
    # The same objects in a plain loop: the same rows (deterministic per object for a seed).
    loop = tmp_path / "loop"
    run_sequential(items, SETTINGS, loop)
    key = ("object_id", "hand", "code", "handle_part")

    def table(path):
        return sorted(tuple(r[k] for k in key) for r in ResultsTable(path).read().to_pylist())

    assert table(loop) == table(out)
    rates = {r["hand"]: r for r in hand_rates(out)}
    assert rates["franka_hand"]["success_rate"] == pytest.approx(4 / 5)
    assert rates["none"]["failures"] == {"INVALID_INPUT": 1}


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


def test_a_killed_worker_loses_no_object(folder, tmp_path):
    out = tmp_path / "killed"
    batch = subprocess.Popen([sys.executable, "-m", "gbc_tools.cli", "batch", str(folder), "--out", str(out),
                              "--hands", "none", "franka_hand", "--workers", "2", "--time-budget", "1"],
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
    assert all(r["success"] for r in rows if r["object_id"] != "broken")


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
