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

"""The benchmark's echo node, and the status fill it shares with the monitor."""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
from pr_singularity_monitor.bench.echo import EchoNode, sample_status
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring.core import Status
from pr_singularity_monitor.nodes.monitor import fill_status, SPEED_SCALE_TOPIC, STATUS_TOPIC
from pr_singularity_monitor.nodes.qos import SPEED_SCALE_QOS, STATUS_QOS
from pr_singularity_monitor_msgs.msg import SingularityStatus
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosutil import WAIT_S
from std_msgs.msg import Float64


def test_fill_status_copies_every_published_field() -> None:
    """Each field of a Status with values of its own lands in its message field."""
    s = Status(stamp=1.5, source=2, pose=(0.1, 0.7, 0.2, 0.3), q=(0.71, 0.72, 0.73, 0.74),
               det_jd=0.031, det_jd_raw=0.041, omega_deg=(11.0, 12.0, 13.0, 14.0, 15.0, 16.0),
               dominant_pair=(2, 4), omega_min_deg=11.5, linear_gap=0.051, ik_residual=0.0061,
               encoder_pose=(0.11, 0.71, 0.21, 0.31), encoder_det_jd=0.032,
               encoder_omega_min_deg=12.5, age_s=0.0071, level=1, stop=True, reason=1024,
               latched_reason=2, reason_text='PREDICTED', speed_scale=0.25, time_to_limit_s=0.8,
               escape_q=(0.01, -0.02, 0.03, -0.04))
    out = SingularityStatus()
    stamp = PoseStamped().header.stamp
    stamp.sec, stamp.nanosec = 7, 8
    fill_status(out, s, stamp, -1)
    assert (out.header.stamp.sec, out.header.stamp.nanosec) == (7, 8)
    assert out.source == 2 and out.level == 1 and out.stop is True
    assert (out.reason, out.latched_reason, out.reason_text) == (1024, 2, 'PREDICTED')
    assert out.limits.assembly_mode_sign == -1
    scalars = {'det_jd': 0.031, 'det_jd_raw': 0.041, 'omega_min_deg': 11.5, 'linear_gap': 0.051,
               'ik_residual': 0.0061, 'encoder_det_jd': 0.032, 'encoder_omega_min_deg': 12.5,
               'age': 0.0071, 'speed_scale': 0.25, 'time_to_limit_s': 0.8}
    for name, value in scalars.items():
        assert getattr(out, name) == value, name
    arrays = {'omega_deg': s.omega_deg, 'dominant_pair': s.dominant_pair, 'pose': s.pose,
              'q': s.q, 'encoder_pose': s.encoder_pose, 'escape_q': s.escape_q}
    for name, value in arrays.items():
        assert tuple(getattr(out, name).tolist()) == tuple(value), name
    # every field of the message is one of those (header and limits: set once per node)
    checked = set(scalars) | set(arrays) | {'header', 'source', 'level', 'stop', 'reason',
                                            'latched_reason', 'reason_text', 'limits'}
    assert set(SingularityStatus.get_fields_and_field_types()) == checked


def test_sample_status_is_a_safe_pose_of_the_default_robot() -> None:
    s = sample_status()
    ind = Robot.default().single.indices(*s.pose)
    assert s.det_jd == ind.det_jd and s.omega_deg == ind.omega_deg
    assert s.level == 0 and not s.stop and s.reason == 0 and s.reason_text == 'NONE'
    assert math.isfinite(s.det_jd) and abs(s.det_jd) > 0.015 and s.omega_min_deg > 1.8


@pytest.mark.parametrize('like_monitor', [False, True])
def test_echo_publishes_per_pose(like_monitor: bool) -> None:
    """Over a real executor: one status per pose; like the monitor, a speed scale too."""
    context = Context()
    rclpy.init(context=context)
    try:
        echo = EchoNode(context=context, parameter_overrides=[
            Parameter('publish_like_monitor', value=like_monitor)])
        probe = Node('echo_probe', context=context)
        statuses: list[SingularityStatus] = []
        speeds: list[float] = []
        probe.create_subscription(SingularityStatus, STATUS_TOPIC, statuses.append, STATUS_QOS)
        probe.create_subscription(Float64, SPEED_SCALE_TOPIC, lambda m: speeds.append(m.data),
                                  SPEED_SCALE_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(echo)
        executor.add_node(probe)
        deadline = time.monotonic() + WAIT_S
        while echo.pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        for k in range(3):
            msg = PoseStamped()
            msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + k, 5
            echo.on_pose(msg)
        deadline = time.monotonic() + WAIT_S
        while (len(statuses) < 3 or (like_monitor and len(speeds) < 3)) \
                and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert [m.header.stamp.sec for m in statuses] == [100, 101, 102]
        assert echo.poses == 3
        if like_monitor:
            sample = sample_status()
            assert all(m.det_jd == sample.det_jd and m.reason_text == 'NONE'
                       and not m.stop for m in statuses)
            assert speeds == [sample.speed_scale] * 3
        else:
            assert all(m.stop for m in statuses) and speeds == []
        executor.shutdown()
        echo.destroy_node()
        probe.destroy_node()
    finally:
        context.try_shutdown()
