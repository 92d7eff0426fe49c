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
The ROS side of a reset (issue 19, finding 15): the monitor names the service's clients.

The graph is unauthenticated, so any node on the domain can call /singularity/reset without
the dashboard's token. The monitor logs what can honestly be known of the caller: rclpy passes
a service callback no caller identity, so it names the nodes that hold a client of the
service.
"""

from __future__ import annotations

from pr_singularity_monitor.nodes.monitor import MonitorNode, RESET_SERVICE
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import overrides, spin_until
from std_srvs.srv import Trigger
from test_dashboard_graph import _Lines


def test_a_reset_from_any_node_is_logged_with_the_clients_of_the_service(ros_context,
                                                                         tmp_path) -> None:
    lines: list = []

    class Logged(MonitorNode):
        def get_logger(self):
            return _Lines(super().get_logger(), lines)
    monitor = Logged(context=ros_context, parameter_overrides=overrides(
        {'state_file': str(tmp_path / 'state.json')}))
    rogue = Node('rogue_node', namespace='/lab', context=ros_context)
    client = rogue.create_client(Trigger, '/' + RESET_SERVICE)   # the root monitor's, from /lab
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(monitor)
    executor.add_node(rogue)
    try:
        assert spin_until(executor, client.service_is_ready, 5.0)
        assert spin_until(executor, lambda: monitor.count_clients(RESET_SERVICE) > 0, 5.0)
        future = client.call_async(Trigger.Request())     # no token: the graph has none
        assert spin_until(executor, future.done, 5.0)
        assert future.result().success is False            # refused: no clean inputs yet
        logged = [m for level, m in lines if m.startswith('reset requested')]
        assert len(logged) == 1 and '/lab/rogue_node' in logged[0], logged
        assert 'not identified' in logged[0]               # and it says what it cannot know
        rogue.destroy_client(client)
        assert spin_until(executor, lambda: monitor.count_clients(RESET_SERVICE) == 0, 5.0)
        monitor.on_reset(Trigger.Request(), Trigger.Response())   # a caller already gone
        assert 'caller unknown' in [m for _, m in lines if m.startswith('reset requested')][-1]
    finally:
        executor.shutdown()
        rogue.destroy_node()
        monitor.destroy_node()


def test_the_demo_keeps_its_graph_on_this_computer_by_default(monkeypatch) -> None:
    import os

    from pr_singularity_monitor.nodes import pipeline
    monkeypatch.delenv('ROS_AUTOMATIC_DISCOVERY_RANGE', raising=False)
    pipeline.default_local_discovery()
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET')     # a choice is kept
    pipeline.default_local_discovery()
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
