"""The batch's results: a Parquet table (pyarrow), one row per object and hand.

The table is a folder of part files (`DIR/results/part-*.parquet`), each written to a
temporary name and renamed into place, so an interrupted batch leaves whole parts only:
reading the folder always gives a consistent table. A row's key is (object id, content
hash of the input, params key of the settings, hand); a resume skips the keys already
there.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

GRASP = pa.struct([
    ("id", pa.string()),
    ("hand_name", pa.string()),
    ("grasp_quality", pa.float64()),
    ("epsilon", pa.float64()),
    ("position", pa.list_(pa.float64())),  # wrist (or contact centroid), object frame, m
    ("quaternion", pa.list_(pa.float64())),  # x y z w
    ("pre_grasp_joints", pa.list_(pa.float64())),  # the hand's actuated joints, open, rad or m
    ("grasp_joints", pa.list_(pa.float64())),  # and closed on the contacts
    ("held", pa.bool_()),  # simulated: held in every test (null: not simulated)
])
SCHEMA = pa.schema([
    ("object_id", pa.string()),
    ("path", pa.string()),
    ("content_hash", pa.string()),
    ("mesh_digest", pa.string()),  # of the mesh as a message carries it (gbc_ros.convert.mesh_digest)
    ("params_key", pa.string()),
    ("hand", pa.string()),
    ("success", pa.bool_()),
    ("code", pa.string()),  # gbc_interfaces/Status constant name (OK, NO_HANDLE, TIMEOUT, ...)
    ("message", pa.string()),
    ("stage", pa.string()),  # the stage that failed ("" on success)
    ("handle_part", pa.int64()),
    ("part_count", pa.int64()),
    ("grasps", pa.list_(GRASP)),  # ranked, best first
    ("best_quality", pa.float64()),
    ("held", pa.bool_()),  # the best grasp held in simulation (null: not simulated)
    ("grasp_list_cdr", pa.binary()),  # the ranked list as a serialised gbc_interfaces/GraspList
    ("timings_json", pa.string()),  # s per stage
    ("object_seconds", pa.float64()),  # the object's task, all hands
    ("worker_pid", pa.int64()),
    ("worker_peak_mib", pa.float64()),  # peak resident memory of the worker process so far
])
Key = tuple[str, str, str, str]


class ResultsTable:
    def __init__(self, directory: str | Path) -> None:
        self.folder = Path(directory) / "results"
        self._parts = 0

    def read(self) -> pa.Table:
        """Every row written so far (an empty table with the schema when there is none)."""
        parts = sorted(self.folder.glob("part-*.parquet")) if self.folder.is_dir() else []
        if not parts:
            return SCHEMA.empty_table()
        return pa.concat_tables([pq.read_table(p, schema=SCHEMA) for p in parts])

    def keys(self) -> set[Key]:
        table = self.read()
        columns = [table.column(c).to_pylist() for c in ("object_id", "content_hash", "params_key", "hand")]
        return set(zip(*columns, strict=True))

    def append(self, rows: list[dict[str, Any]]) -> None:
        """Write `rows` as one new part, atomically."""
        if not rows:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        self._parts += 1
        name = f"part-{time.time_ns()}-{os.getpid()}-{self._parts:05d}.parquet"
        temporary = self.folder / f".{name}.tmp"
        pq.write_table(pa.Table.from_pylist(rows, schema=SCHEMA), temporary)
        temporary.rename(self.folder / name)

    def write_object_json(self) -> int:
        """`DIR/objects/<object_id>/<hand>.json` per row, the newest row of each (object,
        hand) where the table holds several, the binary message column left out; ids are
        made safe file names (characters other than letters, digits, `.`, `_`, `-` become
        `_`). Returns how many files were written."""
        newest: dict[tuple[str, str], dict[str, Any]] = {}
        for row in self.read().to_pylist():  # parts in write order: later rows win
            row.pop("grasp_list_cdr")
            newest[row["object_id"], row["hand"]] = row
        for (object_id, hand), row in newest.items():
            folder = self.folder.parent / "objects" / _file_name(object_id)
            folder.mkdir(parents=True, exist_ok=True)
            (folder / f"{_file_name(hand)}.json").write_text(json.dumps(row, indent=1) + "\n")
        return len(newest)


def _file_name(text: str) -> str:
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", text)
    return "_" + safe if safe.strip(".") == "" else safe
