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
The echo node: the live benchmark's baseline for what rclpy and the middleware allow.

The same executor (SingleThreadedExecutor), input QoS and output type as the monitor, and no
computation: it subscribes to both inputs, publishes one constant SingularityStatus per pose
(header.stamp = the pose's, so latency is measured the same way) and reports its input counts
on /diagnostics like the monitor. `python -m pr_singularity_monitor.bench.echo`.

With `publish_like_monitor:=true` it also does all the monitor's publishing per pose, with no
rule and no index computed: a constant status of a real pose filled into the message as the
monitor fills it (`fill_status`), and the speed scale on its own topic. That is the monitor with
every rule free: what any core, however fast, could reach under rclpy (docs/performance.md).
"""

from __future__ import annotations

import sys
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from pr_singularity_monitor_msgs.msg import SingularityStatus
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ..kinematics import Robot
from ..monitoring.core import NAN4, SOURCE_MOCAP, Status
from ..monitoring.decision import Level, Reason, reason_text
from ..nodes.monitor import (DIAGNOSTICS_TOPIC, fill_status, PARAMETERS, SPEED_SCALE_TOPIC,
                             STATUS_TOPIC)
from ..nodes.qos import DIAGNOSTICS_QOS, sensor_qos, SPEED_SCALE_QOS, STATUS_QOS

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
        self.like_monitor = self.declare_parameter('publish_like_monitor', False).value
        if self.like_monitor:
            self.sample = sample_status()
            self.speed = Float64()
            self.speed_pub = self.create_publisher(Float64, SPEED_SCALE_TOPIC, SPEED_SCALE_QOS)
        self.diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        self.create_subscription(PoseStamped, POSE_TOPIC, self.on_pose, qos)
        self.create_subscription(JointState, JOINT_STATES_TOPIC, self.on_joint_state, qos)
        self.create_timer(0.2, self.publish_counts)

    def on_pose(self, msg: PoseStamped) -> None:
        self.poses += 1
        if self.like_monitor:
            fill_status(self.status, self.sample, msg.header.stamp, 1)
            self.pub.publish(self.status)
            self.speed.data = self.sample.speed_scale
            self.speed_pub.publish(self.speed)
            return
        self.status.header.stamp = msg.header.stamp
        self.pub.publish(self.status)

    def on_joint_state(self, _msg: JointState) -> None:
        self.joint_states += 1

    def publish_counts(self) -> None:
        status = DiagnosticStatus(name='echo_monitor', values=[
            KeyValue(key='poses_received_total', value=str(self.poses)),
            KeyValue(key='joint_states_received_total', value=str(self.joint_states))])
        self.diag.publish(DiagnosticArray(status=[status]))


def sample_status() -> Status:
    """Return the status of one safe pose of the default robot, as the monitor publishes it."""
    pose = (0.05, 0.7, 0.05, 0.05)
    ind = Robot.default().single.indices(*pose)
    return Status(0.0, SOURCE_MOCAP, pose, ind.q, ind.det_jd, ind.det_jd_raw, ind.omega_deg,
                  ind.dominant_pair, ind.omega_min_deg, ind.linear_gap, 1e-4, pose, ind.det_jd,
                  ind.omega_min_deg, 1e-3, int(Level.OK), False, int(Reason.NONE),
                  int(Reason.NONE), reason_text(Reason.NONE), 1.0, float('inf'), NAN4,
                  ind.w, ind.v)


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
