"""ros2 bags of the pipeline's topics without ros2cli: record, play, and the regression check.

Bags are rosbag2 directories in MCAP (the Jazzy default), written and read with the
pure-Python `rosbags` library; the bytes are the CDR that rclpy (de)serialises, and the
gbc_interfaces definitions are embedded, so `ros2 bag info/play` reads them on a real
install. Each channel records its type hash (RIHS01, as rosidl generates it) and the QoS
profiles its publishers offered, so `ros2 bag play` offers the same.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from gbc_common.errors import ErrorCode, GbcError

INPUT_TOPICS = {"gbc/mesh": "gbc_interfaces/msg/ObjectMesh", "gbc/cloud": "sensor_msgs/msg/PointCloud2"}
OUTPUT_TOPICS = {
    "gbc/segmented": "gbc_interfaces/msg/SegmentedObject",
    "gbc/fitted": "gbc_interfaces/msg/SegmentedObject",
    "gbc/handled": "gbc_interfaces/msg/SegmentedObject",
    "gbc/grasp": "gbc_interfaces/msg/Grasp",
    "gbc/grasps": "gbc_interfaces/msg/GraspList",
}
PIPELINE_TOPICS = {**INPUT_TOPICS, **OUTPUT_TOPICS}


def message_class(msgtype: str) -> type:
    """'pkg/msg/Name' -> the rclpy message class."""
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def input_publishers(node: Any) -> dict[str, Any]:
    """A publisher per pipeline input topic, for playing bags into the pipeline."""
    from gbc_ros.stage_node import PIPELINE_QOS

    return {
        topic: node.create_publisher(message_class(msgtype), topic, PIPELINE_QOS)
        for topic, msgtype in INPUT_TOPICS.items()
    }


def typestore():
    """Jazzy's standard types plus gbc_interfaces, parsed from the installed .msg files."""
    from ament_index_python.packages import get_package_share_directory

    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = Path(get_package_share_directory("gbc_interfaces")) / "msg"
    types: dict[str, Any] = {}
    for path in sorted(msg_dir.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"gbc_interfaces/msg/{path.stem}"))
    store.register(types)
    return store


def _duration(value: Any) -> QosTime:
    nanoseconds = int(getattr(value, "nanoseconds", 0))
    return QosTime(nanoseconds // 10**9, nanoseconds % 10**9)


def bag_qos(profile: Any) -> Qos:
    """An rclpy QoSProfile as rosbag2 metadata writes it."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_duration(profile.deadline),
        lifespan=_duration(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_duration(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def offered_qos(node: Any, topic: str) -> list[Qos]:
    """The distinct QoS profiles the publishers of `topic` offer now, as the graph reports
    them (as `ros2 bag record` stores them: discovery carries no history or depth)."""
    profiles = [bag_qos(info.qos_profile) for info in node.get_publishers_info_by_topic(_ros_topic(topic))]
    return list(dict.fromkeys(profiles))


def recording_qos(node: Any, topic: str) -> Any:
    """The subscription QoS that records `topic` from the publishers there now, as
    `ros2 bag record` chooses it: reliable (GBC's pipeline QoS) unless every publisher
    offers best effort (a sensor), which a reliable subscription would not match."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from gbc_ros.stage_node import PIPELINE_QOS

    infos = node.get_publishers_info_by_topic(_ros_topic(topic))
    if infos and all(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
        return QoSProfile(depth=PIPELINE_QOS.depth, reliability=ReliabilityPolicy.BEST_EFFORT)
    return PIPELINE_QOS


def pipeline_qos() -> list[Qos]:
    """What every GBC publisher offers (gbc_ros.stage_node.PIPELINE_QOS)."""
    from gbc_ros.stage_node import PIPELINE_QOS

    return [bag_qos(PIPELINE_QOS)]


def _ros_topic(topic: str) -> str:
    return topic if topic.startswith("/") else f"/{topic}"


class BagWriter:
    """Write (topic, CDR bytes, time) triples into a new MCAP rosbag2 directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise GbcError(ErrorCode.INVALID_PARAMETER, f"bag {self.path} exists; choose a new path")
        self._store = typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._connections: dict[str, Any] = {}

    def __enter__(self) -> BagWriter:
        self._writer.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self._writer.close()

    def write(self, topic: str, msgtype: str, data: bytes, stamp_ns: int, qos: list[Qos] | None = None
              ) -> None:
        """Append a message; a topic's first message opens its channel with `qos` (the
        profiles its publishers offered; None: GBC's pipeline QoS)."""
        topic = _ros_topic(topic)
        if topic not in self._connections:
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=self._store,
                offered_qos_profiles=pipeline_qos() if qos is None else qos)
        self._writer.write(self._connections[topic], stamp_ns, data)


@dataclass
class BagMessage:
    topic: str  # without the leading slash, as the nodes name them
    msgtype: str
    stamp_ns: int
    data: bytes

    def decode(self) -> Any:
        from rclpy.serialization import deserialize_message

        return deserialize_message(self.data, message_class(self.msgtype))


def read_bag(path: str | Path, topics: set[str] | None = None) -> Iterator[BagMessage]:
    """Messages of a bag in time order (optionally only `topics`)."""
    path = Path(path)
    check_bag(path)
    try:
        with Reader(path) as reader:
            wanted = [c for c in reader.connections if topics is None or c.topic.lstrip("/") in topics]
            for connection, stamp, data in reader.messages(connections=wanted):
                yield BagMessage(connection.topic.lstrip("/"), connection.msgtype, stamp, bytes(data))
    except (ReaderError, OSError) as error:  # a file of the bag cut short or corrupt
        raise GbcError(ErrorCode.INVALID_INPUT, f"cannot read bag {path}: {error}") from None


def check_bag(path: str | Path) -> None:
    """Raise GbcError INVALID_INPUT naming `path` unless it is a rosbag2 bag that opens."""
    path = Path(path)
    if not path.exists():
        raise GbcError(ErrorCode.INVALID_INPUT, f"bag not found: {path}")
    try:
        with Reader(path):
            pass
    except (ReaderError, OSError) as error:  # no metadata.yaml, an unknown storage, ...
        raise GbcError(ErrorCode.INVALID_INPUT, f"{path} is not a rosbag2 bag: {error}") from None


def play(
    messages: list[BagMessage],
    publish: Callable[[BagMessage], None],
    rate: float | None = 1.0,
    spin: Callable[[float], None] | None = None,
) -> None:
    """Publish `messages` with their original spacing divided by `rate` (None: at once)."""
    if not messages:
        return
    start_wall, start_bag = time.monotonic(), messages[0].stamp_ns
    for message in messages:
        if rate:
            due = start_wall + (message.stamp_ns - start_bag) * 1e-9 / rate
            while (wait := due - time.monotonic()) > 0:
                spin(min(wait, 0.05)) if spin else time.sleep(wait)
        publish(message)
