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
The stop as the builders' stack obeys it (pr4dof profile).

Tested against stand-in nodes with their semantics, written from their code
(Lab-Robotica-UPV/pr_4dof, commit ccc09bb):

- a reference generator: subscribes std_msgs/Bool `external_stop` (depth 1, rclcpp default
  QoS) and latches the first true for good (src/pr_ref_gen/src/ref_pose.cpp:125-129 and
  174-178; the same in ref_des_auto.cpp:370-373 and ref_static_auto.cpp:243-246);
- an admittance node: subscribes PRBoolH `activation_pin`, true = OK (the sense of the evaders'
  `sing_pin`, src/pr_dmp/include/pr_dmp/dmp_evader_force.hpp:109; subscribed in
  src/pr_dmp/src/dmp_admittance_force.cpp:31-32).

Also: for_jac_med / for_jac_invT_med against the port of their ForwardJacobian, and the
`coord` pose input (x_coord, forward kinematics of the encoders) at standstill.
"""

from __future__ import annotations

import math

import numpy as np
import pr4dof_port as port
from pr_msgs.msg import PRBoolH
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.monitoring import arming
from pr_singularity_monitor.monitoring.decision import Reason
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import array_h, spin_until, WAIT_S
from std_msgs.msg import Bool
import test_pr4dof_profile
from test_pr4dof_profile import clean, DT, jitter, SAFE, UNSAFE

pr4dof = test_pr4dof_profile.pr4dof  # the fixture, shared with test_pr4dof_profile

TABLE_1 = np.array([0.4, 0.4, 0.4, 0.15, math.radians(90), math.radians(45), 0.3, 0.3, 0.3,
                    math.radians(50), math.radians(90)])


class TheirStack(Node):
    """A reference generator (latched external_stop) and an admittance node (activation_pin)."""

    def __init__(self, context, external: str = 'singularity_external_stop',
                 pin: str = 'singularity_ok') -> None:
        super().__init__('their_stack', context=context)
        self.external_stop = False            # ref_pose.cpp: latched on the first true
        self.external_seen: list[bool] = []
        self.activation_pin: list[bool] = []
        self.create_subscription(Bool, external, self.on_external_stop, 1)
        self.create_subscription(PRBoolH, pin, lambda m: self.activation_pin.append(m.data), 1)

    def on_external_stop(self, msg: Bool) -> None:
        self.external_seen.append(msg.data)
        if not self.external_stop:
            self.external_stop = msg.data


@pytest.fixture()
def stack(ros_context):
    made = []

    def build() -> tuple[TheirStack, SingleThreadedExecutor]:
        node = TheirStack(ros_context)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(node)
        made.append((node, executor))
        return node, executor
    yield build
    for node, executor in made:
        executor.shutdown()
        node.destroy_node()


def connect(m, node: TheirStack, executor) -> None:
    io = m.node.pr4dof
    assert spin_until(executor, lambda: io.external_pub.get_subscription_count() > 0
                      and io.ok_pub.get_subscription_count() > 0, WAIT_S)


def tick(m, executor, seconds: float, robot: Robot | None = None, x=SAFE) -> None:
    """
    Let `seconds` pass on the fake clock in controller periods.

    With (robot given) or without input; the stop republish timer's call every 5 periods;
    deliver what was sent.
    """
    for k in range(int(round(seconds / DT))):
        if robot is not None:
            m.pr_pair(robot, x)
        else:
            m.advance(DT)
        if k % 5 == 0:
            m.node.publish_stop()
            executor.spin_once(timeout_sec=0)


def test_external_stop_and_ok_pin_logic() -> None:
    """Withheld only while nothing was judged; the last word is a stop whatever the latch."""
    for stopped in (False, True):
        for judged in (False, True):
            assert arming.external_stop(stopped, judged) is (stopped and judged)
            assert arming.ok_pin(stopped, judged) is (judged and not stopped)
            assert arming.external_stop(stopped, judged, last_word=True) is True
            assert arming.ok_pin(stopped, judged, last_word=True) is False


POSE_SOURCES = ('both', 'encoders')


def their_monitor(pr4dof, pose_source: str):
    """Build a pr4dof monitor on one of the two pose sources (encoders: seeded at SAFE)."""
    if pose_source == 'encoders':
        return pr4dof(pose_source='encoders', initial_pose=[float(v) for v in SAFE])
    return pr4dof()


def sample(m, robot: Robot, x, pose_source: str, bad: bool = False) -> None:
    """One controller period: joint_position (and x_mocap_sync unless encoders only)."""
    if pose_source == 'encoders':
        q = robot.inverse(np.asarray(x))[0]
        m.iteration += 1
        m.node.pr4dof.on_joint_position(array_h([math.nan, *q[1:]] if bad else q, m.node_now,
                                                str(m.iteration)))
        m.advance(DT)
    else:
        m.pr_pair(robot, x, pose=[0.1, math.nan, 0.0, 0.0] if bad else None)


RAMP = [SAFE + (UNSAFE - SAFE) * s for s in np.linspace(0.0, 1.0, 40)]
"""From a safe pose to a singular one in 0.4 s."""


def latch_on_a_ramp(m, robot: Robot, pose_source: str) -> None:
    """Run clean, then along RAMP until the stop latches (asserted)."""
    for _ in range(40):
        sample(m, robot, SAFE, pose_source)
    for x in RAMP:
        sample(m, robot, x, pose_source)
    assert m.stop


def their_generator_stops(m, their: TheirStack, executor, periods: int = 0,
                          robot: Robot | None = None, x=SAFE, pose_source: str = 'both') -> bool:
    """Run `periods` more samples (or none), as the republish timer would; then wait for them."""
    for k in range(periods):
        if robot is not None:
            sample(m, robot, x, pose_source)
        else:
            m.advance(DT)
        if k % 5 == 0:
            m.node.publish_stop()
    m.node.publish_stop()
    return spin_until(executor, lambda: their.external_stop, WAIT_S)


def test_nothing_judged_is_the_one_state_withheld(pr4dof, stack) -> None:
    """No input since start and no restored latch: our stop is up, their generator may wait."""
    m = pr4dof()
    their, executor = stack()
    connect(m, their, executor)
    tick(m, executor, 3.0)                   # 3 s without any input
    # what the republish timer sent has arrived (depth 1: the newest of each), however late
    assert spin_until(executor, lambda: bool(their.external_seen and their.activation_pin),
                      WAIT_S)
    assert m.stop and not m.node.core.latch.armed
    assert their.external_seen and not any(their.external_seen)
    assert their.activation_pin and not any(their.activation_pin)    # never OK unjudged


@pytest.mark.parametrize('pose_source', POSE_SOURCES)
@pytest.mark.parametrize('first', ['singular', 'bad'])
def test_a_stop_on_the_first_sample_reaches_their_generator(pr4dof, stack, robot: Robot,
                                                            pose_source: str,
                                                            first: str) -> None:
    """The first sample is singular (the start at row 1872 of TRR8_VS1) or bad: out at once."""
    m = their_monitor(pr4dof, pose_source)
    their, executor = stack()
    connect(m, their, executor)
    sent = []
    publish = m.node.pr4dof.external_pub.publish
    m.node.pr4dof.external_pub.publish = lambda msg: (sent.append(msg.data), publish(msg))
    if pose_source == 'encoders' and first == 'singular':
        # the encoders alone seed only at initial_pose: start there, then the first moved
        # sample is singular
        sample(m, robot, SAFE, pose_source)
        assert not m.stop
    sample(m, robot, UNSAFE if first == 'singular' else SAFE, pose_source,
           bad=first == 'bad')
    assert m.stop and sent and sent[-1] is True      # on that sample, not at the next timer
    assert their_generator_stops(m, their, executor)
    assert spin_until(executor, lambda: bool(their.activation_pin)
                      and their.activation_pin[-1] is False, WAIT_S), their.activation_pin


@pytest.mark.parametrize('pose_source', POSE_SOURCES)
def test_a_stop_after_a_reset_reaches_their_generator(pr4dof, stack, robot: Robot,
                                                      pose_source: str) -> None:
    """A reset never disarms: the next stop goes out at once, to a generator started anew."""
    m = their_monitor(pr4dof, pose_source)
    latch_on_a_ramp(m, robot, pose_source)
    for x in reversed(RAMP):
        sample(m, robot, x, pose_source)
    for _ in range(40):
        sample(m, robot, SAFE, pose_source)
    if pose_source == 'encoders':               # the branch's identity is lost near the limit
        assert m.accept_assembly_mode().success
        for _ in range(30):
            sample(m, robot, SAFE, pose_source)
    assert m.reset().success and not m.stop
    their, executor = stack()                   # their generator, started after the reset
    connect(m, their, executor)
    for k in range(30):                         # clean samples: the generator runs
        sample(m, robot, SAFE, pose_source)
        if k % 5 == 0:
            m.node.publish_stop()
    assert spin_until(executor, lambda: bool(their.external_seen), WAIT_S)
    assert not their.external_stop
    sent = []
    publish = m.node.pr4dof.external_pub.publish
    m.node.pr4dof.external_pub.publish = lambda msg: (sent.append(msg.data), publish(msg))
    for x in RAMP:
        sample(m, robot, x, pose_source)
        if m.stop:
            assert sent[-1] is True              # on the crossing itself
            break
    assert m.stop
    assert their_generator_stops(m, their, executor)


@pytest.mark.parametrize('pose_source', POSE_SOURCES)
def test_restart_with_a_latched_state_is_true_at_once(pr4dof, stack, robot: Robot,
                                                      pose_source: str) -> None:
    first = their_monitor(pr4dof, pose_source)
    latch_on_a_ramp(first, robot, pose_source)
    first.destroy()
    their, executor = stack()
    second = their_monitor(pr4dof, pose_source)     # same state file, no input at all
    assert second.node.core.latch.armed
    connect(second, their, executor)
    assert their_generator_stops(second, their, executor)


@pytest.mark.parametrize('pose_source', POSE_SOURCES)
def test_the_last_word_before_anything_was_judged_is_a_stop(pr4dof, stack,
                                                            pose_source: str) -> None:
    m = their_monitor(pr4dof, pose_source)
    their, executor = stack()
    connect(m, their, executor)
    tick(m, executor, 0.5)
    assert not m.node.core.latch.armed and not their.external_stop
    m.node.last_word()                          # what SIGTERM (or any signal) runs
    assert spin_until(executor, lambda: their.external_stop, WAIT_S)
    assert spin_until(executor, lambda: bool(their.activation_pin)
                      and their.activation_pin[-1] is False, WAIT_S), their.activation_pin


@pytest.mark.parametrize('poses_first_s', [0.0, 0.5])
def test_joints_without_poses_are_not_withheld_past_the_pose_timeout(
        pr4dof, stack, robot: Robot, poses_first_s: float) -> None:
    """
    Their generator starts on the first joint_position: the pose must follow in time.

    Poses alone before it (a mocap system running before the robot) start no clock: nothing
    latches then. From the first joint state on, a pose stream that stops (or never came) is
    STALE_INPUT within pose_timeout_s.
    """
    m = pr4dof()
    their, executor = stack()
    connect(m, their, executor)
    for k in range(int(round(poses_first_s / DT))):
        m.iteration += 1
        m.node.pr4dof.on_sync_pose(array_h(jitter(SAFE, k), m.node_now, str(m.iteration)))
        m.advance(DT)
    assert not m.node.core.latch.latched & ~Reason.NO_DATA
    q = robot.inverse(SAFE)[0]
    stopped_at = None
    for k in range(30):
        m.iteration += 1
        m.node.pr4dof.on_joint_position(array_h(q, m.node_now, str(m.iteration)))
        m.advance(DT)
        if m.node.core.latch.armed and stopped_at is None:
            stopped_at = k
    timeout = m.node.core.config.pose_timeout_s
    assert stopped_at is not None and stopped_at * DT <= timeout + 2 * DT
    assert m.stop and m.node.core.latch.latched & Reason.STALE_INPUT
    assert their_generator_stops(m, their, executor)


def test_for_jac_outputs_match_their_forward_jacobian(pr4dof, robot: Robot) -> None:
    m = pr4dof()
    got = {'jac': [], 'inv_t': []}
    io = m.node.pr4dof
    io.jac_pub.publish = lambda msg: got['jac'].append(msg)
    io.jac_inv_t_pub.publish = lambda msg: got['inv_t'].append(msg)
    clean(m, robot, seconds=0.1)
    status = m.status[-1]
    jac, inv_t = got['jac'][-1], got['inv_t'][-1]
    assert (jac.rows, jac.cols, inv_t.rows, inv_t.cols) == (4, 4, 4, 4)
    pose = np.array(status.pose)[None, :]
    theirs = port.forward_jacobian(pose, TABLE_1)[0]
    np.testing.assert_allclose(np.array(jac.data).reshape(4, 4), theirs, rtol=1e-10,
                               atol=1e-12)
    np.testing.assert_allclose(np.array(inv_t.data).reshape(4, 4), np.linalg.inv(theirs).T,
                               rtol=1e-9, atol=1e-10)
    assert np.linalg.det(np.array(jac.data).reshape(4, 4)) == pytest.approx(status.det_jd,
                                                                            rel=1e-10)
    assert jac.header.stamp == status.header.stamp and jac.header.frame_id == str(m.iteration)


def test_coord_input_at_standstill_is_not_a_fault(pr4dof, robot: Robot) -> None:
    """x_coord is forward kinematics of the encoders: at standstill both repeat exactly."""
    m = pr4dof(pr4dof_pose_input='coord', max_repeated_poses=5)
    for _ in range(300):
        m.pr_pair(robot, SAFE, pose=SAFE)     # the very same values every period
    assert not m.stop, m.status[-1].reason_text
    assert len(m.status) >= 300
    sync = pr4dof(pr4dof_pose_input='sync', max_repeated_poses=5)
    for _ in range(30):
        sync.pr_pair(robot, SAFE, pose=SAFE)
    assert sync.stop and sync.status[-1].reason & Reason.STALE_INPUT


def test_coord_frozen_while_the_joints_move_stops(pr4dof, robot: Robot) -> None:
    m = pr4dof(pr4dof_pose_input='coord')
    clean(m, robot, seconds=0.2)
    for k in range(100):                       # encoders move 0.5 mm per period, pose frozen
        m.pr_pair(robot, SAFE + np.array([5e-4 * k, 0.0, 0.0, 0.0]), pose=SAFE)
    assert m.stop and m.status[-1].latched_reason & int(Reason.IK_MISMATCH)


@pytest.mark.parametrize('bad', ['nan', 'old', 'future'])
def test_coord_input_bad_samples_stop_and_send_no_numbers(pr4dof, robot: Robot,
                                                          bad: str) -> None:
    m = pr4dof(pr4dof_pose_input='coord')
    got = []
    m.node.pr4dof.jac_pub.publish = got.append
    clean(m, robot)
    assert not m.stop
    n_jac = len(got)
    for _ in range(30):
        if bad == 'nan':
            m.pr_pair(robot, SAFE, pose=[0.1, math.nan, 0.0, 0.0])
        elif bad == 'old':
            m.pr_pair(robot, SAFE, pose_stamp=m.node_now - 0.5)
        else:
            m.pr_pair(robot, SAFE, pose_stamp=m.node_now + 5.0)
        assert m.stop
    assert len(got) == n_jac                   # no matrix for a rejected sample


def test_armed_is_latched_for_a_late_subscriber(pr4dof, ros_context, robot: Robot) -> None:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    m = pr4dof()
    clean(m, robot, seconds=0.5)
    assert m.node.core.latch.armed
    late = Node('late_launch_script', context=ros_context)
    got: list[bool] = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    late.create_subscription(Bool, '/singularity/armed', lambda msg: got.append(msg.data), qos)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(late)
    try:
        assert spin_until(executor, lambda: bool(got), WAIT_S)
        assert got[-1] is True
    finally:
        executor.shutdown()
        late.destroy_node()
