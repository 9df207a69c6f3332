"""Answers from a batch's results table, for objects planned ahead (`gbc batch`).

A request whose mesh is one the batch planned (the same geometry as a message carries
it: `gbc_ros.convert.mesh_digest`), or optionally whose object id is, for the same hand,
is answered with the ranked grasps stored for it, before any planning. Only requests
without an object pose qualify (the stored grasps are in the mesh's own frame, which is
then the request's), only requests that leave fingers, mu, budgets and validation to the
server, and only rows with a grasp (the newest one, where the table holds several). The
settings of the answer (seed, budgets, simulation) are the batch's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gbc_common.params import StageParams, param
from gbc_tools.batch.results import ResultsTable


@dataclass(frozen=True)
class BatchLookupParams(StageParams):
    """The service's `batch.*` parameters."""

    results: str = param(
        "", "a `gbc batch` results folder: a request for an object planned there (same mesh, "
        "same hand, no object pose, no settings of its own) is answered with its newest stored "
        "grasps; '' plans every request",
    )
    match_ids: bool = param(
        False, "also answer from the table by the request's object id (for ids that name one "
        "product, such as a SKU), not only by the mesh's geometry",
    )


class BatchLookup:
    def __init__(self, directory: str | Path, match_ids: bool = False) -> None:
        self.directory = Path(directory)
        table = ResultsTable(directory).read()
        rows = table.select(["mesh_digest", "object_id", "hand", "success", "grasp_list_cdr"]).to_pylist()
        found = [r for r in rows if r["success"] and r["grasp_list_cdr"]]
        self.by_digest = {(r["mesh_digest"], r["hand"]): r["grasp_list_cdr"]
                          for r in found if r["mesh_digest"]}
        self.by_id = {(r["object_id"], r["hand"]): r["grasp_list_cdr"] for r in found} if match_ids else {}

    def __len__(self) -> int:
        return len(self.by_digest)

    def find(self, digest: str, object_id: str, hand: str) -> Any | None:
        """The stored gbc_interfaces/GraspList for this mesh (or id) and hand, or None."""
        from rclpy.serialization import deserialize_message

        from gbc_interfaces.msg import GraspList

        data = self.by_digest.get((digest, hand)) or self.by_id.get((object_id, hand))
        return None if data is None else deserialize_message(data, GraspList)
