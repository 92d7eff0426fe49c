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

"""Fail-safety of the monitor: stamps, sim time, publishers gone, load, diagnostics, fuzzing."""

from __future__ import annotations

import math
import os
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from pr_singularity_monitor.kinematics import angles_from_quaternion, Robot
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.monitoring.stamps import (JointHistory, skew_problem, StampPolicy,
                                                      StampTracker)
from pr_singularity_monitor.nodes.monitor import MonitorNode
import pytest
from rclpy.clock import ClockType
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock as ClockMsg
from rosutil import JUMPY, overrides, PATIENT, Probe, spin_for, spin_until, WAIT_S
from sensor_msgs.msg import JointState

SAFE = np.array([0.1, 0.7, 0.0, 0.0])
SCALE = int(os.environ.get('FUZZ_SCALE', '1'))
DERANDOMIZE = SCALE == 1
"""The same examples on every run (CI); `make fuzz` (FUZZ_SCALE > 1) draws SCALE times as many
new ones."""
POLICY = StampPolicy(max_future_s=0.1, max_skew_s=0.05)


def test_stamp_tracker() -> None:
    tr = StampTracker('pose')
    assert tr.check(10.0, 10.0, POLICY) == ''
    assert 'repeated' in tr.check(10.0, 10.0, POLICY)
    assert 'backwards' in tr.check(9.9, 10.0, POLICY)
    assert 'future' in tr.check(10.5, 10.0, POLICY)
    assert 'no time stamp' in tr.check(0.0, 10.0, POLICY)
    assert tr.check(10.05, 10.0, POLICY) == ''
    assert skew_problem(10.0, 10.04, POLICY) == '' and 'apart' in skew_problem(10.0, 10.06, POLICY)
    history = JointHistory(size=3)
    assert history.nearest(1.0) is None
    for t in (1.0, 1.01, 1.02, 1.03):
        history.add(t, t)
    assert history.nearest(1.012) == (1.01, 1.01) and history.nearest(0.0) == (1.01, 1.01)


@pytest.fixture()
def node(ros_context):
    made = []

    def build(params: dict):
        monitor = MonitorNode(context=ros_context,
                              parameter_overrides=overrides({**JUMPY, **params}))
        probe = Probe(ros_context)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(monitor)
        executor.add_node(probe)
        assert spin_until(executor, lambda: probe.pose_pub.get_subscription_count() > 0, WAIT_S)
        made.append((executor, monitor, probe))
        return executor, monitor, probe
    yield build
    for executor, monitor, probe in made:
        executor.shutdown()
        monitor.destroy_node()
        probe.destroy_node()


def feed(executor, monitor, probe, robot: Robot, stamps_ns, x: np.ndarray = SAFE) -> None:
    for stamp in stamps_ns:
        n = monitor.core.joints.received
        probe.send_joints(robot.inverse(x)[0], stamp)
        spin_until(executor, lambda: monitor.core.joints.received > n, WAIT_S)
        probe.send_pose(x, stamp)
        spin_for(executor, 0.01)


def test_watchdog_keeps_running_when_sim_time_is_paused(node, robot: Robot) -> None:
    """
    With /clock paused only the steady clock moves: a STALE_INPUT stop proves the watchdog ran.

    Its timers are on the steady clock (checked); how late the stop comes after the last sample
    is this machine's scheduling on top of pose_timeout_s (the exact latency, on the fake
    clock: test_watchdog_latency_with_the_node_clock_paused_on_the_fake_clock).
    """
    executor, monitor, probe = node({'use_sim_time': True, 'pose_timeout_s': 0.2,
                                     'joint_state_timeout_s': 0.2})
    watchdog = [t for t in monitor.timers if t.callback == monitor.on_watchdog]
    assert len(watchdog) == 1 and watchdog[0].clock.clock_type == ClockType.STEADY_TIME
    clock_pub = probe.create_publisher(ClockMsg, '/clock', 10)
    clock = ClockMsg()
    clock.clock.sec = 2
    assert spin_until(executor, lambda: (clock_pub.publish(clock),
                                         monitor.get_clock().now().nanoseconds > 0)[1], WAIT_S)
    assert monitor.get_clock().now().nanoseconds == 2_000_000_000
    feed(executor, monitor, probe, robot, [1_950_000_000 + k * 10_000_000 for k in range(5)])
    assert spin_until(executor, lambda: bool(probe.status), WAIT_S)       # input was judged
    assert spin_until(executor, lambda: monitor.core.latch.latched & Reason.STALE_INPUT
                      and probe.last_stop() is True, WAIT_S)
    assert monitor.get_clock().now().nanoseconds == 2_000_000_000     # /clock stayed paused


def test_watchdog_latency_with_the_node_clock_paused_on_the_fake_clock(
        driven, robot: Robot) -> None:
    """The node clock stands still, the steady clock runs: the stop at pose_timeout_s."""
    m = driven(pose_timeout_s=0.2, joint_state_timeout_s=0.2)
    q = robot.inverse(SAFE)[0]
    for _ in range(5):
        m.advance(0.01)
        m.joints(q)
        m.pose(SAFE)
    assert not m.stop, m.status[-1].reason_text
    paused = m.node_now                             # from here /clock stands still
    waited = 0.0
    while not m.stop and waited < 1.0:
        m.advance(0.01)
        m.node_offset -= 0.01
        waited += 0.01
    assert abs(m.node_now - paused) < 1e-9
    assert m.node.core.latch.latched & Reason.STALE_INPUT
    assert 0.2 - 0.01 - 1e-9 <= waited <= 0.2 + 0.01 + 1e-9, waited


def test_future_stamps_are_rejected_under_sim_time(node, robot: Robot) -> None:
    executor, monitor, probe = node({'use_sim_time': True, 'pose_timeout_s': 5.0,
                                     'joint_state_timeout_s': 5.0})
    feed(executor, monitor, probe, robot, [1_000_000_000])      # /clock never published: now = 0
    assert spin_until(executor, lambda: bool(probe.status), WAIT_S)
    assert probe.status[-1].stop and 'no /clock' in probe.status[-1].reason_text
    assert not monitor.core.latch.latched & Reason.BAD_INPUT    # not judged: nothing latched
    clock_pub = probe.create_publisher(ClockMsg, '/clock', 10)
    clock = ClockMsg()
    clock.clock.sec = 2
    assert spin_until(executor, lambda: (clock_pub.publish(clock),
                                         monitor.get_clock().now().nanoseconds > 0)[1], WAIT_S)
    feed(executor, monitor, probe, robot, [3_000_000_000])      # 1 s after /clock
    assert spin_until(executor, lambda: 'in the future' in probe.status[-1].reason_text, WAIT_S)
    assert probe.status[-1].stop and monitor.core.latch.latched & Reason.BAD_INPUT


def test_publisher_gone_raises_the_stop(node, robot: Robot) -> None:
    # PATIENT: no stall of this process can fail the age or pairing rules first; the stop is
    # the publisher's going (said in the stale reasons), not its 60 s timeout
    executor, monitor, probe = node(PATIENT)
    feed(executor, monitor, probe, robot, [time.time_ns() + k * 10_000_000 for k in range(3)])
    assert spin_until(executor, lambda: bool(probe.status), WAIT_S)
    assert probe.status[-1].stop is False, probe.status[-1].reason_text
    probe.destroy_publisher(probe.pose_pub)
    assert spin_until(executor, lambda: probe.last_stop() is True, WAIT_S)
    assert monitor.core.latch.latched & Reason.STALE_INPUT
    assert any('pose publisher gone' in s for s in monitor.core.stale), monitor.core.stale


def test_joint_state_burst_does_not_delay_the_watchdog(node, robot: Robot) -> None:
    """
    A 2 kHz joint-state flood must not keep the watchdog from seeing the poses stop.

    What holds however busy the machine: the stop never rises before pose_timeout_s after the
    last pose was sent (the timeout, not a stall: PATIENT's other rules and a 2 s timeout), and
    it does rise within WAIT_S while the flood goes on, for the pose stream. The latency itself
    is printed (idle: ~pose_timeout_s + 10-60 ms).
    """
    timeout = 2.0
    # Depth 100: the monitor must really take the 2 kHz load (with the default depth 1 it
    # would judge only the newest joint state and the middleware would drop the rest).
    executor, monitor, probe = node({**PATIENT, 'pose_timeout_s': timeout,
                                     'sensor_qos_depth': 100})
    q = robot.inverse(SAFE)[0]
    stop_burst = threading.Event()
    sent = [0]

    def now_ns() -> int:
        return time.time_ns()

    def burst() -> None:
        """2 kHz on average: every millisecond, catch up with the 0.5 ms schedule."""
        start = time.monotonic()
        while not stop_burst.is_set():
            due = int((time.monotonic() - start) * 2000)
            while sent[0] < due:
                probe.send_joints(q, now_ns())
                sent[0] += 1
            time.sleep(0.001)

    thread = threading.Thread(target=burst, daemon=True)
    thread.start()
    try:
        def cleared() -> bool:
            return bool(probe.status) and probe.status[-1].stop is False
        # 120 Hz poses for 1 s of flood, and on until the start-up stop has cleared (however
        # late this process runs; within WAIT_S more)
        deadline = time.monotonic() + 1.0
        while (time.monotonic() < deadline
               or not cleared() and time.monotonic() < deadline + WAIT_S):
            last_pose = time.monotonic()
            probe.send_pose(SAFE, now_ns())
            spin_for(executor, 1 / 120)
        ok_before = cleared()
        burst_before = sent[0]
        assert spin_until(executor, lambda: probe.last_stop() is True, timeout + WAIT_S)
        latency = time.monotonic() - last_pose
        burst_during = sent[0] - burst_before
    finally:
        stop_burst.set()
        thread.join()
    print(f'stop {latency:.3f} s after the last pose; {sent[0]} joint states sent, '
          f'{monitor.core.joints.received} taken')
    assert ok_before, probe.status[-1].reason_text if probe.status else 'no status'
    assert burst_during > 0                              # the flood went on meanwhile
    assert monitor.core.joints.received > 100          # and the monitor took it
    assert latency >= timeout, f'stop after {latency:.3f} s, before the pose timeout'
    assert monitor.core.latch.latched & Reason.STALE_INPUT
    assert any('pose' in text for text in monitor.core.stale), monitor.core.stale


def warn_pose(robot: Robot) -> np.ndarray:
    """
    Find a pose on the way from SAFE to VT2's end whose indices are 1x to 1.2x the limits.

    Such a pose is WARN (found here from the core's indices, not assumed).
    """
    unsafe = np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)])
    path = SAFE + np.linspace(0, 1, 201)[:, None] * (unsafe - SAFE)
    ind = robot.indices(path)
    ratio = np.minimum(np.abs(ind.det_jd) / 0.015, ind.omega_min_deg / 1.8)
    return path[int(np.argmin(np.abs(ratio - 1.1)))]


def test_diagnostics_levels(driven, robot: Robot) -> None:
    """
    The levels of /diagnostics as the monitor's state goes: on the fake clock (DrivenMonitor).

    no data, OK, WARN, the latched stop, then STALE once the inputs stop for pose_timeout_s;
    publish_diagnostics is the diagnostics timer's callback, called here where it would run.
    """
    m = driven(diagnostics_period_s=0.1, pose_timeout_s=0.3, joint_state_timeout_s=0.3)
    diags: list[DiagnosticStatus] = []
    m.node.diag_pub.publish = lambda msg: diags.extend(msg.status)
    m.node.publish_diagnostics()
    assert diags[-1].level == DiagnosticStatus.ERROR and diags[-1].message == 'no data'

    def feed_for(x: np.ndarray, seconds: float) -> None:
        q = robot.inverse(x)[0]
        for _ in range(int(round(seconds / 0.01))):
            m.advance(0.01)
            m.joints(q)
            m.pose(x)
        m.node.publish_diagnostics()
    feed_for(SAFE, 0.35)
    values = {kv.key: kv.value for kv in diags[-1].values}
    assert diags[-1].level == DiagnosticStatus.OK, diags[-1].message
    for key in ('stop', 'pose_rate_hz', 'pose_sample_age_s', 'joint_state_sample_age_s',
                'rejected_for_age_pose', 'rejected_for_age_joint_state', 'det_jd',
                'omega_min_deg', 'det_jd_limit', 'state_file'):
        assert key in values
    assert 0.0 <= float(values['pose_sample_age_s']) < 0.1
    assert values['rejected_for_age_pose'] == '0'
    feed_for(warn_pose(robot), 0.35)
    assert diags[-1].level == DiagnosticStatus.WARN, diags[-1].message
    assert m.status[-1].level == 1 and not m.status[-1].stop
    feed_for(np.array([0.087, 0.705, math.radians(-3.93), math.radians(3.38)]), 0.35)
    assert diags[-1].level == DiagnosticStatus.ERROR
    assert 'stop latched: DET_BELOW_LIMIT|OMEGA_BELOW_LIMIT' in diags[-1].message
    m.advance(0.3 + 0.02)                               # the inputs stop: past the timeout
    m.node.publish_diagnostics()
    assert diags[-1].level == DiagnosticStatus.STALE, diags[-1].message


def test_diagnostics_are_published_on_their_timer(node) -> None:
    """Over DDS: /diagnostics arrives by itself (its timer), 'no data' before any input."""
    executor, monitor, probe = node({**PATIENT, 'diagnostics_period_s': 0.1})
    diags: list[DiagnosticStatus] = []
    probe.create_subscription(DiagnosticArray, '/diagnostics',
                              lambda m: diags.extend(m.status), 10)
    assert spin_until(executor, lambda: len(diags) >= 2, WAIT_S)
    assert diags[-1].level == DiagnosticStatus.ERROR and diags[-1].message == 'no data'


finite = st.floats(-2.0, 2.0, allow_nan=False)
anything = st.one_of(finite, st.just(math.nan), st.just(math.inf), st.just(-math.inf),
                     st.sampled_from([1e308, -1e308, 5e-324, -5e-324, -0.0, 2.2e-308]),
                     st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
"""Values over the whole float64 range (+-1e308, subnormals, -0.0), not only small ones."""


def independent_validity(robot: Robot, pos, quat) -> bool:
    """
    Judge whether the monitor may call a pose safe.

    Safe: finite, unit quaternion, on the robot's model, inside the workspace, above the
    paper's limits. Written without the node's code path.
    """
    if not all(math.isfinite(v) for v in (*pos, *quat)):
        return False
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > 1e-2 or abs(pos[1]) > 0.01:
        return False
    ang = angles_from_quaternion(quat)
    if math.degrees(float(ang.off_model_rad)) > 3.0:
        return False
    x = np.array([pos[0], pos[2], float(ang.theta), float(ang.psi)])
    if not robot.reachable(x)[0]:
        return False
    ind = robot.indices(x)
    return abs(ind.det_jd[0]) >= 0.015 and ind.omega_min_deg[0] >= 1.8


def fresh_monitor(context) -> MonitorNode:
    """
    Make a monitor for one example: its own state file, nothing latched from an earlier one.

    (The examples of one test share its ROS_HOME: on the default state file each monitor would
    restore the stop the example before latched.) No parameter services and no /rosout: they
    cost most of a node's start-up time and no example uses them.
    """
    import tempfile

    state = tempfile.TemporaryDirectory(dir='/dev/shm' if os.path.isdir('/dev/shm') else None)
    monitor = MonitorNode(context=context, parameter_overrides=overrides(
        {'pose_timeout_s': 60.0, 'joint_state_timeout_s': 60.0, 'max_sample_age_s': 0.0,
         'state_file': os.path.join(state.name, 'state.json')}),
        start_parameter_services=False, enable_rosout=False)
    monitor.example_state_dir = state               # removed with the monitor's last reference
    assert not monitor.core.latch.latched & ~Reason.NO_DATA, repr(monitor.core.latch.latched)
    return monitor


@settings(max_examples=150 * SCALE, deadline=None, derandomize=DERANDOMIZE,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pos=st.tuples(anything, anything, anything),
       quat=st.tuples(anything, anything, anything, anything),
       near=st.booleans())
def test_fuzzed_poses_never_kill_the_node_nor_read_safe_when_invalid(
        ros_context, robot: Robot, pos, quat, near) -> None:
    if near:   # also explore poses close to valid ones
        pos = (0.1 + 0.01 * np.tanh(pos[0]), 0.002 * np.tanh(pos[1]), 0.7 + 0.01 * np.tanh(pos[2]))
        quat = tuple(0.02 * np.tanh(v) for v in quat[:3]) + (1.0,)
    monitor = fresh_monitor(ros_context)
    published = []
    monitor.status_pub.publish = published.append
    try:
        js = JointState()
        js.header.stamp.sec = 1
        js.name = ['q13', 'q23', 'q33', 'q42']
        q_model = robot.inverse(SAFE)[0]
        js.position = [float(v) for v in q_model]
        monitor.on_joint_state(js)
        msg = PoseStamped()
        msg.header.stamp.sec = 1
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in pos)
        (msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z,
         msg.pose.orientation.w) = (float(v) for v in quat)
        monitor.on_pose(msg)
        assert len(published) == 1
        status = published[0]
        if not status.stop:
            assert independent_validity(robot, pos, quat)
            assert math.isfinite(status.det_jd) and status.ik_residual <= 0.01
    finally:
        monitor.destroy_node()


@settings(max_examples=100 * SCALE, deadline=None, derandomize=DERANDOMIZE,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names=st.one_of(
    st.lists(st.sampled_from(['q13', 'q23', 'q33', 'q42', 'other', '']), max_size=6),
    st.permutations(['q13', 'q23', 'q33', 'q42', 'knee', 'hip'])),
    positions=st.lists(anything, max_size=6))
def test_fuzzed_joint_states_never_kill_the_node(ros_context, robot: Robot, names,
                                                 positions) -> None:
    monitor = fresh_monitor(ros_context)
    try:
        js = JointState()
        js.header.stamp.sec = 1
        js.name = names
        js.position = [float(v) for v in positions]
        monitor.on_joint_state(js)
        # Valid (ROS convention: a JointState may carry other joints too): names and
        # positions pair up, no name twice, each actuator present with a finite length > 0.
        # And within what an actuator can be at all: half the shortest stroke end to 1.5 times
        # the longest (docs/fail-safety.md, "At the edges").
        wanted = ['q13', 'q23', 'q33', 'q42']
        lo, hi = 0.5 * min(robot.geometry.q_min), 1.5 * max(robot.geometry.q_max)
        valid = (len(positions) == len(names) and len(set(names)) == len(names)
                 and all(w in names for w in wanted)
                 and all(lo <= positions[names.index(w)] <= hi for w in wanted))
        core = monitor.core
        if valid:
            assert core.joints.rejected == 0 and core.joints.last_rx is not None
        else:
            assert core.latch.stopped and core.latch.latched & Reason.BAD_INPUT
            assert core.joints.rejected == 1
    finally:
        monitor.destroy_node()
