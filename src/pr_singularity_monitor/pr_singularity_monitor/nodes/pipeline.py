# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Replay a bag through the monitor node in one process and record what comes out.

Real nodes with their own Context, the same graph a user builds with `ros2 run ... replay` and
`ros2 run ... monitor`; the replay runs in its own thread (a sleep loop), the monitor and a
collector node on one executor. Used by `demo`, the tests and the fault-injection benchmark.
"""

from __future__ import annotations

import os
import pathlib
import tempfile
import threading
import time
import typing

from pr_singularity_monitor_msgs.msg import SingularityStatus
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool

from .monitor import MonitorNode, STATUS_TOPIC, STOP_TOPIC
from .qos import STATUS_QOS, STOP_QOS
from .replay import ReplayNode
from ..bagio import BagMessage


DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'


def default_local_discovery() -> None:
    """
    Keep this process's graph on this computer unless the user chose otherwise.

    The ROS graph is unauthenticated (docs/fail-safety.md): a demo or replay has no business
    being reachable from, or reaching, other hosts on the network.
    """
    os.environ.setdefault(DISCOVERY_RANGE, 'LOCALHOST')


class PipelineRun(typing.NamedTuple):
    statuses: list[SingularityStatus]
    status_rx: list[float]                 # monotonic receipt time of each status
    stops: list[tuple[float, bool]]        # (monotonic receipt time, value) of /singularity/stop
    sent: list[tuple[float, BagMessage]]   # (monotonic send time, message) from the replay


def replay_through_monitor(bag: str | pathlib.Path, *, rate: float = 1.0,
                           monitor_params: dict[str, typing.Any] | None = None,
                           topics: typing.Sequence[str] = (), faults: str = '',
                           duration_s: float = 0.0, timeout_s: float = 120.0,
                           extra_nodes: typing.Callable[[Context], typing.Sequence[Node]]
                           | None = None,
                           drain_s: float = 0.5,
                           on_end: typing.Callable[[], None] | None = None) -> PipelineRun:
    """
    Everything the monitor published while the bag (or its topics) played.

    The monitor subscribes with reliable, 1000-deep input QoS here (unless monitor_params say
    otherwise): a replay is judged sample by sample, so none may be dropped on the way, even
    when this process stalls for a while. The replay re-stamps the recording to the present
    (restamp) so that the monitor's sample-age check applies as it does live; the monitor's
    latch state goes to a state file of this run only (state_file), never the user's.
    extra_nodes(context) adds nodes to the same executor (e.g. the incident recorder); after
    the bag, the graph spins drain_s more, and on until the monitor has taken every input
    message sent and the collector holds every status it published (a busy machine leaves a
    backlog; within timeout_s in all), then on_end() runs before the nodes are destroyed.
    """
    default_local_discovery()                # before init: the middleware reads it there
    context = Context()
    rclpy.init(context=context)
    nodes: list[Node] = []
    state_dir = tempfile.TemporaryDirectory(prefix='pr-monitor-replay-')
    try:
        settings = {'sensor_qos_reliable': True, 'sensor_qos_depth': 1000,
                    'state_file': str(pathlib.Path(state_dir.name) / 'state.json'),
                    **(monitor_params or {})}
        params = [Parameter(k, value=v) for k, v in settings.items()]
        monitor = MonitorNode(context=context, parameter_overrides=params)
        nodes.append(monitor)
        published = [0]                        # statuses the monitor published (the drain)
        publish_status = monitor.status_pub.publish

        def count_status(msg: SingularityStatus) -> None:
            published[0] += 1
            publish_status(msg)
        monitor.status_pub.publish = count_status
        collector = Node('status_collector', context=context)
        nodes.append(collector)
        run = PipelineRun([], [], [], [])

        def on_status(msg: SingularityStatus) -> None:
            run.statuses.append(msg)
            run.status_rx.append(time.monotonic())

        collector.create_subscription(SingularityStatus, STATUS_TOPIC, on_status, STATUS_QOS)
        collector.create_subscription(Bool, STOP_TOPIC,
                                      lambda m: run.stops.append((time.monotonic(), m.data)),
                                      STOP_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(monitor)
        executor.add_node(collector)
        for node in (extra_nodes(context) if extra_nodes is not None else ()):
            nodes.append(node)
            executor.add_node(node)
        matched = time.monotonic() + 5.0
        while monitor.status_pub.get_subscription_count() == 0 and time.monotonic() < matched:
            executor.spin_once(timeout_sec=0.01)
        replay = ReplayNode(context=context, parameter_overrides=[
            Parameter('bag', value=str(bag)), Parameter('rate', value=float(rate)),
            Parameter('wait_for_subscribers_s', value=5.0),
            Parameter('topics', value=','.join(topics)), Parameter('faults', value=faults),
            Parameter('duration_s', value=float(duration_s)), Parameter('restamp', value=True)])
        nodes.append(replay)
        replay.on_sent = lambda msg: run.sent.append((time.monotonic(), msg))
        stop = threading.Event()
        player = threading.Thread(target=replay.play, args=(stop,), daemon=True)
        player.start()
        deadline = time.monotonic() + timeout_s
        while player.is_alive() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        stop.set()
        player.join()
        inputs = {sub.topic_name for sub in (monitor.pose_sub, monitor.joint_sub) if sub}

        def judged() -> bool:
            sent = sum(1 for _, m in run.sent if m.topic in inputs)
            return (monitor.core.pose.received + monitor.core.joints.received >= sent
                    and len(run.statuses) >= published[0])
        drain = time.monotonic() + drain_s
        deadline = max(deadline, drain)
        while (time.monotonic() < drain or not judged()) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        if on_end is not None:
            on_end()
        executor.shutdown()
        if not replay.done:
            raise TimeoutError(f'replay of {bag} did not finish within {timeout_s} s')
        return run
    finally:
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
        state_dir.cleanup()
