# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
The echo node: the live benchmark's baseline for what rclpy and the middleware allow.

The same executor (SingleThreadedExecutor), input QoS and output type as the monitor, and no
computation: it subscribes to both inputs, publishes one constant SingularityStatus per pose
(header.stamp = the pose's, so latency is measured the same way) and reports its input counts
on /diagnostics like the monitor. `python -m pr_singularity_monitor.bench.echo`.
"""

from __future__ import annotations

import sys
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from pr_msgs.msg import SingularityStatus
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..nodes.monitor import DIAGNOSTICS_TOPIC, PARAMETERS, STATUS_TOPIC
from ..nodes.qos import DIAGNOSTICS_QOS, sensor_qos, STATUS_QOS

POSE_TOPIC = next(p.default for p in PARAMETERS if p.name == 'pose_topic')
JOINT_STATES_TOPIC = next(p.default for p in PARAMETERS if p.name == 'joint_states_topic')
DEFAULT_DEPTH = next(p.default for p in PARAMETERS if p.name == 'sensor_qos_depth')


class EchoNode(Node):
    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__('echo_monitor', **kwargs)
        depth = self.declare_parameter('sensor_qos_depth', DEFAULT_DEPTH).value
        qos = sensor_qos(depth)
        self.poses = self.joint_states = 0
        self.status = SingularityStatus()
        self.status.stop = True
        self.pub = self.create_publisher(SingularityStatus, STATUS_TOPIC, STATUS_QOS)
        self.diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        self.create_subscription(PoseStamped, POSE_TOPIC, self.on_pose, qos)
        self.create_subscription(JointState, JOINT_STATES_TOPIC, self.on_joint_state, qos)
        self.create_timer(0.2, self.publish_counts)

    def on_pose(self, msg: PoseStamped) -> None:
        self.poses += 1
        self.status.header.stamp = msg.header.stamp
        self.pub.publish(self.status)

    def on_joint_state(self, _msg: JointState) -> None:
        self.joint_states += 1

    def publish_counts(self) -> None:
        status = DiagnosticStatus(name='echo_monitor', values=[
            KeyValue(key='poses_received_total', value=str(self.poses)),
            KeyValue(key='joint_states_received_total', value=str(self.joint_states))])
        self.diag.publish(DiagnosticArray(status=[status]))


def main() -> int:
    rclpy.init()
    node = EchoNode()
    try:
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
