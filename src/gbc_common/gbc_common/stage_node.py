"""What every GBC stage node shares: parameters from StageParams, one output per input.

A stage node subscribes to one input topic and publishes exactly one message on its output
topic for every input: the result, or the same message type carrying a failure Status
(header and object id copied from the input). Exceptions never escape a callback, so a bad
message is logged and answered while the node keeps running.
"""

from __future__ import annotations

import dataclasses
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
from rclpy.signals import SignalHandlerOptions

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.model import Status
from gbc_common.params import StageParams
from gbc_common.shutdown import STOP, ignore_further_signals, install_stop_handlers
from gbc_interfaces.msg import StageTiming
from gbc_interfaces.msg import Status as StatusMsg

# Reliable with a deep queue: a burst of objects must not drop any (one output per input).
PIPELINE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
_BIG = 1e300


class DeclaredParams:
    """One ROS parameter per StageParams field (description + range), read and kept current.

    Later `ros2 param set` calls are validated by the same StageParams.validate() and
    rejected with its message when out of range.
    """

    def __init__(self, node: Node, params_type: type[StageParams], prefix: str = "") -> None:
        self.prefix = prefix
        values: dict[str, Any] = {}
        for row in params_type.describe():
            values[row["name"]] = node.declare_parameter(
                prefix + row["name"], row["default"], _descriptor(row)
            ).value
        self.value = params_type(**values).validate()
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, parameters: list) -> SetParametersResult:
        known = {f.name for f in dataclasses.fields(self.value)}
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

    Subclasses implement `process(msg, params) -> output message` (raise GbcError on bad
    input) and `failure(msg, status) -> output message`.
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
        self.publisher = self.create_publisher(output_type, output_topic, PIPELINE_QOS)
        self.subscription = self.create_subscription(input_type, input_topic, self._on_input, PIPELINE_QOS)
        self.get_logger().info(f"{self.stage}: {input_topic} -> {output_topic}")

    @property
    def params(self) -> StageParams:
        return self._declared.value

    def process(self, msg: Any, params: StageParams) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def failure(self, msg: Any, status: Status) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def _on_input(self, msg: Any) -> None:
        start = time.perf_counter()
        upstream = upstream_timings(msg)
        try:
            if is_failure(msg):
                # Pass an upstream failure along, so the final topic still gets one output.
                raise GbcError(ErrorCode.UPSTREAM_FAILURE, f"upstream failure: {msg.status.message}")
            output = self.process(msg, self.params)
        except GbcError as error:
            output = self.failure(msg, Status.failure(error))
            if error.code is not ErrorCode.UPSTREAM_FAILURE and not _object_id(msg).startswith("__probe"):
                self.get_logger().warning(f"{self.stage} failed for {_object_id(msg)!r}: {error}")
        except Exception as error:  # a bug must not take the node down
            self.get_logger().error(
                f"{self.stage} crashed for {_object_id(msg)!r}:\n{traceback.format_exc()}"
            )
            error = GbcError(ErrorCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            output = self.failure(msg, Status.failure(error))
        timings = {**upstream, self.stage: time.perf_counter() - start}
        output.status.timings = [StageTiming(stage=k, seconds=v) for k, v in timings.items()]
        self.publisher.publish(output)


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
    go to gbc_common.shutdown (installed here, or earlier by gbc_bringup.nodes), and the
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
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_further_signals()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
