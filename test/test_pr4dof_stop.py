# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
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
from pr_singularity_monitor.monitoring.arming import Arming
from pr_singularity_monitor.monitoring.decision import Reason
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import spin_for, spin_until
from std_msgs.msg import Bool
import test_pr4dof_profile
from test_pr4dof_profile import clean, DT, SAFE, UNSAFE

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
                      and io.ok_pub.get_subscription_count() > 0, 10.0)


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


def test_arming_logic() -> None:
    a = Arming(0.2)
    a.stop_state(True)                       # start-up stop (no data)
    assert not a.external_stop(True) and not a.ok(True)
    a.stop_state(False)
    assert not a.sample(True, 10.0) and not a.sample(True, 10.1)
    assert not a.sample(False, 10.15)        # a bad sample restarts the window
    assert not a.sample(True, 10.2) and not a.sample(True, 10.39)
    assert a.sample(True, 10.41) and a.armed and a.ok(False)
    a.stop_state(True)
    assert a.external_stop(True) and not a.ok(True)
    a.stop_state(False)                      # a reset: disarmed until a new window
    assert not a.armed and not a.external_stop(True)
    b = Arming(0.2)
    b.restore_latched()
    assert b.external_stop(True)
    with pytest.raises(ValueError):
        Arming(float('nan'))


def test_external_stop_reaches_their_generator_only_after_arming(
        pr4dof, stack, robot: Robot, tmp_path) -> None:
    m = pr4dof()
    their, executor = stack()
    connect(m, their, executor)
    sent = []
    publish = m.node.pr4dof.external_pub.publish
    m.node.pr4dof.external_pub.publish = lambda msg: (sent.append(msg.data), publish(msg))
    armed = []
    armed_publish = m.node.pr4dof.armed_pub.publish
    m.node.pr4dof.armed_pub.publish = lambda msg: (armed.append(msg.data), armed_publish(msg))

    tick(m, executor, 3.0)                   # 3 s without input: our stop is up (NO_DATA)
    assert m.stop and sent and not any(sent)
    spin_for(executor, 0.3)
    assert their.external_seen and not their.external_stop
    assert their.activation_pin and not any(their.activation_pin)    # not OK before arming

    tick(m, executor, 1.5, robot)            # 1.5 s of safe input: armed, still no stop
    assert not m.stop and m.node.pr4dof.arming.armed and armed[-1] is True
    spin_for(executor, 0.3)
    assert not their.external_stop and their.activation_pin[-1] is True

    n_before = len(sent)
    ramp = [SAFE + (UNSAFE - SAFE) * s for s in np.linspace(0.0, 1.0, 100)]
    first_stop = None
    for k, x in enumerate(ramp):             # a singular ramp
        m.pr_pair(robot, x)
        if m.stop and first_stop is None:
            first_stop = k
            assert sent[-1] is True          # on the crossing itself, not at the next timer
        if k % 5 == 0:
            m.node.publish_stop()
    assert first_stop is not None
    tick(m, executor, 1.0, robot, x=UNSAFE)  # held
    after = sent[n_before:]
    assert after[0] is False and after[-1] is True
    k_true = after.index(True)
    assert all(after[k_true:])               # held: never false again
    assert spin_until(executor, lambda: their.external_stop, 5.0)
    spin_for(executor, 0.2)
    assert their.activation_pin[-1] is False


def test_restart_with_a_latched_state_is_true_at_once(pr4dof, stack, robot: Robot) -> None:
    first = pr4dof()
    clean(first, robot, seconds=0.5)
    for _ in range(5):
        first.pr_pair(robot, UNSAFE)
    assert first.stop
    first.destroy()
    their, executor = stack()
    second = pr4dof()                        # same state file, no input at all
    assert second.node.pr4dof.arming.armed
    connect(second, their, executor)
    second.node.publish_stop()               # as its republish timer does
    assert spin_until(executor, lambda: their.external_stop, 5.0)


def test_a_reset_disarms_until_clean_input_again(pr4dof, robot: Robot) -> None:
    m = pr4dof()
    sent = []
    m.node.pr4dof.external_pub.publish = lambda msg: sent.append(msg.data)
    clean(m, robot, seconds=0.5)
    for _ in range(5):
        m.pr_pair(robot, UNSAFE)
    assert sent[-1] is True
    clean(m, robot, seconds=0.5)
    assert m.reset().success and not m.stop
    assert not m.node.pr4dof.arming.armed and sent[-1] is False
    clean(m, robot, seconds=0.3)
    assert m.node.pr4dof.arming.armed


def test_stop_before_arming_never_goes_out(pr4dof, robot: Robot) -> None:
    """
    Check that a stop before arming never goes out.

    The robot starts on the limit: our stop latches, the external stop stays false (their
    generator would otherwise end the run at start-up); singularity_ok stays false.
    """
    m = pr4dof()
    sent, ok = [], []
    m.node.pr4dof.external_pub.publish = lambda msg: sent.append(msg.data)
    m.node.pr4dof.ok_pub.publish = lambda msg: ok.append(msg.data)
    for _ in range(50):
        m.pr_pair(robot, UNSAFE)
        m.node.publish_stop()
    assert m.stop and not any(sent) and not any(ok)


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
    assert m.node.pr4dof.arming.armed
    late = Node('late_launch_script', context=ros_context)
    got: list[bool] = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    late.create_subscription(Bool, '/singularity/armed', lambda msg: got.append(msg.data), qos)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(late)
    try:
        assert spin_until(executor, lambda: bool(got), 10.0)
        assert got[-1] is True
    finally:
        executor.shutdown()
        late.destroy_node()
