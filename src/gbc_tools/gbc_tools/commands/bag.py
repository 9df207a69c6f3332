"""`gbc bag record|play|rebase|check`: ros2 bags of the pipeline without ros2cli.

- record OUT: write the pipeline's topics (or --topics) into a new MCAP rosbag2 directory
- play BAG: publish the bag's input topics (gbc/mesh, gbc/cloud) into the running
  pipeline, with their original timing (--rate 1, default) or as fast as possible (--fast)
- check BAG: play the inputs through the running pipeline, compare with the recorded outputs
- rebase BAG: re-record the expected outputs on purpose (after an intended change)
`check` and `rebase` start the suite themselves unless --running is given.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path


def register(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("bag", help="record, play, check or rebase pipeline bags (MCAP)")
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    record = actions.add_parser("record", help="record pipeline topics into a new bag")
    record.add_argument("out", type=Path)
    record.add_argument("--topics", nargs="+", help="topics (default: every pipeline topic)")
    record.add_argument("--duration", type=float, default=0.0, help="seconds (default: until Ctrl-C)")
    play = actions.add_parser("play", help="replay a bag's inputs into the pipeline")
    play.add_argument("bag", type=Path)
    play.add_argument("--rate", type=float, default=1.0, help="time scale of the original timing")
    play.add_argument("--fast", action="store_true", help="as fast as possible")
    play.add_argument(
        "--wait-for",
        type=int,
        default=1,
        metavar="N",
        help="start once each played topic has N matched subscribers (default 1)",
    )
    for name, text in (
        ("check", "regression check against the recorded outputs"),
        ("rebase", "re-record outputs"),
    ):
        action = actions.add_parser(name, help=text)
        action.add_argument("bag", type=Path)
        action.add_argument("--running", action="store_true", help="use an already running suite")
        action.add_argument("--timeout", type=float, default=300.0, help="seconds to wait for all outputs")
    # Ctrl-C must reach the command as KeyboardInterrupt: record closes its bag on it.
    parser.set_defaults(func=run, keyboard_interrupt=True)
    return parser


def check_arguments(args: argparse.Namespace) -> None:
    """Raise GbcError INVALID_INPUT for topics GBC does not record, a bag path to record
    that is taken, or a bag that does not open: before ROS starts."""
    from gbc_common.errors import ErrorCode, GbcError
    from gbc_tools.bag import PIPELINE_TOPICS, check_bag

    if args.action == "record":
        unknown = [t for t in args.topics or () if t.lstrip("/") not in PIPELINE_TOPICS]
        if unknown:
            raise GbcError(ErrorCode.INVALID_INPUT, f"not a pipeline topic: {', '.join(unknown)}; "
                           f"the pipeline topics are {', '.join(PIPELINE_TOPICS)}")
        if args.out.exists():
            raise GbcError(ErrorCode.INVALID_INPUT, f"bag {args.out} exists; choose a new path")
        if not args.out.parent.is_dir():
            raise GbcError(ErrorCode.INVALID_INPUT, f"no folder {args.out.parent} to record {args.out} into")
    else:
        check_bag(args.bag)


def run(args: argparse.Namespace) -> int:
    check_arguments(args)
    import rclpy

    rclpy.init()
    node = rclpy.create_node("gbc_bag")
    try:
        return {"record": record, "play": play, "check": check, "rebase": rebase}[args.action](node, args)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


DISCOVERY = 3.0  # s the recorder waits for the topics' publishers before subscribing


def record(node, args: argparse.Namespace) -> int:
    import rclpy

    from gbc_tools.bag import PIPELINE_TOPICS, BagWriter, message_class, offered_qos, recording_qos
    from gbc_tools.ros_harness import spin_until

    names = [t.lstrip("/") for t in args.topics] if args.topics else PIPELINE_TOPICS
    topics = {t: PIPELINE_TOPICS[t] for t in names}
    count = 0
    with BagWriter(args.out) as writer:

        def store(data: bytes, topic: str, msgtype: str) -> None:
            nonlocal count
            # A channel opens with the profiles its publishers offer (a sensor's best effort).
            writer.write(topic, msgtype, data, time.time_ns(), offered_qos(node, topic))
            count += 1

        # Discovery: which publishers there are (a sensor's best effort sets the QoS below).
        spin_until(node, lambda: all(node.count_publishers(t) > 0 for t in topics), timeout=DISCOVERY)
        for topic, msgtype in topics.items():
            node.create_subscription(
                message_class(msgtype),
                topic,
                lambda d, t=topic, m=msgtype: store(d, t, m),
                recording_qos(node, topic),
                raw=True,
            )
        print(f"[gbc bag] recording {', '.join(topics)} into {args.out}", file=sys.stderr)
        deadline = time.monotonic() + args.duration if args.duration else float("inf")
        try:
            while time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
    print(f"[gbc bag] wrote {count} messages", file=sys.stderr)
    return 0


def play(node, args: argparse.Namespace) -> int:
    import rclpy

    from gbc_tools.bag import input_publishers
    from gbc_tools.bag import play as play_messages
    from gbc_tools.regression import inputs_of
    from gbc_tools.ros_harness import spin_until

    messages = inputs_of(args.bag)
    publishers = input_publishers(node)
    topics = {m.topic for m in messages}

    def matched() -> bool:
        # Every subscriber the graph knows of (pipeline, recorders) is matched: earlier
        # messages would not reach it.
        return all(
            publishers[t].get_subscription_count() >= max(args.wait_for, node.count_subscribers(t))
            for t in topics
        )

    spin_until(node, lambda: False, timeout=1.0)  # discovery
    if not spin_until(node, matched, timeout=30):
        print(f"[gbc bag] fewer than {args.wait_for} subscribers matched; playing anyway", file=sys.stderr)
    play_messages(
        messages,
        lambda m: publishers[m.topic].publish(m.data),
        rate=None if args.fast else args.rate,
        spin=lambda s: rclpy.spin_once(node, timeout_sec=s),
    )
    spin_until(node, lambda: False, timeout=1.0)  # let the last messages leave
    print(f"[gbc bag] played {len(messages)} messages from {args.bag}", file=sys.stderr)
    return 0


def _replay(node, args: argparse.Namespace):
    from gbc_tools.node_table import PIPELINE_NODES
    from gbc_tools.processes import start_process, stop_process
    from gbc_tools.regression import inputs_of, replay

    inputs = inputs_of(args.bag)
    suite = None if args.running else start_process("gbc_tools.suite", ["--nodes", *PIPELINE_NODES])
    try:
        return inputs, replay(node, inputs, timeout=args.timeout)
    finally:
        if suite is not None:
            stop_process(suite)


def check(node, args: argparse.Namespace) -> int:
    from gbc_tools.regression import compare, expected_outputs

    expected = expected_outputs(args.bag)
    _, actual = _replay(node, args)
    problems = compare(expected, actual)
    for problem in problems:
        print(f"REGRESSION {problem}")
    print(f"{len(expected)} objects, {len(problems)} regressions")
    return 1 if problems else 0


def rebase(node, args: argparse.Namespace) -> int:
    from gbc_tools.regression import write_regression_bag

    inputs, actual = _replay(node, args)
    if actual.grasp_count() < len(inputs):
        print(
            f"[gbc bag] only {actual.grasp_count()} of {len(inputs)} answered; bag unchanged", file=sys.stderr
        )
        return 1
    replace_bag(args.bag, lambda path: write_regression_bag(path, inputs, actual))
    print(f"[gbc bag] rebased {args.bag}: {len(inputs)} objects", file=sys.stderr)
    return 0


def replace_bag(bag: Path, write: Callable[[Path], object]) -> None:
    """Replace the bag folder `bag` by the one `write(path)` makes. It is written into a
    fresh hidden folder beside `bag` (the same file system, so the swap is a rename) under
    the same name (rosbag2 names its file after the folder); that folder, and only it, is
    removed afterwards. A failed write leaves `bag` as it was."""
    staging = Path(tempfile.mkdtemp(dir=bag.parent, prefix=".gbc-rebase-"))
    try:
        fresh, previous = staging / bag.name, staging / "previous"
        write(fresh)
        bag.rename(previous)
        try:
            fresh.rename(bag)
        except OSError:
            previous.rename(bag)
            raise
    finally:
        shutil.rmtree(staging)
