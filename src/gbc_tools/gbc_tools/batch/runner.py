"""A batch on Ray: one task per object, the same code on a laptop and on a cluster.

Without an address a local Ray starts with the machine's cores (or `workers`); with one
(`HOST:PORT`, `ray://HOST:PORT` or `auto`) the batch joins that cluster. Each input file
is read once by the driver and put in Ray's object store, so workers need no shared disk.
A task lost with its worker is retried (`retries`); one past `task_time_limit` is
cancelled and recorded TIMEOUT; one that needs more than `task_memory_mib` is stopped by
the kernel (`memory_cap`) and recorded INVALID_INPUT; every other failure is recorded
with its status. Rows reach the table
in whole parts as objects finish, so Ctrl-C leaves a consistent table and a re-run
resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Status
from gbc_tools.batch.manifest import BatchItem
from gbc_tools.batch.results import ResultsTable
from gbc_tools.batch.task import BatchSettings, ObjectInput, failure_row, plan_object

FLUSH_OBJECTS = 16  # objects per part file at most
FLUSH_SECONDS = 10.0  # and at least this often while objects finish
# Tasks are submitted as workers free up, so a task's time limit, counted from its
# submission, is (nearly) its running time.
IN_FLIGHT_PER_CPU = 1
JOIN_TIMEOUT = 10.0  # s to reach a cluster's head before giving up


@dataclass
class BatchRun:
    objects: int  # in the input
    skipped: int  # already in the table with these settings
    planned: int  # run now (rows written for them)
    failed_rows: int  # rows without success among those
    seconds: float

    @property
    def objects_per_second(self) -> float:
        return self.planned / self.seconds if self.seconds > 0 else 0.0


Progress = Callable[[int, int, float], None]  # (done, to do, seconds so far)


def pending_items(items: list[BatchItem], settings: BatchSettings, table: ResultsTable
                  ) -> list[tuple[BatchItem, str, BatchSettings]]:
    """The items that miss a row for some hand: each with its content hash and the
    settings for just those hands (a hand added to a batch plans only that hand)."""
    done = table.keys()
    todo = []
    for item in items:
        try:
            content = item.content_hash()
        except OSError:
            content = ""  # unreadable now: planned, and recorded as such
        missing = tuple(hand for hand in settings.hands
                        if (item.object_id, content, settings.key(hand), hand) not in done)
        if missing:
            todo.append((item, content, dataclasses.replace(settings, hands=missing)))
    return todo


def _work(item: BatchItem) -> ObjectInput | None:
    """The item with the bytes sent to the worker, keyed by the hash of those very bytes
    (a file rewritten since `pending_items` hashed it is recorded as what was planned)."""
    try:
        data = item.path.read_bytes()
    except OSError:
        return None
    return ObjectInput(item, data, item.content_hash(data))


def _failed(item: BatchItem, content: str, missing: BatchSettings, code: ErrorCode, message: str) -> list:
    """The rows of an object that gave no answer (unreadable, lost or past its limit)."""
    status = Status.failure(GbcError(code, message), {}, stage="batch")
    return [failure_row(item, content, missing, hand, status) for hand in missing.hands]


def _unreadable(item: BatchItem, content: str, missing: BatchSettings) -> list:
    return _failed(item, content, missing, ErrorCode.INVALID_INPUT, f"cannot read {item.path}")


def run_sequential(items: list[BatchItem], settings: BatchSettings, out: str,
                   progress: Progress | None = None, task_memory_mib: float | None = None) -> BatchRun:
    """The same batch as a plain loop in this process (the benchmark's baseline)."""
    start = time.perf_counter()
    table = ResultsTable(out)
    todo = pending_items(items, settings, table)
    failed, buffer = 0, []
    for done, (item, content, missing) in enumerate(todo, start=1):
        work = _work(item)
        rows = plan_object(work, missing, task_memory_mib) if work else _unreadable(item, content, missing)
        failed += sum(not row["success"] for row in rows)
        buffer += rows
        if done % FLUSH_OBJECTS == 0:
            table.append(buffer)
            buffer = []
        if progress:
            progress(done, len(todo), time.perf_counter() - start)
    table.append(buffer)
    return BatchRun(len(items), len(items) - len(todo), len(todo), failed, time.perf_counter() - start)


def join_cluster(address: str) -> None:
    """ray.init on an existing cluster: `ray://HOST:PORT` (Ray Client), `HOST:PORT` (its
    GCS) or `auto`; GbcError(INVALID_PARAMETER) naming the address when it cannot be
    joined. A GCS address is probed first, since Ray retries an absent one for minutes."""
    import ray

    if not address.startswith("ray://") and address != "auto":
        host, _, port = address.rpartition(":")
        try:
            socket.create_connection((host or "127.0.0.1", int(port)), timeout=JOIN_TIMEOUT).close()
        except (OSError, ValueError) as error:
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"--address {address}: no Ray cluster answers "
                           f"there ({error}); give HOST:PORT of its head, ray://HOST:PORT or auto") from None
    try:
        ray.init(address=address, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as error:
        raise GbcError(ErrorCode.INVALID_PARAMETER, f"--address {address}: cannot join the Ray cluster: "
                       f"{error}") from None


def run_batch(items: list[BatchItem], settings: BatchSettings, out: str, address: str | None = None,
              workers: int | None = None, retries: int = 3, task_time_limit: float = 600.0,
              task_memory_mib: float | None = None, progress: Progress | None = None) -> BatchRun:
    """Plan every item missing from the table in `out` on Ray; see the module's doc."""
    import ray

    start = time.perf_counter()
    table = ResultsTable(out)
    todo = pending_items(items, settings, table)
    if not todo:  # a complete table: nothing to start Ray for
        return BatchRun(len(items), len(items), 0, 0, time.perf_counter() - start)
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            join_cluster(address)
        else:
            # "local": a Ray of its own, never a cluster another run left running here.
            ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
    options = {"num_cpus": 1, "max_retries": retries}
    if task_memory_mib:
        options["memory"] = int(task_memory_mib * 2**20)  # Ray schedules by this reservation
    remote = ray.remote(plan_object).options(**options)
    limit = max(1, int(ray.cluster_resources().get("CPU", 1)) * IN_FLIGHT_PER_CPU)
    queue = list(todo)
    pending: dict = {}  # ref -> (item, content hash, submitted at)
    buffer: list = []
    done = failed = 0
    flushed_at = time.monotonic()

    def record(rows: list) -> None:
        nonlocal done, failed, flushed_at, buffer
        buffer += rows
        done += 1
        failed += sum(not row["success"] for row in rows)
        full = len(buffer) >= FLUSH_OBJECTS * len(settings.hands)
        if full or time.monotonic() - flushed_at > FLUSH_SECONDS:
            writing, buffer = buffer, []  # taken first: a Ctrl-C now cannot write them twice
            table.append(writing)
            flushed_at = time.monotonic()
        if progress:
            progress(done, len(todo), time.perf_counter() - start)

    try:
        while queue or pending:
            while queue and len(pending) < limit:
                item, content, missing = queue.pop(0)
                work = _work(item)
                if work is None:
                    record(_unreadable(item, content, missing))
                    continue
                submitted = remote.remote(ray.put(work), missing, task_memory_mib)
                pending[submitted] = (item, work.content_hash, missing, time.monotonic())
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            for ref in ready:
                item, content, missing, _ = pending.pop(ref)
                try:
                    rows = ray.get(ref)
                except ray.exceptions.RayError as error:  # lost more often than `retries`
                    rows = _failed(item, content, missing, ErrorCode.INTERNAL_ERROR,
                                f"task failed after {retries} retries: {type(error).__name__}")
                record(rows)
            now = time.monotonic()
            for ref, (item, content, missing, submitted) in list(pending.items()):
                if now - submitted > task_time_limit:
                    ray.cancel(ref, force=True)
                    del pending[ref]
                    record(_failed(item, content, missing, ErrorCode.TIMEOUT,
                                f"task past its time limit of {task_time_limit:g} s, cancelled"))
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        table.append(buffer)  # whole rows only: the table stays consistent on Ctrl-C
        if started_here:
            ray.shutdown()
    return BatchRun(len(items), len(items) - len(todo), len(todo), failed, time.perf_counter() - start)
