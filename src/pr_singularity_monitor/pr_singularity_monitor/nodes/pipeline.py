"""Replay a bag through the monitor node in one process and collect every status it publishes.

Real nodes on a real executor with their own Context, the same graph a user builds with
`ros2 run ... replay` and `ros2 run ... monitor`; used by `demo` and the tests.
"""

from __future__ import annotations

import pathlib
import threading
import time
import typing

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from pr_msgs.msg import SingularityStatus

from .monitor import STATUS_TOPIC, MonitorNode
from .qos import STATUS_QOS
from .replay import ReplayNode


def replay_through_monitor(bag: str | pathlib.Path, *, rate: float = 1.0,
                           monitor_params: dict[str, typing.Any] | None = None,
                           topics: typing.Sequence[str] = (),
                           timeout_s: float = 120.0) -> list[SingularityStatus]:
    """Every SingularityStatus the monitor published while the bag (or its topics) played."""
    context = Context()
    rclpy.init(context=context)
    nodes: list[Node] = []
    try:
        params = [Parameter(k, value=v) for k, v in (monitor_params or {}).items()]
        monitor = MonitorNode(context=context, parameter_overrides=params)
        nodes.append(monitor)
        collector = Node("status_collector", context=context)
        nodes.append(collector)
        received: list[SingularityStatus] = []
        collector.create_subscription(SingularityStatus, STATUS_TOPIC, received.append, STATUS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(monitor)
        executor.add_node(collector)
        matched = time.monotonic() + 5.0
        while monitor.status_pub.get_subscription_count() == 0 and time.monotonic() < matched:
            executor.spin_once(timeout_sec=0.01)
        replay = ReplayNode(context=context, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("rate", value=float(rate)),
            Parameter("wait_for_subscribers_s", value=5.0),
            Parameter("topics", value=",".join(topics))])
        nodes.append(replay)
        stop = threading.Event()
        player = threading.Thread(target=replay.play, args=(stop,), daemon=True)
        player.start()
        deadline = time.monotonic() + timeout_s
        while player.is_alive() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        stop.set()
        player.join()
        drain = time.monotonic() + 0.5
        while time.monotonic() < drain:
            executor.spin_once(timeout_sec=0.01)
        executor.shutdown()
        if not replay.done:
            raise TimeoutError(f"replay of {bag} did not finish within {timeout_s} s")
        return received
    finally:
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
