"""What every GBC stage node shares: parameters from StageParams, one output per input.

A stage node subscribes to one input topic and publishes exactly one message on its output
topic for every input: the result, or the same message type carrying a failure Status
(header and object id copied from the input). Exceptions never escape a callback, so a bad
message is logged and answered while the node keeps running.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.signals import SignalHandlerOptions

from gbc_common.deadline import Deadline
from gbc_common.dedup import RecentKeys, input_key
from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Status
from gbc_common.params import StageParams
from gbc_common.shutdown import STOP, ignore_further_signals, install_stop_handlers
from gbc_interfaces.msg import StageProgress, StageTiming
from gbc_interfaces.msg import Status as StatusMsg
from gbc_ros import convert
from gbc_ros.heartbeat import Heartbeat
from gbc_ros.node_params import NodeParams

# Publishers and outside subscribers: reliable with a deep queue.
PIPELINE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
# Stage inputs keep every sample until the node has taken it: a burst larger than any depth
# is delivered in full (the node then queues it, or answers OVERLOADED past its limit).
INPUT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)
_BIG = 1e300
# A node's first answer waits until its output has a reader, then this long more: a
# publisher created moments ago has not yet matched every reader of its topic (the next
# stage, the watchdog, a client), and an answer published before they match reaches none of
# them, while the node's own ANSWERED tells the watchdog it was delivered (a restarted stage
# lost its first answers so). Bounded by FIRST_ANSWER_WAIT_MAX from the node's start.
DISCOVERY_SETTLE = 0.5  # s
FIRST_ANSWER_WAIT_MAX = 3.0  # s


class DeclaredParams:
    """One ROS parameter per StageParams field (description + range), read and kept current.

    Later `ros2 param set` calls are validated by the same StageParams.validate() and
    rejected with its message when out of range. Fields in `exclude` are not declared
    (they keep their default): a node that sets them itself, per request, must not offer
    a parameter it would ignore.
    """

    def __init__(self, node: Node, params_type: type[StageParams], prefix: str = "",
                 exclude: frozenset[str] = frozenset()) -> None:
        self.prefix = prefix
        self.exclude = exclude
        values: dict[str, Any] = {}
        for row in params_type.describe():
            if row["name"] in exclude:
                continue
            values[row["name"]] = node.declare_parameter(
                prefix + row["name"], row["default"], _descriptor(row)
            ).value
        self.value = params_type(**values).validate()
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, parameters: list) -> SetParametersResult:
        known = {f.name for f in dataclasses.fields(self.value)} - self.exclude
        changes = {p.name[len(self.prefix) :]: p.value for p in parameters if p.name.startswith(self.prefix)}
        changes = {k: v for k, v in changes.items() if k in known}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            self.value = dataclasses.replace(self.value, **changes).validate()
        except (GbcError, TypeError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)


def _descriptor(row: dict[str, Any]) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=row["description"])
    low, high, default = row["low"], row["high"], row["default"]
    if row.get("choices"):
        descriptor.additional_constraints = f"one of {', '.join(row['choices'])}"
    if isinstance(default, bool) or (low is None and high is None):
        return descriptor
    if isinstance(default, int):
        descriptor.integer_range = [
            IntegerRange(
                from_value=int(low if low is not None else -(2**62)),
                to_value=int(high if high is not None else 2**62),
                step=1,
            )
        ]
    elif isinstance(default, float):
        descriptor.floating_point_range = [
            FloatingPointRange(
                from_value=float(low if low is not None else -_BIG),
                to_value=float(high if high is not None else _BIG),
                step=0.0,
            )
        ]
    return descriptor


class StageNode(Node):
    """Base of the stage nodes: subscribe, process, publish exactly one output per input.

    Subclasses implement `process(msg, params, deadline) -> output message` (raise
    GbcError on bad input; check `deadline` between units of work) and
    `failure(msg, status) -> output message`.

    Inputs are taken off the DDS reader by the executor thread as they arrive (the
    subscription keeps all samples, so a burst is never overwritten) and processed in
    arrival order by a worker thread. An input that finds `node.queue_limit` others
    waiting is answered at once with OVERLOADED; one that repeats a recent successful
    input (same object id, stamp, frame and geometry: a second suite or publisher on the
    domain) is dropped, so duplicates do not multiply down the pipeline. A failure from
    upstream is passed on with its code, stage and message unchanged.

    On gbc/progress the node says what it did (StageProgress: TAKEN, ANSWERED, and ALIVE
    every node.heartbeat_period), under an instance id of its own process, so that the
    watchdog can answer for the inputs a node that died had taken.
    """

    stage = "stage"

    def __init__(
        self,
        name: str,
        params_type: type[StageParams],
        input_type: type,
        input_topic: str,
        output_type: type,
        output_topic: str,
    ) -> None:
        super().__init__(name)
        # Parameters are namespaced by stage (e.g. `grasp.fingers`), the same names the
        # full-grasp service declares, so one YAML `/**` section configures both alike.
        self._declared = DeclaredParams(self, params_type, prefix=f"{self.stage}.")
        self._node_declared = DeclaredParams(self, NodeParams, prefix="node.")
        self._recent = RecentKeys(self.node_params.duplicate_window, self.node_params.duplicate_seconds)
        self._inputs: queue.Queue = queue.Queue()
        self._stopping = threading.Event()
        self.publisher = self.create_publisher(output_type, output_topic, PIPELINE_QOS)
        self.heartbeat = Heartbeat(self, self.stage, lambda: self.node_params.heartbeat_period)
        # `qos_overrides.<topic>.subscription.reliability: best_effort` (and history, depth)
        # in the parameter file lets a sensor's best-effort publisher through;
        # the default stays reliable, which a best-effort publisher does not match.
        self.input_subscriptions: list = []
        self.add_input(input_type, input_topic)
        self.subscription = self.input_subscriptions[0]
        self._worker = threading.Thread(target=self._work, name=f"{self.stage}_worker", daemon=True)
        self._worker.start()
        self.get_logger().info(f"{self.stage}: {input_topic} -> {output_topic}")

    def add_input(self, input_type: type, input_topic: str) -> None:
        """An input topic: every one (a second is another message type for the same job)
        has the same QoS and overrides, queue, worker and answers."""
        self.input_subscriptions.append(self.create_subscription(
            input_type, input_topic, self._on_input, INPUT_QOS,
            qos_overriding_options=QoSOverridingOptions.with_default_policies(),
        ))

    @property
    def params(self) -> StageParams:
        return self._declared.value

    @property
    def node_params(self) -> NodeParams:
        return self._node_declared.value

    def process(self, msg: Any, params: StageParams, deadline: Deadline) -> Any:  # pragma: no cover
        raise NotImplementedError

    def failure(self, msg: Any, status: Status) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def destroy_node(self) -> None:
        self.heartbeat.stop()
        self._stopping.set()
        self._worker.join(timeout=1.0)  # a long computation is abandoned (daemon thread)
        super().destroy_node()

    def _on_input(self, msg: Any) -> None:
        """Executor thread: queue the input, or answer it at once (overload, duplicate)."""
        received = time.perf_counter()
        try:
            if not is_failure(msg) and self._is_duplicate(msg):
                self._progress(StageProgress.DROPPED, msg)
                return
            limit = self.node_params.queue_limit
            if self._inputs.qsize() >= limit:
                error = GbcError(
                    ErrorCode.OVERLOADED,
                    f"{self.stage}: {limit} inputs already waiting (node.queue_limit); input not processed",
                )
                self.get_logger().warning(f"{_object_id(msg)!r}: {error}", throttle_duration_sec=5.0)
                self._publish(msg, Status.failure(error, stage=self.stage), received)
                return
            self._inputs.put((msg, received))
            self._progress(StageProgress.TAKEN, msg)
        except Exception:  # a bug must not take the node down
            self.get_logger().error(f"{self.stage}: receiving failed:\n{traceback.format_exc()}")

    def _is_duplicate(self, msg: Any) -> bool:
        self._recent.capacity = self.node_params.duplicate_window
        self._recent.seconds = self.node_params.duplicate_seconds
        if not self._recent.seen(input_key(msg)):
            return False
        self.get_logger().warning(
            f"{self.stage}: dropped {_object_id(msg)!r}, a repeat of an input already taken "
            "(same id, stamp and geometry): is a second suite or publisher running on this ROS "
            "domain and namespace?",
            throttle_duration_sec=10.0,
        )
        return True

    def _await_readers(self, started: float) -> None:
        """Until the output has a reader and DISCOVERY_SETTLE has passed since, or
        FIRST_ANSWER_WAIT_MAX since `started` (see DISCOVERY_SETTLE)."""
        matched = None
        while not self._stopping.is_set():
            now = time.monotonic()
            if matched is None and self.publisher.get_subscription_count() > 0:
                matched = now
            settled = matched is not None and now - matched >= DISCOVERY_SETTLE
            if settled or now - started >= FIRST_ANSWER_WAIT_MAX:
                return
            time.sleep(0.02)

    def _work(self) -> None:
        """Worker thread: one input at a time, in arrival order, once the output has its
        readers (`_await_readers`)."""
        self._await_readers(time.monotonic())
        while not self._stopping.is_set():
            try:
                msg, received = self._inputs.get(timeout=0.1)
            except queue.Empty:
                continue
            try:
                self._publish(msg, None, received)
            except Exception:  # a bug must not take the node down
                self.get_logger().error(f"{self.stage}: answering failed:\n{traceback.format_exc()}")

    def _publish(self, msg: Any, status: Status | None, received: float) -> None:
        """Answer `msg`: with `status` when given, else with the result of processing it."""
        start = time.perf_counter()
        upstream = upstream_timings(msg)
        if status is not None:
            output = self.failure(msg, status)
        elif is_failure(msg):
            output = self.failure(msg, convert.status_from_msg(msg.status))
        else:
            output = self._processed(msg)
        timings = {**upstream, self.stage: time.perf_counter() - start}
        if start - received > 0.001:
            timings[f"{self.stage}_queue"] = start - received
        output.status.timings = [StageTiming(stage=k, seconds=v) for k, v in timings.items()]
        self.publish_output(output)
        self._progress(StageProgress.ANSWERED, msg)

    def input_object_id(self, msg: Any) -> str:
        """The object id an input travels the pipeline under."""
        return _object_id(msg)

    def _progress(self, event: int, msg: Any) -> None:
        self.heartbeat.event(event, msg.header, self.input_object_id(msg))

    def publish_output(self, output: Any) -> None:
        """Send one answer; a node with a second view of its output publishes it here too."""
        self.publisher.publish(output)

    def _processed(self, msg: Any) -> Any:
        try:
            return self.process(msg, self.params, Deadline(self.node_params.time_limit))
        except GbcError as error:
            if not _object_id(msg).startswith("__probe"):
                self.get_logger().warning(f"{self.stage} failed for {_object_id(msg)!r}: {error}")
            return self.failure(msg, Status.failure(error, stage=self.stage))
        except Exception as error:  # a bug: report it as one, keep running
            self.get_logger().error(
                f"{self.stage} crashed for {_object_id(msg)!r}:\n{traceback.format_exc()}"
            )
            error = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            return self.failure(msg, Status.failure(error, stage=self.stage))


def is_failure(msg: Any) -> bool:
    """True when a message carries a failure status (code OK, the default, is success)."""
    status = getattr(msg, "status", None)
    return status is not None and status.code != StatusMsg.OK


def upstream_timings(msg: Any) -> dict[str, float]:
    """Per-stage timings carried by an input message's status, if any."""
    status = getattr(msg, "status", None)
    if status is None:
        return {}
    return {t.stage: float(t.seconds) for t in status.timings}


def _object_id(msg: Any) -> str:
    return getattr(msg, "object_id", "")


def spin_node(factory: Callable[[], Node], args: list[str] | None = None, threads: int = 1) -> None:
    """The Jazzy main() idiom: init, spin, clean shutdown on Ctrl-C or SIGTERM.

    `threads` > 1 spins a MultiThreadedExecutor (for reentrant callback groups). Signals
    go to gbc_common.shutdown (installed here, or earlier by gbc_tools.nodes), and the
    executor spins in short slices so a stop is seen within 0.1 s, even one that came
    during start-up.
    """
    install_stop_handlers()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = factory()
        executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 else SingleThreadedExecutor()
        executor.add_node(node)
        while not STOP.is_set() and rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.1)
            except (KeyboardInterrupt, ExternalShutdownException):
                raise
            except Exception:  # an exception a callback let out must not end the node
                node.get_logger().error(f"callback raised:\n{traceback.format_exc()}")
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_further_signals()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
