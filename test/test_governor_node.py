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
The governor node: sequences of references, measurements and monitor states, on real rclpy.

The node's callbacks are called directly on a fake steady clock (no timing depends on the
scheduler); what it publishes is read back through real subscriptions spun by an executor
(waits are for conditions, with a bound that only a broken graph reaches).
"""

from __future__ import annotations

import math
import typing

import numpy as np
from pr_msgs.msg import PRArrayH, PRBoolH
from pr_singularity_monitor.governor import Mode
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.nodes.governor import GovernorNode
from pr_singularity_monitor.sim.trajectories import BY_NAME
from pr_singularity_monitor_msgs.msg import GovernorStatus
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import overrides, spin_until, WAIT_S
from std_msgs.msg import Bool, Float64MultiArray

HOME = (0.0, 0.70, math.radians(15.0), 0.0)    # det_jd = 0.039 >> the limit


class Bench:
    """A governor node on a fake clock, and a listener of everything it publishes."""

    def __init__(self, context: typing.Any, namespace: str = '', **params: typing.Any) -> None:
        self.t = 1000.0
        self.node = GovernorNode(context=context, namespace=namespace,
                                 parameter_overrides=overrides(params),
                                 start_parameter_services=False)
        self.node.now = lambda: self.t
        self.listener = Node('listener', context=context, namespace=namespace)
        self.out: list = []
        self.pins: list[bool] = []
        self.status: list[GovernorStatus] = []
        if params.get('input_profile', 'pr4dof') == 'pr4dof':
            self.listener.create_subscription(PRArrayH, 'ref_pose_mod', self.out.append, 100)
            self.listener.create_subscription(PRBoolH, 'sing_pin',
                                              lambda m: self.pins.append(m.data), 100)
        else:
            self.listener.create_subscription(Float64MultiArray, 'commands', self.out.append, 100)
        self.listener.create_subscription(GovernorStatus, 'governor/status', self.status.append,
                                          100)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.listener)
        assert spin_until(self.executor, lambda: self.node.status_pub.get_subscription_count()
                          > 0 and self.node.out_pub.get_subscription_count() > 0, WAIT_S)

    def monitor(self, stopped: bool) -> None:
        self.node.on_monitor_stop(Bool(data=stopped))

    def ref(self, q: typing.Sequence[float], stamp: int = 0, frame: str = '') -> None:
        self.t += 0.01
        msg = PRArrayH()
        msg.header.stamp.sec, msg.header.frame_id = stamp, frame
        msg.data = [float(v) for v in q]
        self.node.on_pr4dof_reference(msg)

    def measured(self, q: typing.Sequence[float]) -> None:
        msg = PRArrayH()
        msg.data = [float(v) for v in q]
        self.node.on_measured(msg.data)

    def wait(self, count: int) -> None:
        assert spin_until(self.executor, lambda: len(self.status) >= count, WAIT_S), \
            f'{len(self.status)} of {count} statuses'

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.listener.destroy_node()


@pytest.fixture()
def bench(ros_context):
    made = []

    def build(**params: typing.Any) -> Bench:
        b = Bench(ros_context, **params)
        made.append(b)
        return b
    yield build
    for b in made:
        b.close()


def home_q(robot: Robot) -> tuple:
    return tuple(robot.inverse(np.array(HOME))[0].tolist())


def test_a_safe_reference_passes_bit_for_bit_with_its_header(bench, robot: Robot) -> None:
    b = bench(initial_pose=list(HOME))
    b.monitor(False)
    q0 = np.array(home_q(robot))
    sent = [tuple((q0 + 1e-4 * k * np.array([1, -1, 0.5, 0.2])).tolist()) for k in range(20)]
    b.measured(sent[0])
    for k, q in enumerate(sent):
        b.ref(q, stamp=100 + k, frame=str(k))
    b.wait(20)
    modes = [s.mode for s in b.status]
    assert modes[0] in (Mode.REJOINING, Mode.FOLLOWING) and set(modes[1:]) == {Mode.FOLLOWING}
    for k, (msg, q) in enumerate(zip(b.out, sent)):
        assert tuple(msg.data) == q                              # bit for bit
        assert msg.header.stamp.sec == 100 + k and msg.header.frame_id == str(k)
    assert all(b.pins)


def test_it_holds_where_the_robot_is_until_the_monitor_releases(bench, robot: Robot) -> None:
    b = bench(initial_pose=list(HOME))
    q0 = np.array(home_q(robot))
    robot_at = tuple((q0 - 0.002).tolist())                     # the robot is not at the ref
    b.measured(robot_at)
    b.ref(tuple(q0.tolist()))
    b.wait(1)
    assert b.status[-1].mode == Mode.HOLDING and 'no monitor' in b.status[-1].reason
    assert tuple(b.out[-1].data) == robot_at
    b.monitor(True)                                            # start-up stop: not judged yet
    b.ref(tuple(q0.tolist()))
    b.wait(2)
    assert b.status[-1].mode == Mode.HOLDING and 'stop' in b.status[-1].reason
    assert tuple(b.out[-1].data) == robot_at
    b.monitor(False)
    for _ in range(40):
        b.ref(tuple(q0.tolist()))
    b.wait(42)
    cmds = np.array([m.data for m in b.out[1:]])
    steps = np.max(np.abs(np.diff(cmds, axis=0)), axis=1)
    assert np.all(steps <= 0.05 * 0.01 + 1e-12)                 # max_speed, never a jump
    assert b.status[-1].mode == Mode.FOLLOWING
    assert tuple(b.out[-1].data) == tuple(q0.tolist())
    assert any(s.mode == Mode.REJOINING for s in b.status)


def test_a_silent_monitor_is_a_hold(bench, robot: Robot) -> None:
    b = bench(initial_pose=list(HOME))
    q0 = home_q(robot)
    b.monitor(False)
    b.ref(q0)
    b.node.on_monitor_deadline(None)
    b.ref(q0)
    b.wait(2)
    assert b.status[-1].mode == Mode.HOLDING and 'silent' in b.status[-1].reason
    assert not b.status[-1].monitor_ok


@pytest.mark.parametrize('bad', [[math.nan, 0.7, 0.7, 0.7], [0.7, 0.7, 0.7], [math.inf] * 4])
def test_a_bad_reference_holds_the_last_command_and_says_so(bench, robot: Robot,
                                                            bad: list) -> None:
    b = bench(initial_pose=list(HOME))
    b.monitor(False)
    q0 = home_q(robot)
    b.ref(q0)
    b.ref(q0)
    msg = PRArrayH()
    msg.data = [0.0] * 4
    msg.data = bad + [0.0] * (4 - len(bad)) if len(bad) < 4 else bad
    if len(bad) < 4:
        b.node.reference(None, msg.header)                      # what four() gives a short one
    else:
        b.node.on_pr4dof_reference(msg)
    b.ref(q0)
    b.wait(4)
    held = b.status[2]
    assert held.mode == Mode.HOLDING and 'bad reference' in held.reason
    assert tuple(b.out[2].data) == tuple(b.out[1].data)
    assert b.status[3].mode == Mode.FOLLOWING and tuple(b.out[3].data) == q0


def test_a_silent_reference_is_republished_as_held(bench, robot: Robot) -> None:
    b = bench(initial_pose=list(HOME), reference_timeout_s=0.05)
    b.monitor(False)
    q0 = home_q(robot)
    b.ref(q0)
    b.node.on_timer(now=b.t + 0.02)                            # within the timeout: nothing
    b.node.on_timer(now=b.t + 0.2)
    b.wait(2)
    assert len(b.status) == 2
    assert b.status[1].mode == Mode.HOLDING and 'no reference' in b.status[1].reason
    assert tuple(b.out[1].data) == q0


def test_approaching_a_singularity_it_deviates_and_never_crosses(bench, robot: Robot) -> None:
    """TT2 runs into det_jd = 0; the commands keep r >= 1 + margin, and sing_pin says so."""
    b = bench(initial_pose=[-0.10, 0.70, math.radians(-15.0), math.radians(-25.0)])
    b.monitor(False)
    poses = BY_NAME['TT2'].poses()
    fine = np.array([np.interp(np.arange(0, len(poses) - 1, 0.1), np.arange(len(poses)),
                               poses[:, i]) for i in range(4)]).T
    q = robot.inverse(fine)
    b.measured(q[0])
    for k, row in enumerate(q):
        b.ref(row)
        b.wait(k + 1)                          # the listener keeps the last 100 only
    modes = {s.mode for s in b.status}
    assert Mode.DEVIATING in modes or Mode.HOLDING in modes
    judged = [s for s in b.status if s.mode != Mode.FOLLOWING]
    assert all(s.r_command >= 1.0 for s in b.status)
    assert any(s.r_reference < 1.0 for s in judged)
    assert not all(b.pins)
    cmds = np.array([m.data for m in b.out])
    assert np.max(np.abs(np.diff(cmds, axis=0))) <= 0.05 * 0.01 + 1e-12


def test_ros2_control_profile(bench, robot: Robot) -> None:
    b = bench(input_profile='ros2_control', initial_pose=list(HOME),
              joint_names=['a', 'b', 'c', 'd'])
    b.monitor(False)
    q0 = home_q(robot)
    from sensor_msgs.msg import JointState
    js = JointState()
    js.name, js.position = ['d', 'c', 'b', 'a'], list(reversed(q0))
    b.node.on_joint_states(js)
    assert b.node.q_meas == q0                                 # by name, not by position
    for _ in range(3):
        b.node.on_array_reference(Float64MultiArray(data=list(q0)))
    b.wait(3)
    assert [tuple(m.data) for m in b.out] == [q0] * 3
    assert b.status[-1].mode == Mode.FOLLOWING


def test_side_by_side_with_a_monitor_in_one_namespace(ros_context, tmp_path) -> None:
    """Default names, no remap: the governor hears the namespaced monitor's stop."""
    from pr_singularity_monitor.nodes.monitor import MonitorNode

    monitor = MonitorNode(context=ros_context, namespace='robot1', parameter_overrides=overrides(
        {'state_file': str(tmp_path / 'state.json')}), start_parameter_services=False)
    gov = GovernorNode(context=ros_context, namespace='robot1', start_parameter_services=False)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(monitor)
    executor.add_node(gov)
    try:
        monitor.publish_stop()
        assert spin_until(executor, lambda: gov.monitor_stop is not None, WAIT_S)
        assert gov.monitor_stop is True                       # nothing judged yet: a stop
        assert 'stop' in gov.hold_reason()
    finally:
        executor.shutdown()
        gov.destroy_node()
        monitor.destroy_node()


def test_command_joints_order_in_and_out(bench, robot: Robot) -> None:
    """ros2_control arrays in command_joints order: read and written in that order."""
    b = bench(input_profile='ros2_control', initial_pose=list(HOME),
              joint_names=['a', 'b', 'c', 'd'], command_joints=['d', 'b', 'a', 'c'])
    b.monitor(False)
    q0 = home_q(robot)                                       # limbs 1..4 = a, b, c, d
    as_array = [q0[3], q0[1], q0[0], q0[2]]
    for k in range(5):
        b.node.on_array_reference(Float64MultiArray(data=as_array))
    b.wait(5)
    assert tuple(b.status[-1].q_reference) == q0              # read into limb order
    assert b.status[-1].mode == Mode.FOLLOWING
    assert [list(m.data) for m in b.out] == [as_array] * 5    # written in the array's order


@pytest.mark.parametrize('bad', [['a', 'b', 'c'], ['a', 'b', 'c', 'c'], ['a', 'b', 'c', 'x']])
def test_command_joints_that_are_not_the_joints_are_refused(ros_context, bad: list) -> None:
    from pr_singularity_monitor.errors import ConfigError

    with pytest.raises(ConfigError, match='command_joints'):
        GovernorNode(context=ros_context, parameter_overrides=overrides(
            {'input_profile': 'ros2_control', 'joint_names': ['a', 'b', 'c', 'd'],
             'command_joints': bad}), start_parameter_services=False)


@pytest.mark.parametrize('interval_s', [0.01 / 3, 0.0051, 0.006, 0.0099])
def test_references_faster_than_the_period_move_one_step_per_period(bench, robot: Robot,
                                                                    interval_s: float) -> None:
    """A reference stepping 20 mm, sent faster than period_s: max_speed_m_s in real time."""
    poses = BY_NAME['TT7'].poses()
    q0 = robot.inverse(poses[:1])[0]
    far = tuple((q0 + np.array([0.02, -0.02, 0.02, 0.0])).tolist())
    b = bench(initial_pose=poses[0].tolist())
    b.monitor(False)
    b.measured(q0)
    times, rate_said = [], False
    for k in range(5 + 90):
        b.ref(tuple(q0.tolist()) if k < 5 else far)
        b.t += interval_s - 0.01                            # ref() advanced 10 ms
        b.measured(q0)
        times.append(b.t)
        rate_said |= b.node.episodes.active('reference_rate')
    b.wait(95)
    cmds = np.array([m.data for m in b.out])
    modes = [s.mode for s in b.status]
    assert Mode.DEVIATING in modes or Mode.REJOINING in modes
    assert rate_said                                          # and it said so
    vmax = 0.05 * 0.01
    for k in range(6, len(cmds)):                             # real time, one step of slack
        for j in range(5, k):
            moved = float(np.max(np.abs(cmds[k] - cmds[j])))
            assert moved <= 0.05 * (times[k] - times[j]) + vmax * (1 + 1e-9), (j, k, moved)


def test_no_command_before_an_encoder_sample_while_the_monitor_holds(bench, robot: Robot) -> None:
    """Nothing known of where the robot is and the monitor holds: status only, no command."""
    b = bench(initial_pose=list(HOME))
    q0 = home_q(robot)
    b.monitor(True)
    for _ in range(3):
        b.ref(q0)
    b.wait(3)
    assert b.out == []
    assert all(s.mode == Mode.HOLDING and 'waiting for an encoder sample' in s.reason
               for s in b.status)
    assert all(math.isnan(v) for v in b.status[-1].q_command)
    robot_at = tuple((np.array(q0) + 0.001).tolist())
    b.measured(robot_at)                                      # the encoders speak
    b.ref(q0)
    b.wait(4)
    assert tuple(b.out[-1].data) == robot_at                  # held where the robot is
    b.monitor(False)
    for _ in range(30):
        b.ref(q0)
    b.wait(34)
    assert b.status[-1].mode == Mode.FOLLOWING and tuple(b.out[-1].data) == q0


@pytest.mark.parametrize('x_coord, age_s, sign', [('B', 0.0, -1.0), ('B', 1.0, 1.0),
                                                  ('nan', 0.0, 1.0), (None, 0.0, 1.0)])
def test_the_measured_pose_names_the_assembly_mode_it_starts_on(bench, robot: Robot, x_coord,
                                                                age_s: float, sign: float) -> None:
    """
    TT2's first q has two assembly modes (det_jd > 0 near initial_pose, < 0 elsewhere).

    A fresh x_coord on the other one: the governor tracks that one; stale, bad or absent:
    initial_pose's.
    """
    q0 = robot.inverse(BY_NAME['TT2'].poses()[:1])[0]
    fk = robot.forward(q0)
    modes = fk.poses[fk.feasible & (fk.poses[:, 1] > 0)]
    dets = np.array([robot.indices(p).det_jd[0] for p in modes])
    a, other = modes[int(np.argmax(dets))], modes[int(np.argmin(dets))]
    assert dets.max() > 0 > dets.min()
    b = bench(initial_pose=a.tolist(), core='python')
    b.monitor(False)
    b.measured(q0)
    if x_coord == 'B':
        b.node.on_measured_pose(other.tolist())
    elif x_coord == 'nan':
        b.node.on_measured_pose([math.nan, 0.7, 0.0, 0.0])
        assert b.node.episodes.active('measured_pose')
    b.t += age_s
    b.measured(q0)
    b.ref(tuple(q0.tolist()))
    b.wait(1)
    assert b.node.governor.mode_sign == sign
    det_cmd = robot.indices(np.array(b.node.governor.pose_v)).det_jd[0]
    assert math.copysign(1.0, det_cmd) == sign
