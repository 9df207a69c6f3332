"""ROS node of the handle stage: fitted SegmentedObject on `gbc/fitted` -> the same with
per-part handle scores and `handle_part` on `gbc/handled`."""

from __future__ import annotations

from gbc_common.deadline import Deadline
from gbc_common.model import Status
from gbc_handle.classify import choose_handle
from gbc_handle.params import HandleParams
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_ros import convert
from gbc_ros.stage_node import StageNode, spin_node


class HandleNode(StageNode):
    stage = "handle"

    def __init__(self) -> None:
        super().__init__(
            "handle", HandleParams, SegmentedObjectMsg, "gbc/fitted", SegmentedObjectMsg, "gbc/handled"
        )

    def process(
        self, msg: SegmentedObjectMsg, params: HandleParams, deadline: Deadline
    ) -> SegmentedObjectMsg:
        handled = choose_handle(convert.segmented_from_msg(msg), params, deadline)
        return convert.segmented_to_msg(handled, msg.header, Status())

    def failure(self, msg: SegmentedObjectMsg, status: Status) -> SegmentedObjectMsg:
        return convert.segmented_to_msg(None, msg.header, status, object_id=msg.object_id)


def main(args: list[str] | None = None) -> None:
    spin_node(HandleNode, args)
